/*
 * profile.h - profiles for simulate: CSV files of t,torque,theta,phi (the
 * inputs, --profile) or t,v,theta,phi (a reference velocity to track, with
 * the link and lean angles, --track-profile).
 *
 * Format: a header row naming the four columns t, torque (or v), theta, phi
 * (any order, no other columns), then one row per knot; blank lines and lines
 * starting with '#' are ignored.  Every field is a finite number; t is in
 * seconds and strictly increasing; theta in (0, pi) with sin(theta) >=
 * SPARKY_SIN_THETA_MIN and phi in (-pi/2, pi/2), in radians (parse.h:
 * cli_angle_check, cli_theta_usable); at least one knot.  Between knots the
 * inputs are interpolated linearly; before the first and after the last knot
 * they are held at the end values.  A file holds at most
 * CLI_PROFILE_MAX_BYTES and no NUL byte.  Errors name the file, the line and
 * the column.
 */
#ifndef SPARKY_CLI_PROFILE_H
#define SPARKY_CLI_PROFILE_H

#include <stddef.h>

#include "sparky/sparky.h"

/** What the second column holds. */
typedef enum cli_profile_kind {
  CLI_PROFILE_TORQUE = 0, /**< torque: the motor torque, N*m (both wheels) */
  CLI_PROFILE_VELOCITY    /**< v: the reference velocity of robot and box, m/s */
} cli_profile_kind;

typedef struct cli_profile {
  cli_profile_kind kind;
  size_t n;          /**< number of knots, >= 1 */
  double *t_s;       /**< knot times, strictly increasing */
  double *torque_Nm; /**< CLI_PROFILE_TORQUE, else NULL */
  double *v_mps;     /**< CLI_PROFILE_VELOCITY, else NULL */
  double *theta_rad;
  double *phi_rad;
} cli_profile;

/** Largest number of knots accepted. */
#define CLI_PROFILE_MAX 10000000u

/** Largest profile file, in bytes: 512 MiB.  A recorded trajectory written
 *  with full double precision takes about 67 bytes a row (t,torque,theta,phi
 *  as the shortest round-trip decimals; data/profiles/ramp.csv, a hand-made
 *  one, about 40), so 1 kHz for an hour is about 240 MB and the limit holds
 *  about two hours at 1 kHz, or CLI_PROFILE_MAX knots of up to 53 bytes.
 *  The limit is there because a name such as /dev/zero, a FIFO or
 *  /dev/stdin may never end; at most CLI_PROFILE_MAX_BYTES + 1 bytes are
 *  read before refusing. */
#define CLI_PROFILE_MAX_BYTES ((size_t)512 << 20)

/** Read a torque profile.  Returns 0, or -1 with a one-line message in err. */
int cli_profile_load(const char *path, cli_profile *p, char *err, size_t errlen);

/** Read a profile of either kind (its header must name that kind's columns;
 *  the other kind's header is refused with a hint to the other option). */
int cli_profile_load_kind(const char *path, cli_profile_kind kind, cli_profile *p, char *err,
                          size_t errlen);

/** Parse a torque profile from text (name is used in messages). */
int cli_profile_parse(const char *name, const char *text, cli_profile *p, char *err, size_t errlen);

/** Parse a profile of either kind from text. */
int cli_profile_parse_kind(const char *name, const char *text, cli_profile_kind kind,
                           cli_profile *p, char *err, size_t errlen);

/** Inputs at time t (linear interpolation, held outside the knots); the
 *  torque is 0 for a velocity profile (a controller sets it). */
void cli_profile_at(const cli_profile *p, double t, sparky_input *in);

/** A velocity profile's reference at time t: *v_mps interpolated as the
 *  inputs, *a_mps2 the slope of the segment that starts at or before t and
 *  ends after it (the segment that integration from t goes through; 0 before
 *  the first knot, from the last one on, and for a single knot). */
void cli_profile_ref_at(const cli_profile *p, double t, double *v_mps, double *a_mps2);

/** Index of the first knot time strictly greater than t, or n. */
size_t cli_profile_next_knot(const cli_profile *p, double t);

void cli_profile_free(cli_profile *p);

#endif
