/* parse.c - strict numbers and --vary ranges (see parse.h). */
#include "parse.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sparky/sparky.h"

cli_num_status cli_parse_double(const char *text, double *out) {
  const char *s = text;
  while (*s != '\0' && isspace((unsigned char)*s)) {
    ++s;
  }
  if (*s == '\0') {
    return CLI_NUM_EMPTY;
  }
  /* strtod also takes C's hexadecimal floats (0x1p-3): decimal only here, as
   * sparky-dyn(1) says, so that a stray "0x" is a mistake, not a number. */
  const char *digits = *s == '+' || *s == '-' ? s + 1 : s;
  if (digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
    return CLI_NUM_SYNTAX;
  }
  /* strtod also accepts "nan" and "inf" spelled out: those are "not finite",
   * which is the clearer message for them. */
  char *end = NULL;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s) {
    return CLI_NUM_SYNTAX;
  }
  int overflow = (errno == ERANGE && fabs(v) > 1.0);
  while (*end != '\0' && isspace((unsigned char)*end)) {
    ++end;
  }
  if (*end != '\0') {
    return CLI_NUM_SYNTAX;
  }
  if (overflow || !isfinite(v)) {
    return CLI_NUM_NOT_FINITE;
  }
  *out = v;
  return CLI_NUM_OK;
}

const char *cli_num_status_text(cli_num_status s) {
  switch (s) {
  case CLI_NUM_OK: return "is a number";
  case CLI_NUM_EMPTY: return "is missing (empty value)";
  case CLI_NUM_SYNTAX: return "is not a number";
  case CLI_NUM_NOT_FINITE: return "is not finite (NaN, infinity or overflow)";
  }
  return "is invalid";
}

int cli_parse_whole(const char *text, long min, long max, long *out) {
  /* strtol alone would take blanks, a sign and, with base 0, hex */
  if (!isdigit((unsigned char)text[0])) {
    return -1;
  }
  char *end = NULL;
  errno = 0;
  long v = strtol(text, &end, 10);
  if (errno != 0 || *end != '\0' || v < min || v > max) {
    return -1;
  }
  *out = v;
  return 0;
}

int cli_parse_count(const char *text, long max, long *out) {
  return cli_parse_whole(text, 1, max, out);
}

/* START:STOP:N of span into r (name already set); messages quote text,
 * what the user typed, and name the expected form. */
static int parse_span(const char *text, const char *span, const char *form, cli_range *r, char *err,
                      size_t errlen) {
  char buf[256];
  const size_t span_len = strlen(span);
  if (span_len >= sizeof buf) {
    snprintf(err, errlen, "'%s': range too long", text);
    return -1;
  }
  memcpy(buf, span, span_len + 1);
  char *c1 = strchr(buf, ':');
  char *c2 = c1 != NULL ? strchr(c1 + 1, ':') : NULL;
  if (c1 == NULL || c2 == NULL || strchr(c2 + 1, ':') != NULL) {
    snprintf(err, errlen, "'%s': expected %s (three fields separated by ':')", text, form);
    return -1;
  }
  *c1 = '\0';
  *c2 = '\0';
  cli_num_status st = cli_parse_double(buf, &r->start);
  if (st != CLI_NUM_OK) {
    snprintf(err, errlen, "'%s': START '%s' %s", text, buf, cli_num_status_text(st));
    return -1;
  }
  st = cli_parse_double(c1 + 1, &r->stop);
  if (st != CLI_NUM_OK) {
    snprintf(err, errlen, "'%s': STOP '%s' %s", text, c1 + 1, cli_num_status_text(st));
    return -1;
  }
  if (cli_parse_count(c2 + 1, CLI_VARY_MAX_POINTS, &r->n) != 0) {
    /* the bound as the parser takes it: digits only, so 1e2 is refused */
    snprintf(err, errlen, "'%s': N '%s' must be a whole number from 1 to %ld (in digits)", text,
             c2 + 1, CLI_VARY_MAX_POINTS);
    return -1;
  }
  if (r->n == 1 && r->start != r->stop) {
    snprintf(err, errlen, "'%s': N = 1 needs START = STOP", text);
    return -1;
  }
  cli_range_prepare(r);
  return 0;
}

int cli_parse_range(const char *text, cli_range *r, char *err, size_t errlen) {
  const char *eq = strchr(text, '=');
  if (eq == NULL || eq == text) {
    snprintf(err, errlen, "'%s': expected NAME=START:STOP:N", text);
    return -1;
  }
  size_t nlen = (size_t)(eq - text);
  if (nlen >= sizeof r->name) {
    snprintf(err, errlen, "'%s': name too long", text);
    return -1;
  }
  memcpy(r->name, text, nlen);
  r->name[nlen] = '\0';
  return parse_span(text, eq + 1, "NAME=START:STOP:N", r, err, errlen);
}

int cli_parse_grid(const char *name, const char *text, cli_range *r, char *err, size_t errlen) {
  size_t nlen = strlen(name);
  if (nlen >= sizeof r->name) {
    snprintf(err, errlen, "'%s': name too long", name);
    return -1;
  }
  memcpy(r->name, name, nlen + 1);
  return parse_span(text, text, "START:STOP:N", r, err, errlen);
}

void cli_range_prepare(cli_range *r) {
  r->lattice = 0;
  r->k0 = r->kstep = 0;
  r->scale = 1.0;
  if (r->n < 2) {
    return;
  }
  double scale = 1.0;
  for (int digits = 0; digits <= 9; ++digits) {
    if (digits > 0) {
      scale *= 10.0; /* 10^digits, exact */
    }
    double a = r->start * scale, b = r->stop * scale;
    /* Below 2^52 every k0 + i kstep between them is an exact integer. */
    if (!(fabs(a) < 0x1p52 && fabs(b) < 0x1p52)) {
      return;
    }
    double ka = nearbyint(a), kb = nearbyint(b);
    if (ka / scale != r->start || kb / scale != r->stop) {
      continue; /* START or STOP has more digits than this */
    }
    long long diff = (long long)kb - (long long)ka;
    if (diff % (r->n - 1) != 0) {
      continue; /* the step has more digits */
    }
    r->lattice = 1;
    r->k0 = (long long)ka;
    r->kstep = diff / (r->n - 1);
    r->scale = scale;
    return;
  }
}

double cli_range_value(const cli_range *r, long i) {
  if (r->n <= 1 || i <= 0) {
    return r->start;
  }
  if (i >= r->n - 1) {
    return r->stop;
  }
  if (r->lattice) {
    /* one rounding, of the exact decimal: -0.5:1:4 gives 0 and 0.5 exactly,
     * where interpolating gave -5.6e-17 and 0.49999999999999994 */
    return (double)(r->k0 + (long long)i * r->kstep) / r->scale;
  }
  /* Integer weights and one division: fewer roundings than a convex
   * combination; it overflows only for ends near the double range. */
  double m = (double)(r->n - 1);
  double v = (r->start * (m - (double)i) + r->stop * (double)i) / m;
  if (!isfinite(v)) {
    return cli_lerp(r->start, r->stop, (double)i / m);
  }
  double lo = r->start < r->stop ? r->start : r->stop;
  double hi = r->start < r->stop ? r->stop : r->start;
  return v < lo ? lo : (v > hi ? hi : v);
}

double cli_lerp(double a, double b, double f) {
  /* Convex combination: b - a overflows for huge ends of opposite signs
   * (found by fuzzing).  Its rounding can still step outside the ends
   * (found by fuzzing --vary 3:3:61): clamp. */
  double v = a * (1.0 - f) + b * f;
  double lo = a < b ? a : b;
  double hi = a < b ? b : a;
  return v < lo ? lo : (v > hi ? hi : v);
}

/* The limits of each angle, and how messages name them. */
static const struct {
  const char *name, *range;
  double lo, hi;
} angle_info[2] = {{"theta", "(0, pi)", 0.0, M_PI}, {"phi", "(-pi/2, pi/2)", -M_PI_2, M_PI_2}};

int cli_angle_check(cli_angle a, double v, char *why, size_t len) {
  const double lo = angle_info[a].lo, hi = angle_info[a].hi;
  if (v > lo && v < hi) {
    return 0;
  }
  int n = snprintf(why, len, "must be in %s rad (%.6g < %s < %.6g)", angle_info[a].range, lo,
                   angle_info[a].name, hi);
  /* Beyond a full turn no radian value of either angle makes sense, while
   * such a number is typical of degrees (70, -10); nearer the range a
   * degree reading would be a guess. */
  const double rad = v * (M_PI / 180.0);
  if (n > 0 && (size_t)n < len && fabs(v) > 2.0 * M_PI && rad > lo && rad < hi) {
    (void)snprintf(why + n, len - (size_t)n, "; %.6g looks like degrees: %.6g deg = %.6g rad", v, v,
                   rad);
  }
  return -1;
}

/* v rounded to 8 significant digits towards the inside of the usable range
 * (up for its lower end): the range a message prints is then usable at
 * both ends. */
static double round_inward(double v, int up) {
  char b[40];
  (void)snprintf(b, sizeof b, "%.7e", v);
  double x = strtod(b, NULL);
  if (up ? x < v : x > v) {
    const double step = pow(10.0, floor(log10(fabs(v))) - 7.0);
    (void)snprintf(b, sizeof b, "%.7e", up ? x + step : x - step);
    x = strtod(b, NULL);
  }
  return x;
}

int cli_theta_usable(double theta, char *why, size_t len) {
  const double s = (double)sparky_sin((sparky_real)theta);
  if (s >= SPARKY_SIN_THETA_MIN) {
    return 0;
  }
  const double edge = asin(SPARKY_SIN_THETA_MIN);
  (void)snprintf(why, len,
                 "sin(theta) = %.9g is below %g (SPARKY_SIN_THETA_MIN): the model is singular "
                 "there; it needs %.8g <= theta <= %.8g rad",
                 s, SPARKY_SIN_THETA_MIN, round_inward(edge, 1), round_inward(M_PI - edge, 0));
  return -1;
}
