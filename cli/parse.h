/*
 * parse.h - strict text-to-number conversion, --vary ranges and the ranges
 * of the angles.
 *
 * Every number the CLI reads (command line, parameter file, profile) goes
 * through cli_parse_double: the whole text must be one decimal
 * floating-point number (C's hexadecimal floats such as 0x1p-3 are refused),
 * optionally surrounded by blanks, finite (NaN and infinity are rejected, and
 * so is overflow).  Whole numbers (counts, ids) are decimal digits only
 * (cli_parse_whole).
 */
#ifndef SPARKY_CLI_PARSE_H
#define SPARKY_CLI_PARSE_H

#include <stddef.h>

/** Result of cli_parse_double. */
typedef enum cli_num_status {
  CLI_NUM_OK = 0,
  CLI_NUM_EMPTY,      /**< nothing but blanks */
  CLI_NUM_SYNTAX,     /**< not a number (or trailing text) */
  CLI_NUM_NOT_FINITE, /**< NaN, infinity or overflow */
} cli_num_status;

/** Parse text as a finite double into *out (untouched on failure). */
cli_num_status cli_parse_double(const char *text, double *out);

/** A short English description of a failure, e.g. "is not a number". */
const char *cli_num_status_text(cli_num_status s);

/** Parse a whole number in [min, max] (min >= 0) into *out (untouched on
 *  failure); return 0 or -1.  Decimal digits only: "1e2", "+5", "-0",
 *  "0x10", "12.0" and blanks are refused (the messages say "in digits"). */
int cli_parse_whole(const char *text, long min, long max, long *out);

/** cli_parse_whole(text, 1, max, out): a positive count. */
int cli_parse_count(const char *text, long max, long *out);

/** Largest number of points on one --vary axis. */
#define CLI_VARY_MAX_POINTS 100000000L

/** One --vary NAME=START:STOP:N axis: N equally spaced values from START to
 *  STOP inclusive (N = 1 gives START alone; then STOP must equal START).
 *  Set start, stop and n, then call cli_range_prepare() (cli_parse_range()
 *  does). */
typedef struct cli_range {
  char name[32];
  double start, stop;
  long n;
  /** Filled by cli_range_prepare(): 1 when START, STOP and the step are
   *  decimals with at most 9 digits after the point (START = k0 / scale,
   *  step = kstep / scale, scale = 10^digits, |k| < 2^52); point i is then
   *  (k0 + i kstep) / scale, the double nearest the decimal grid point.
   *  0: the points are interpolated (cli_range_value()). */
  int lattice;
  long long k0, kstep;
  double scale;
} cli_range;

/** Find whether r's points are a decimal lattice (see cli_range.lattice). */
void cli_range_prepare(cli_range *r);

/** Parse "NAME=START:STOP:N".  On failure write a one-line reason into err
 *  and return -1.  The name is not checked here (the caller knows which
 *  names exist). */
int cli_parse_range(const char *text, cli_range *r, char *err, size_t errlen);

/** Parse "START:STOP:N" (--theta-grid, --phi-grid) into r named name; as
 *  cli_parse_range, the message quoting text as given. */
int cli_parse_grid(const char *name, const char *text, cli_range *r, char *err, size_t errlen);

/** Value i (0 .. n-1) of a range; exact at both ends, never outside them.
 *  On a decimal lattice (0.1:1.5:57, -0.5:1:4) each point is the double
 *  nearest its decimal value (0 is 0, 0.95 is 0.95); otherwise
 *  (START (N-1-i) + STOP i) / (N-1), or cli_lerp() where that overflows. */
double cli_range_value(const cli_range *r, long i);

/** a (1 - f) + b f for f in [0, 1], a and b finite, never outside [a, b]
 *  (or [b, a]): exact a at f = 0 and b at f = 1, no overflow of b - a for
 *  huge ends of opposite signs, and equal ends give that value exactly
 *  (3 (1 - f) + 3 f rounds to 2.9999999999999996 for some f). */
double cli_lerp(double a, double b, double f);

/** The two angles the CLI takes from the user. */
typedef enum cli_angle {
  CLI_ANGLE_THETA = 0, /**< link angle at the contact, from vertical: (0, pi) */
  CLI_ANGLE_PHI        /**< torso lean, from vertical: (-pi/2, pi/2) */
} cli_angle;

/** 0 when v is inside the open range of angle a (theta in (0, pi), phi in
 *  (-pi/2, pi/2), in radians).  Else -1 and the reason in why, e.g. "must
 *  be in (0, pi) rad (0 < theta < 3.14159)", followed by "; 70 looks like
 *  degrees: 70 deg = 1.22173 rad" when |v| is beyond a full turn and v
 *  read as degrees would be in the range. */
int cli_angle_check(cli_angle a, double v, char *why, size_t len);

/** 0 when theta (already inside (0, pi)) also keeps the model regular,
 *  sin(theta) >= SPARKY_SIN_THETA_MIN as the library computes it; else -1
 *  and the reason with the range that keeps it regular, its ends rounded
 *  inwards to 8 digits (both accepted), in why.  Other limits (ill_posed,
 *  which depends on phi and the parameters) are not checked here. */
int cli_theta_usable(double theta, char *why, size_t len);

#endif
