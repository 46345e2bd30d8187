/*
 * fuzz_cli.c - libFuzzer targets for the CLI's text parsers.
 *
 * Built as two targets from this file:
 *   fuzz_cli_params  (FUZZ_CLI_PARAMS)  the parameter-file parser
 *     cli_params_load() (through libinih, from a temporary file; a
 *     'base = ...' line reads the default set or a file beside it), --set
 *     (cli_params_set), numbers (cli_parse_double) and --vary ranges
 *     (cli_parse_range, cli_range_value); the first input byte picks one,
 *     the rest is the text;
 *   fuzz_cli_profile (FUZZ_CLI_PROFILE) the profile parser
 *     cli_profile_parse() and the interpolation cli_profile_at(); the whole
 *     input is the text.
 *
 * Invariants (beyond no crash, no leak, no undefined behaviour):
 *   - success: every value is finite; a parameter file set every field;
 *     --set changed only its field; a range has 1 <= n <= max points, ends
 *     exactly at START and STOP and finite values between; a profile has
 *     n >= 1 knots, finite columns, strictly increasing times, theta in
 *     (0, pi) with sin(theta) >= 1e-3 and phi in (-pi/2, pi/2), and the
 *     interpolated inputs are finite, exact at the knots and between the
 *     neighbouring knot values;
 *   - failure: a non-empty one-line message naming the file (parameter
 *     file, or with a base directive the file of the chain that has the
 *     error; profile); the output untouched (numbers, --set) or released
 *     (profile: n = 0, no arrays).
 */
#include <math.h>
#include <unistd.h>

#include "fuzz_common.h"
#include "paramfile.h"
#include "parse.h"
#include "profile.h"

/* The input as a C string: up to the first NUL byte (as a command line or
 * a text file read by the CLI would see it). */
static char *as_text(const uint8_t *data, size_t size) {
  char *s = malloc(size + 1);
  FUZZ_REQUIRE(s != NULL, "out of memory");
  memcpy(s, data, size);
  s[size] = '\0';
  return s;
}

static void check_message(const char *err, const char *prefix, const char *who) {
  FUZZ_REQUIRE(err[0] != '\0', "%s: failure without a message", who);
  FUZZ_REQUIRE(strchr(err, '\n') == NULL, "%s: message has a newline: %s", who, err);
  if (prefix != NULL) {
    FUZZ_REQUIRE(strncmp(err, prefix, strlen(prefix)) == 0 && err[strlen(prefix)] == ':',
                 "%s: message does not start with '%s:': %s", who, prefix, err);
  }
}

#ifdef FUZZ_CLI_PARAMS

static void check_params_file(const uint8_t *data, size_t size) {
  static char path[64];
  if (path[0] == '\0') {
    /* 'base = /dev/stdin' must not wait for a terminal */
    FUZZ_REQUIRE(freopen("/dev/null", "r", stdin) != NULL, "cannot reopen stdin");
    const char *dir = getenv("TMPDIR");
    snprintf(path, sizeof path, "%s/fuzz-params-XXXXXX",
             dir != NULL && strlen(dir) < 32 ? dir : "/tmp");
    int fd = mkstemp(path);
    FUZZ_REQUIRE(fd >= 0, "mkstemp %s", path);
    close(fd);
  }
  FILE *f = fopen(path, "wb");
  FUZZ_REQUIRE(f != NULL, "cannot write %s", path);
  FUZZ_REQUIRE(fwrite(data, 1, size, f) == size && fclose(f) == 0, "cannot write %s", path);
  sparky_params p;
  memset(&p, 0xff, sizeof p); /* NaN everywhere: a field left unset stays NaN */
  char err[512];
  err[0] = '\0';
  int rc = cli_params_load(path, &p, err, sizeof err);
  if (rc == 0) {
    FUZZ_REQUIRE(err[0] == '\0', "success with a message: %s", err);
    for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
      sparky_real *v = cli_param_field(&p, cli_param_keys[i]);
      FUZZ_REQUIRE(v != NULL && isfinite(*v), "params file: key %s is %g after success",
                   cli_param_keys[i], v != NULL ? (double)*v : 0.0);
    }
  } else {
    FUZZ_REQUIRE(rc == -1, "cli_params_load returned %d", rc);
    /* an error in a base is named by that file, the one that has it */
    int has_base = memmem(data, size, "base", 4) != NULL;
    check_message(err, has_base ? NULL : path, "params file");
    if (has_base) {
      FUZZ_REQUIRE(strstr(err, ": ") != NULL, "params file: message names no file: %s", err);
    }
  }
}

static void check_set(const char *text) {
  sparky_params p, q;
  memset(&p, 0, sizeof p);
  p.M_kg = (sparky_real)15;
  q = p;
  char err[512];
  err[0] = '\0';
  int rc = cli_params_set(&p, text, err, sizeof err);
  if (rc == 0) {
    const char *eq = strchr(text, '=');
    FUZZ_REQUIRE(eq != NULL, "--set '%s' accepted without '='", text);
    char key[64];
    size_t klen = (size_t)(eq - text);
    FUZZ_REQUIRE(klen > 0 && klen < sizeof key, "--set '%s' accepted with key length %zu", text,
                 klen);
    memcpy(key, text, klen);
    key[klen] = '\0';
    sparky_real *field = cli_param_field(&p, key);
    if (field == NULL) { /* a body key: checked, applied by its user (simulate --model full) */
      int body = 0;
      for (size_t i = 0; i < CLI_BODY_KEY_COUNT; ++i)
        body |= strcmp(key, cli_body_keys[i]) == 0;
      FUZZ_REQUIRE(body, "--set accepted unknown key '%s'", key);
      FUZZ_REQUIRE(memcmp(&p, &q, sizeof p) == 0, "--set '%s' (a body key) changed the set", text);
      return;
    }
    FUZZ_REQUIRE(isfinite(*field), "--set '%s' stored %g", text, (double)*field);
    size_t off = (size_t)((char *)field - (char *)&p);
    memcpy((char *)&q + off, field, sizeof *field);
    FUZZ_REQUIRE(memcmp(&p, &q, sizeof p) == 0, "--set '%s' changed other fields", text);
  } else {
    FUZZ_REQUIRE(rc == -1, "cli_params_set returned %d", rc);
    FUZZ_REQUIRE(memcmp(&p, &q, sizeof p) == 0, "--set '%s' failed but changed the parameters",
                 text);
    if (strchr(text, '\n') == NULL) {
      check_message(err, NULL, "--set");
    }
  }
}

static void check_number(const char *text) {
  double v = 12345.0;
  cli_num_status st = cli_parse_double(text, &v);
  FUZZ_REQUIRE(cli_num_status_text(st) != NULL, "no text for status %d", (int)st);
  if (st == CLI_NUM_OK) {
    FUZZ_REQUIRE(isfinite(v), "'%s' parsed as %g", text, v);
    FUZZ_REQUIRE(v == strtod(text, NULL), "'%s' parsed as %.17g, strtod says %.17g", text, v,
                 strtod(text, NULL));
  } else {
    FUZZ_REQUIRE(v == 12345.0, "'%s' failed (%d) but wrote %g", text, (int)st, v);
  }
}

static void check_range(const char *text) {
  cli_range r;
  char err[512];
  err[0] = '\0';
  if (cli_parse_range(text, &r, err, sizeof err) != 0) {
    if (strchr(text, '\n') == NULL) {
      check_message(err, NULL, "--vary");
    }
    return;
  }
  FUZZ_REQUIRE(strlen(r.name) > 0 && strlen(r.name) < sizeof r.name, "--vary '%s': name '%s'", text,
               r.name);
  FUZZ_REQUIRE(isfinite(r.start) && isfinite(r.stop), "--vary '%s': %g..%g", text, r.start, r.stop);
  FUZZ_REQUIRE(r.n >= 1 && r.n <= CLI_VARY_MAX_POINTS, "--vary '%s': n %ld", text, r.n);
  FUZZ_REQUIRE(cli_range_value(&r, 0) == r.start && cli_range_value(&r, r.n - 1) == r.stop,
               "--vary '%s': ends %.17g %.17g", text, cli_range_value(&r, 0),
               cli_range_value(&r, r.n - 1));
  double lo = fmin(r.start, r.stop), hi = fmax(r.start, r.stop);
  long probe[] = {1, r.n / 2, r.n - 2};
  for (size_t i = 0; i < sizeof probe / sizeof probe[0]; ++i) {
    if (probe[i] <= 0 || probe[i] >= r.n - 1) {
      continue;
    }
    double v = cli_range_value(&r, probe[i]);
    FUZZ_REQUIRE(isfinite(v) && v >= lo && v <= hi, "--vary '%s': value %ld is %.17g", text,
                 probe[i], v);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size == 0) {
    return 0;
  }
  uint8_t op = data[0];
  ++data;
  --size;
  switch (op % 4u) {
  case 0: check_params_file(data, size); break;
  default: {
    char *text = as_text(data, size);
    if (op % 4u == 1u) {
      check_set(text);
    } else if (op % 4u == 2u) {
      check_number(text);
    } else {
      check_range(text);
    }
    free(text);
    break;
  }
  }
  return 0;
}

#endif /* FUZZ_CLI_PARAMS */

#ifdef FUZZ_CLI_PROFILE

/* The second column: the torque, or a velocity profile's reference. */
static const double *value_col(const cli_profile *p) {
  return p->kind == CLI_PROFILE_VELOCITY ? p->v_mps : p->torque_Nm;
}

static void check_at(const cli_profile *p, double t, size_t k_expect, int at_knot, size_t knot) {
  sparky_input in;
  cli_profile_at(p, t, &in);
  double v_ref = 0.0, a_ref = 0.0;
  if (p->kind == CLI_PROFILE_VELOCITY) {
    FUZZ_REQUIRE(in.torque_Nm == 0.0, "velocity profile_at(%.17g): torque %g", t,
                 (double)in.torque_Nm);
    cli_profile_ref_at(p, t, &v_ref, &a_ref);
    /* the slope may overflow to an infinity between knots a subnormal apart, never to NaN */
    FUZZ_REQUIRE(!isnan(a_ref), "profile_ref_at(%.17g): slope NaN", t);
  }
  const double *col[3] = {value_col(p), p->theta_rad, p->phi_rad};
  const sparky_real got[3] = {p->kind == CLI_PROFILE_VELOCITY ? v_ref : in.torque_Nm, in.theta_rad,
                              in.phi_rad};
  size_t k = cli_profile_next_knot(p, t);
  FUZZ_REQUIRE(k == k_expect, "next_knot(%.17g) = %zu, expected %zu", t, k, k_expect);
  for (int c = 0; c < 3; ++c) {
    FUZZ_REQUIRE(isfinite(got[c]), "profile_at(%.17g) column %d is %g (knots %zu)", t, c,
                 (double)got[c], p->n);
    if (at_knot) {
      FUZZ_REQUIRE(got[c] == (sparky_real)col[c][knot],
                   "profile_at(knot %zu) column %d: %.17g, knot %.17g", knot, c, (double)got[c],
                   col[c][knot]);
    } else if (k > 0 && k < p->n) {
      double a = col[c][k - 1], b = col[c][k];
      double lo = fmin(a, b), hi = fmax(a, b), tol = 1e-12 * (fabs(a) + fabs(b));
      FUZZ_REQUIRE((double)got[c] >= lo - tol && (double)got[c] <= hi + tol,
                   "profile_at(%.17g) column %d: %.17g outside [%.17g, %.17g]", t, c,
                   (double)got[c], lo, hi);
    }
  }
}

/* One parse of text as a profile of this kind, and its invariants. */
static void fuzz_profile(const char *text, cli_profile_kind kind) {
  cli_profile p;
  memset(&p, 0x5a, sizeof p);
  char err[512];
  err[0] = '\0';
  int rc = cli_profile_parse_kind("fuzz.csv", text, kind, &p, err, sizeof err);
  if (rc != 0) {
    FUZZ_REQUIRE(rc == -1, "cli_profile_parse returned %d", rc);
    FUZZ_REQUIRE(p.n == 0 && p.t_s == NULL && p.torque_Nm == NULL && p.v_mps == NULL &&
                     p.theta_rad == NULL && p.phi_rad == NULL,
                 "failed parse left n = %zu and arrays", p.n);
    check_message(err, "fuzz.csv", "profile");
    return;
  }
  FUZZ_REQUIRE(p.kind == kind && p.n >= 1 && p.n <= CLI_PROFILE_MAX, "profile with %zu knots", p.n);
  FUZZ_REQUIRE((kind == CLI_PROFILE_VELOCITY ? p.torque_Nm : p.v_mps) == NULL,
               "the other kind's column allocated");
  for (size_t i = 0; i < p.n; ++i) {
    FUZZ_REQUIRE(isfinite(p.t_s[i]) && isfinite(value_col(&p)[i]) && isfinite(p.theta_rad[i]) &&
                     isfinite(p.phi_rad[i]),
                 "knot %zu not finite", i);
    FUZZ_REQUIRE(i == 0 || p.t_s[i] > p.t_s[i - 1], "times not increasing at knot %zu", i);
    char why[256];
    FUZZ_REQUIRE(cli_angle_check(CLI_ANGLE_THETA, p.theta_rad[i], why, sizeof why) == 0 &&
                     cli_theta_usable(p.theta_rad[i], why, sizeof why) == 0 &&
                     cli_angle_check(CLI_ANGLE_PHI, p.phi_rad[i], why, sizeof why) == 0,
                 "knot %zu: theta %.17g, phi %.17g accepted out of range", i, p.theta_rad[i],
                 p.phi_rad[i]);
  }
  check_at(&p, nextafter(p.t_s[0], -HUGE_VAL), 0, 0, 0);
  check_at(&p, nextafter(p.t_s[p.n - 1], HUGE_VAL), p.n, 0, 0);
  for (size_t i = 0; i < p.n && i < 64; ++i) {
    check_at(&p, p.t_s[i], i + 1, 1, i);
    if (i + 1 < p.n) {
      double mid = p.t_s[i] + 0.5 * (p.t_s[i + 1] - p.t_s[i]);
      if (mid > p.t_s[i] && mid < p.t_s[i + 1]) {
        check_at(&p, mid, i + 1, 0, 0);
      }
    }
  }
  cli_profile_free(&p);
  FUZZ_REQUIRE(p.n == 0 && p.t_s == NULL, "cli_profile_free left n = %zu", p.n);
}

/* Every input as both kinds: the corpus's torque headers fail the velocity
 * parse (and its message is checked), mutated ones reach either. */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char *text = as_text(data, size);
  fuzz_profile(text, CLI_PROFILE_TORQUE);
  fuzz_profile(text, CLI_PROFILE_VELOCITY);
  free(text);
  return 0;
}

#endif /* FUZZ_CLI_PROFILE */
