/*
 * check_cli.c - Check tests of the sparky-dyn cores: number and range
 * parsing, parameter files and --set, profiles, output formatting, atomic
 * files, eval, simulate (against the analytic answer), sweep, push-pull.
 */
#include <check.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../../firmware/proto/sparky_can.h"
#include "atomic.h"
#include "can/can_cmd.h"
#include "cli.h"
#include "constraint.h"
#include "eval_core.h"
#include "fmt_shortest.h"
#include "ode.h"
#include "output.h"
#include "paramfile.h"
#include "parse.h"
#include "plant_frames.h"
#include "profile.h"
#include "samefile.h"
#include "sim.h"
#include "sim_report.h"
#include "strategy_core.h"
#include "sweep_core.h"
#include "sweep_writer.h"
#include "textfile.h"

#ifndef PARAMS_FILE
#define PARAMS_FILE "data/sparky.params"
#endif

static char tmpdir[256];

static void setup_tmp(void) {
  snprintf(tmpdir, sizeof tmpdir, "/tmp/check_cli.XXXXXX");
  ck_assert_ptr_nonnull(mkdtemp(tmpdir));
}

static void teardown_tmp(void) {
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
  ck_assert_int_eq(system(cmd), 0);
}

static const char *write_tmp(const char *name, const char *text) {
  static char path[400];
  snprintf(path, sizeof path, "%s/%s", tmpdir, name);
  FILE *f = fopen(path, "w");
  ck_assert_ptr_nonnull(f);
  fputs(text, f);
  ck_assert_int_eq(fclose(f), 0);
  return path;
}

static sparky_params default_params(void) {
  sparky_params p;
  char err[1024];
  ck_assert_msg(cli_params_load(PARAMS_FILE, &p, err, sizeof err) == 0, "%s", err);
  return p;
}

/* ---------------------------------------------------------------- parse */

START_TEST(num_ok) {
  double v = 0;
  ck_assert_int_eq(cli_parse_double("1.5", &v), CLI_NUM_OK);
  ck_assert(v == 1.5);
  ck_assert_int_eq(cli_parse_double("  -2e-3 \t", &v), CLI_NUM_OK);
  ck_assert(v == -2e-3);
  ck_assert_int_eq(cli_parse_double("0.10000000000000001", &v), CLI_NUM_OK);
  ck_assert(v == 0.1);
}
END_TEST

START_TEST(num_bad) {
  double v = 7.0;
  ck_assert_int_eq(cli_parse_double("", &v), CLI_NUM_EMPTY);
  ck_assert_int_eq(cli_parse_double("   ", &v), CLI_NUM_EMPTY);
  ck_assert_int_eq(cli_parse_double("abc", &v), CLI_NUM_SYNTAX);
  ck_assert_int_eq(cli_parse_double("1.5kg", &v), CLI_NUM_SYNTAX);
  ck_assert_int_eq(cli_parse_double("1 2", &v), CLI_NUM_SYNTAX);
  ck_assert_int_eq(cli_parse_double("0x1p0", &v), CLI_NUM_SYNTAX); /* decimal only */
  ck_assert_int_eq(cli_parse_double(" -0X.8p1", &v), CLI_NUM_SYNTAX);
  ck_assert_int_eq(cli_parse_double("+0x10", &v), CLI_NUM_SYNTAX);
  ck_assert_int_eq(cli_parse_double("nan", &v), CLI_NUM_NOT_FINITE);
  ck_assert_int_eq(cli_parse_double("-inf", &v), CLI_NUM_NOT_FINITE);
  ck_assert_int_eq(cli_parse_double("infinity", &v), CLI_NUM_NOT_FINITE);
  ck_assert_int_eq(cli_parse_double("1e999", &v), CLI_NUM_NOT_FINITE);
  ck_assert(v == 7.0); /* untouched */
}
END_TEST

START_TEST(count_parse) {
  long n = 0;
  ck_assert_int_eq(cli_parse_count("12", 100, &n), 0);
  ck_assert_int_eq(n, 12);
  ck_assert_int_eq(cli_parse_count("0", 100, &n), -1);
  ck_assert_int_eq(cli_parse_count("-3", 100, &n), -1);
  ck_assert_int_eq(cli_parse_count("101", 100, &n), -1);
  ck_assert_int_eq(cli_parse_count("1.5", 100, &n), -1);
  ck_assert_int_eq(cli_parse_count("", 100, &n), -1);
  ck_assert_int_eq(cli_parse_count("1e2", 1000, &n), -1); /* digits only, as the messages say */
  cli_range r;
  char err[256];
  ck_assert_int_eq(cli_parse_range("theta=0:1:1e2", &r, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "from 1 to 100000000 (in digits)") != NULL, "%s", err);
}
END_TEST

/* Whole numbers of the can tools (ids, seq from 0). */
START_TEST(whole_parse) {
  long n = 7;
  ck_assert_int_eq(cli_parse_whole("0", 0, 255, &n), 0);
  ck_assert_int_eq(n, 0);
  ck_assert_int_eq(cli_parse_whole("255", 0, 255, &n), 0);
  ck_assert_int_eq(n, 255);
  n = 7;
  static const char *const bad[] = {"256", "-0",  "+1",  " 1", "1 ",
                                    "0x1", "1e0", "1.0", "",   "99999999999999999999"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
    ck_assert_msg(cli_parse_whole(bad[i], 0, 255, &n) == -1, "'%s' taken", bad[i]);
    ck_assert_int_eq(n, 7); /* untouched */
  }
  ck_assert_int_eq(cli_parse_whole("3", 4, 9, &n), -1); /* below min */
}
END_TEST

/* The data of the last frame send_frame() made. */
static uint8_t sent_data[8];

/* `can send`'s Command from its options, as it would go on the bus: argv
 * after "send"; 0 and the frame unpacked into *m (zeroed first: the
 * unpacker sets only the signals of the frame's mode), or -1 (refused). */
static int send_frame(const char *const *args, size_t n, struct sparky_can_command_t *m) {
  char *argv[24];
  argv[0] = (char *)"send";
  for (size_t i = 0; i < n; ++i)
    argv[i + 1] = (char *)args[i];
  can_opts o;
  int rc = 0;
  if (can_parse_or_help((int)n + 1, argv, "send", &o, &rc))
    return -1;
  uint8_t d[8];
  if (can_send_command_data(&o, d) != 0)
    return -1;
  memcpy(sent_data, d, sizeof d);
  memset(m, 0, sizeof *m);
  return sparky_can_command_unpack(m, d, 8) == 0 ? 0 : -1;
}
#define SEND(m, ...)                                                                               \
  send_frame((const char *const[]){"--iface", "vcan0", "--node", "1", "--seq", "7", __VA_ARGS__},  \
             sizeof((const char *const[]){"--iface", "vcan0", "--node", "1", "--seq", "7",         \
                                          __VA_ARGS__}) /                                          \
                 sizeof(const char *),                                                             \
             m)

/* --mode velocity --velocity V: Command Mode 3 with VelocitySetpoint V (the
 * DBC's range, through the generated code), none of the other modes'
 * options; the other modes refuse --velocity. */
START_TEST(can_send_velocity) {
  struct sparky_can_command_t m;
  ck_assert_int_eq(SEND(&m, "--mode", "velocity", "--velocity", "0.25"), 0);
  ck_assert_uint_eq(m.mode, SPARKY_CAN_COMMAND_MODE_VELOCITY_CHOICE);
  ck_assert_uint_eq(m.seq, 7);
  ck_assert_double_eq_tol(sparky_can_command_velocity_setpoint_decode(m.velocity_setpoint), 0.25,
                          1e-9);
  for (size_t i = 4; i < 8; ++i) /* where Theta and Phi are in the other modes: zero */
    ck_assert_uint_eq(sent_data[i], 0);
  static const char *const ok[] = {"-5", "5", "0", "-0.001"};
  for (size_t i = 0; i < sizeof ok / sizeof ok[0]; ++i) {
    ck_assert_msg(SEND(&m, "--mode", "velocity", "--velocity", ok[i]) == 0, "%s refused", ok[i]);
    ck_assert_double_eq_tol(sparky_can_command_velocity_setpoint_decode(m.velocity_setpoint),
                            atof(ok[i]), 1e-9);
  }
  static const char *const bad[] = {"5.001", "-5.001", "nan", "inf", "x", "", "0x1p0"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i)
    ck_assert_msg(SEND(&m, "--mode", "velocity", "--velocity", bad[i]) == -1, "'%s' taken", bad[i]);
  ck_assert_int_eq(SEND(&m, "--mode", "velocity"), -1); /* --velocity required */
  static const char *const others[][2] = {{"--setpoint", "1"},
                                          {"--theta", "1"},
                                          {"--phi", "0.1"},
                                          {"--contact-mode", "push"},
                                          {"--direction", "forward"}};
  for (size_t i = 0; i < sizeof others / sizeof others[0]; ++i)
    ck_assert_msg(SEND(&m, "--mode", "velocity", "--velocity", "0.1", others[i][0], others[i][1]) ==
                      -1,
                  "velocity with %s taken", others[i][0]);
  ck_assert_int_eq(SEND(&m, "--mode", "torque", "--setpoint", "1", "--velocity", "0.1"), -1);
  ck_assert_int_eq(SEND(&m, "--mode", "accel", "--setpoint", "1", "--velocity", "0.1"), -1);
  ck_assert_int_eq(SEND(&m, "--mode", "idle", "--velocity", "0.1"), -1);
  /* the other modes as before */
  ck_assert_int_eq(SEND(&m, "--mode", "torque", "--setpoint", "6", "--theta", "1.2"), 0);
  ck_assert_uint_eq(m.mode, SPARKY_CAN_COMMAND_MODE_TORQUE_CHOICE);
  ck_assert_double_eq_tol(sparky_can_command_torque_setpoint_decode(m.torque_setpoint), 6.0, 1e-9);
  ck_assert_double_eq_tol(sparky_can_command_theta_decode(m.theta), 1.2, 1e-4); /* its step */
  ck_assert_int_eq(SEND(&m, "--mode", "idle"), 0);
  ck_assert_uint_eq(m.mode, SPARKY_CAN_COMMAND_MODE_IDLE_CHOICE);
  ck_assert_int_eq(SEND(&m, "--mode", "fast"), -1);
}
END_TEST

START_TEST(range_ok) {
  cli_range r;
  char err[256];
  ck_assert_int_eq(cli_parse_range("theta=0.2:1.4:7", &r, err, sizeof err), 0);
  ck_assert_str_eq(r.name, "theta");
  ck_assert_int_eq(r.n, 7);
  ck_assert(cli_range_value(&r, 0) == 0.2);
  ck_assert(cli_range_value(&r, 6) == 1.4);
  ck_assert(fabs(cli_range_value(&r, 3) - 0.8) < 1e-15);
  ck_assert_int_eq(cli_parse_range("M=5:5:1", &r, err, sizeof err), 0);
  ck_assert(cli_range_value(&r, 0) == 5.0);
  ck_assert_int_eq(cli_parse_range("torque=40:0:3", &r, err, sizeof err),
                   0); /* descending is fine */
  ck_assert(cli_range_value(&r, 1) == 20.0);
}
END_TEST

/* A decimal grid's points are the doubles nearest their decimals (0 exact),
 * whatever the rounding of the step; other grids stay inside their ends. */
START_TEST(range_decimal_points) {
  cli_range r;
  char err[256];
  ck_assert_int_eq(cli_parse_range("theta=-0.5:1:4", &r, err, sizeof err), 0);
  ck_assert(r.lattice == 1);
  const double quarter[] = {-0.5, 0.0, 0.5, 1.0};
  for (long i = 0; i < 4; ++i) {
    ck_assert_msg(cli_range_value(&r, i) == quarter[i], "point %ld: %.17g", i,
                  cli_range_value(&r, i));
  }
  ck_assert(!signbit(cli_range_value(&r, 1)));
  /* the default theta grid of push-pull and envelope: 0.1 + 0.025 i */
  ck_assert_int_eq(cli_parse_range("theta=0.1:1.5:57", &r, err, sizeof err), 0);
  for (long i = 0; i < 57; ++i) {
    char dec[32];
    snprintf(dec, sizeof dec, "%ld.%03ld", (100 + 25 * i) / 1000, (100 + 25 * i) % 1000);
    ck_assert_msg(cli_range_value(&r, i) == strtod(dec, NULL),
                  "0.1:1.5:57 point %ld: %.17g, want %s", i, cli_range_value(&r, i), dec);
  }
  ck_assert_int_eq(cli_parse_range("mu3=0:1:5", &r, err, sizeof err),
                   0); /* step 0.25: two digits */
  ck_assert(r.lattice == 1 && cli_range_value(&r, 3) == 0.75);
  ck_assert_int_eq(cli_parse_range("phi=-0.6:0.6:49", &r, err, sizeof err), 0);
  ck_assert(cli_range_value(&r, 24) == 0.0 && cli_range_value(&r, 7) == -0.425);
  /* no decimal lattice: a third, too many digits, ends near the double range */
  const char *other[] = {"x=0:1:4", "x=0:1e-12:7", "x=1.23456789012:2:3", "x=-1.7e308:1.7e308:4",
                         "x=1.7e308:-1.7e308:1000"};
  for (size_t k = 0; k < sizeof other / sizeof other[0]; ++k) {
    ck_assert_int_eq(cli_parse_range(other[k], &r, err, sizeof err), 0);
    ck_assert_msg(r.lattice == 0, "%s taken as a decimal lattice", other[k]);
    double lo = fmin(r.start, r.stop), hi = fmax(r.start, r.stop);
    for (long i = 0; i < r.n; ++i) {
      double v = cli_range_value(&r, i);
      ck_assert_msg(isfinite(v) && v >= lo && v <= hi, "%s point %ld: %.17g", other[k], i, v);
    }
    ck_assert(cli_range_value(&r, 0) == r.start && cli_range_value(&r, r.n - 1) == r.stop);
  }
  ck_assert_int_eq(cli_parse_range("x=0:1:4", &r, err, sizeof err), 0);
  ck_assert(cli_range_value(&r, 1) == 1.0 / 3.0 && cli_range_value(&r, 2) == 2.0 / 3.0);
  /* thirds of -1:1: one rounding each, where a convex combination gives
   * -0.3333333333333334 and 0.33333333333333326 */
  ck_assert_int_eq(cli_parse_range("x=-1:1:4", &r, err, sizeof err), 0);
  ck_assert(cli_range_value(&r, 1) == -1.0 / 3.0 && cli_range_value(&r, 2) == 1.0 / 3.0);
}
END_TEST

START_TEST(range_bad) {
  cli_range r;
  char err[256];
  const char *bad[] = {"theta",        "=1:2:3",        "theta=1:2",   "theta=1:2:3:4",
                       "theta=a:2:3",  "theta=1:nan:3", "theta=1:2:0", "theta=1:2:x",
                       "theta=1:2:1",  "theta=1:2:-4",  "theta=:2:3",  "theta=1:inf:3",
                       "theta=1:2:2.5"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
    ck_assert_msg(cli_parse_range(bad[i], &r, err, sizeof err) == -1, "accepted %s", bad[i]);
    ck_assert_msg(strlen(err) > 0 && strchr(err, '\n') == NULL, "message for %s", bad[i]);
  }
}
END_TEST

/* cli_common_parse on a copy of args (getopt_long permutes argv). */
static int parse_args(const char *const *args, int argc, cli_common *c) {
  static char buf[16][64];
  static char *argv[17];
  ck_assert_int_le(argc, 16);
  for (int i = 0; i < argc; ++i) {
    snprintf(buf[i], sizeof buf[i], "%s", args[i]);
    argv[i] = buf[i];
  }
  argv[argc] = NULL;
  memset(c, 0, sizeof *c);
  return cli_common_parse(argc, argv, CLI_OPT_INPUT | CLI_OPT_DIR | CLI_OPT_MODE, NULL, NULL, NULL,
                          c);
}

/* The angles' open ranges, the degrees hint only beyond a full turn, and
 * the regular range of theta whose printed ends are themselves accepted. */
START_TEST(angle_ranges) {
  char why[256];
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, 1.0, why, sizeof why), 0);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, nextafter(M_PI, 0.0), why, sizeof why), 0);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, 0x1p-1074, why, sizeof why), 0);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, 0.0, why, sizeof why), -1);
  ck_assert_str_eq(why, "must be in (0, pi) rad (0 < theta < 3.14159)");
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, M_PI, why, sizeof why), -1);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, NAN, why, sizeof why), -1);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, 70.0, why, sizeof why), -1);
  ck_assert_str_eq(why,
                   "must be in (0, pi) rad (0 < theta < 3.14159); 70 looks like degrees: 70 deg = "
                   "1.22173 rad");
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, 3.2, why, sizeof why), -1);
  ck_assert_ptr_null(strstr(why, "degrees")); /* within a turn: no guess */
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, 180.0, why, sizeof why), -1);
  ck_assert_ptr_null(strstr(why, "degrees")); /* 180 deg is pi: out of range as degrees too */
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_THETA, -10.0, why, sizeof why), -1);
  ck_assert_ptr_null(strstr(why, "degrees"));
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_PHI, -1.5707, why, sizeof why), 0);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_PHI, 0.0, why, sizeof why), 0);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_PHI, M_PI_2, why, sizeof why), -1);
  ck_assert_str_eq(why, "must be in (-pi/2, pi/2) rad (-1.5708 < phi < 1.5708)");
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_PHI, -10.0, why, sizeof why), -1);
  ck_assert_msg(strstr(why, "; -10 looks like degrees: -10 deg = -0.174533 rad") != NULL, "%s",
                why);
  ck_assert_int_eq(cli_angle_check(CLI_ANGLE_PHI, 95.0, why, sizeof why), -1);
  ck_assert_ptr_null(strstr(why, "degrees")); /* 95 deg is beyond pi/2 as well */
  ck_assert_int_eq(cli_theta_usable(1.0, why, sizeof why), 0);
  ck_assert_int_eq(cli_theta_usable(0.0005, why, sizeof why), -1);
  ck_assert_str_eq(
      why, "sin(theta) = 0.000499999979 is below 0.001 (SPARKY_SIN_THETA_MIN): the model is "
           "singular there; it needs 0.0010000002 <= theta <= 3.1405926 rad");
  ck_assert_int_eq(cli_theta_usable(0.0010000002, why, sizeof why), 0);
  ck_assert_int_eq(cli_theta_usable(3.1405926, why, sizeof why), 0);
  ck_assert_int_eq(cli_theta_usable(0.0010000001, why, sizeof why), -1);
  ck_assert_int_eq(cli_theta_usable(3.1405927, why, sizeof why), -1);
  /* the library agrees: geometry flagged exactly where refused */
  sparky_params p = default_params();
  const double at[4] = {0.0010000001, 0.0010000002, 3.1405926, 3.1405927};
  for (int i = 0; i < 4; ++i) {
    sparky_input in = {(sparky_real)at[i], 0.1, 1.0};
    sparky_state st;
    (void)sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
    ck_assert_int_eq((st.flags & SPARKY_FLAG_GEOMETRY) != 0u,
                     cli_theta_usable(at[i], why, sizeof why) != 0);
  }
}
END_TEST

START_TEST(common_parse_exact_names) {
  cli_common c;
  const char *whole[] = {"eval", "--params",    PARAMS_FILE, "--torque",
                         "5",    "--theta=1.2", "--set=M=7"};
  ck_assert_int_eq(parse_args(whole, 7, &c), CLI_OK);
  ck_assert(c.in.torque_Nm == 5.0 && c.in.theta_rad == 1.2 && c.nsets == 1);
  /* unique prefixes, which getopt_long would take for --torque, --theta,
   * --verbose, --quiet */
  const char *prefixes[][2] = {{"--tor", "5"},   {"--tor=5", NULL}, {"--thet", "1"},
                               {"--verb", NULL}, {"--qui=1", NULL}, {"--dir", "forward"}};
  for (size_t i = 0; i < sizeof prefixes / sizeof prefixes[0]; ++i) {
    const char *args[] = {"eval", "--params", PARAMS_FILE, prefixes[i][0], prefixes[i][1]};
    ck_assert_msg(parse_args(args, prefixes[i][1] != NULL ? 5 : 4, &c) == CLI_USAGE, "accepted %s",
                  prefixes[i][0]);
  }
}
END_TEST

/* ---------------------------------------------------------------- params */

START_TEST(params_default_file) {
  sparky_params p = default_params();
  ck_assert(p.m1_kg == 1.5);
  ck_assert(p.M_kg == 15.0);
  ck_assert(p.T_max_Nm == 30.0);
  /* Newton-Euler: the printed sign makes a forward lean brake the robot. */
  ck_assert(p.eq6_inertia == 1.0);
  ck_assert_int_eq(sparky_params_validate(&p), SPARKY_OK);
}
END_TEST

/* cli_params_load_origin on path: 0 and the set in *p, or -1 with err
 * containing needle. */
static int load_overlay(const char *path, sparky_params *p, cli_param_origin *o,
                        const char *needle) {
  char err[8192];
  err[0] = '\0';
  int rc = cli_params_load_origin(path, p, o, err, sizeof err);
  if (needle == NULL) {
    ck_assert_msg(rc == 0, "%s", err);
  } else {
    ck_assert_int_eq(rc, -1);
    ck_assert_msg(strstr(err, needle) != NULL, "'%s' lacks '%s'", err, needle);
    ck_assert(strchr(err, '\n') == NULL);
  }
  return rc;
}

/* A file that says 'base = default' or 'base = FILE' gives only the keys
 * it overrides; bases nest (relative to the file naming them), every file
 * is as strict as a whole one, and errors name the file that has them. */
START_TEST(params_overlay) {
  static cli_param_origin o; /* too large for the stack */
  sparky_params p, want = default_params();
  char path[600], base[600];
  const char *top = write_tmp("top.params", "# small override\nbase = default\n\nM = 20 # kg\n");
  snprintf(path, sizeof path, "%s", top);
  load_overlay(path, &p, &o, NULL);
  want.M_kg = 20.0;
  ck_assert(memcmp(&p, &want, sizeof p) == 0);
  ck_assert_uint_eq(o.nfiles, 2);
  ck_assert_str_eq(o.files[0], path);
  ck_assert_msg(strstr(o.files[1], "data/sparky.params") != NULL, "%s", o.files[1]);
  ck_assert(o.file_of[2] == 0 && o.line_of[2] == 4); /* M here */
  ck_assert(o.file_of[0] == 1 && o.line_of[0] > 0);  /* m1 from the default set */
  /* not $SPARKY_DYN_PARAMS, which may name the overlay itself */
  ck_assert_int_eq(setenv("SPARKY_DYN_PARAMS", path, 1), 0);
  load_overlay(path, &p, &o, NULL);
  ck_assert_int_eq(unsetenv("SPARKY_DYN_PARAMS"), 0);
  /* a chain: relative to the file that names the base */
  snprintf(base, sizeof base, "%s/sub", tmpdir);
  ck_assert_int_eq(mkdir(base, 0700), 0);
  const char *mid = write_tmp("sub/mid.params", "base = ../top.params\nmu3 = 0.25\nM = 30\n");
  snprintf(path, sizeof path, "%s", mid);
  load_overlay(path, &p, &o, NULL);
  ck_assert(p.M_kg == 30.0 && p.mu3 == 0.25 && p.m2_kg == want.m2_kg);
  ck_assert_uint_eq(o.nfiles, 3);
  ck_assert(o.file_of[2] == 0 && o.line_of[2] == 3);
  int lines[CLI_PARAM_COUNT];
  char err[8192];
  ck_assert_msg(cli_params_load_lines(path, &p, lines, err, sizeof err) == 0, "%s", err);
  ck_assert(lines[2] == 3 && lines[6] == 2);
  /* errors, each named by its own file and line */
  write_tmp("bad.params", "base = default\nM = nan\n");
  snprintf(path, sizeof path, "%s", write_tmp("over-bad.params", "base = bad.params\nmu3 = 0.1\n"));
  snprintf(base, sizeof base, "%s/bad.params:2: key 'M': value 'nan' is not finite", tmpdir);
  load_overlay(path, &p, &o, base);
  snprintf(path, sizeof path, "%s", write_tmp("nofile.params", "base = none.params\n"));
  snprintf(base, sizeof base, "nofile.params:1: base = none.params: %s/none.params: cannot open",
           tmpdir);
  load_overlay(path, &p, &o, base);
  snprintf(path, sizeof path, "%s", write_tmp("self.params", "base = self.params\nM = 2\n"));
  load_overlay(path, &p, &o, "self.params:1: base = self.params: ");
  load_overlay(path, &p, &o, "is in the chain already: the bases form a cycle");
  write_tmp("ping.params", "base = pong.params\n");
  snprintf(path, sizeof path, "%s", write_tmp("pong.params", "base = ping.params\n"));
  load_overlay(path, &p, &o, "ping.params:1: base = pong.params: ");
  load_overlay(path, &p, &o, "the bases form a cycle");
  load_overlay(write_tmp("after.params", "M = 20\nbase = default\n"), &p, &o,
               "after.params:2: 'base' must come before the keys");
  load_overlay(write_tmp("twice.params", "base = default\nbase = default\n"), &p, &o,
               "twice.params:2: 'base' given twice (first on line 1)");
  load_overlay(write_tmp("empty.params", "base =\n"), &p, &o,
               "empty.params:1: 'base' needs 'default' or a parameter file's name");
  load_overlay(write_tmp("dup.params", "base = default\nM = 1\nM = 2\n"), &p, &o,
               "dup.params:3: key 'M': duplicate (first given on line 2)");
  load_overlay(write_tmp("unk.params", "base = default\nm9 = 2\n"), &p, &o,
               "unk.params:2: unknown key 'm9'");
  load_overlay(write_tmp("colon.params", "base: default\n"), &p, &o, "colon.params:1:");
  load_overlay(write_tmp("sec.params", "[robot]\nbase = default\n"), &p, &o,
               "sec.params:1: sections");
  load_overlay(
      write_tmp("small.params", "M = 20\n"), &p, &o,
      "small.params: key 'm1' is missing (every key must be given, or a first line 'base = "
      "default' overlays the default set)");
  /* a chain of CLI_PARAM_MAX_FILES files: f1 .. f7 and the default set */
  for (int i = 1; i <= 8; ++i) {
    char name[32], text[64];
    snprintf(name, sizeof name, "f%d.params", i);
    snprintf(text, sizeof text, i == 7 ? "base = default\nm1 = %d\n" : "base = f%d.params\n",
             i + 1);
    write_tmp(name, i == 8 ? "base = f1.params\n" : text);
  }
  snprintf(path, sizeof path, "%s/f1.params", tmpdir);
  load_overlay(path, &p, &o, NULL);
  ck_assert(o.nfiles == CLI_PARAM_MAX_FILES && p.m1_kg == 8.0 && o.file_of[0] == 6);
  snprintf(path, sizeof path, "%s/f8.params", tmpdir);
  load_overlay(path, &p, &o, "f7.params:1: base = default: too deep (at most 8 files");
}
END_TEST

/* Copy of the default file with one line replaced / appended. */
static const char *params_variant(const char *drop_key, const char *extra) {
  FILE *f = fopen(PARAMS_FILE, "r");
  ck_assert_ptr_nonnull(f);
  static char text[8192];
  text[0] = '\0';
  char line[512];
  while (fgets(line, sizeof line, f) != NULL) {
    char key[64] = "";
    if (drop_key != NULL && sscanf(line, " %63[A-Za-z0-9_]", key) == 1 &&
        strcmp(key, drop_key) == 0) {
      continue;
    }
    strncat(text, line, sizeof text - strlen(text) - 1);
  }
  fclose(f);
  if (extra != NULL)
    strncat(text, extra, sizeof text - strlen(text) - 1);
  return write_tmp("p.params", text);
}

static void expect_load_error(const char *path, const char *needle1, const char *needle2) {
  sparky_params p;
  char err[1024];
  ck_assert_int_eq(cli_params_load(path, &p, err, sizeof err), -1);
  ck_assert_msg(strstr(err, needle1) != NULL, "'%s' lacks '%s'", err, needle1);
  if (needle2 != NULL)
    ck_assert_msg(strstr(err, needle2) != NULL, "'%s' lacks '%s'", err, needle2);
  ck_assert(strchr(err, '\n') == NULL);
}

START_TEST(params_errors) {
  /* Each message names the file, the line and the key. */
  expect_load_error(write_tmp("a.params", "m1 = 1\nfoo = 3\n"), "a.params:2:", "'foo'");
  expect_load_error(params_variant(NULL, "m2 = 3\n"),
                    ":28:", "'m2': duplicate (first given on line 14)");
  expect_load_error(params_variant("mu3", "mu3 =\n"), "'mu3'", "missing");
  expect_load_error(params_variant("mu3", "mu3 = abc\n"), "'mu3': value 'abc' is not a number",
                    NULL);
  expect_load_error(params_variant("g", "g = nan\n"), "'g'", "not finite");
  expect_load_error(params_variant("g", "g = inf\n"), "'g'", "not finite");
  expect_load_error(params_variant("g", "g = 9.81 m/s\n"), "'g'", "not a number");
  expect_load_error(params_variant("T_max", NULL), "key 'T_max' is missing", NULL);
  expect_load_error(params_variant(NULL, "[robot]\nm1 = 2\n"), ":28:", "sections ('[robot]')");
  /* a header with no key after it, and an empty one */
  expect_load_error(params_variant(NULL, "[robot]\n"), ":28:", "sections");
  expect_load_error(params_variant(NULL, "  [] # none\n"), ":28:", "sections ('[]')");
  expect_load_error(params_variant(NULL, "\f[robot]\n"), ":28:", "sections ('[robot]')");
  expect_load_error(params_variant(NULL, "just words\n"), ":28:", "expected 'key = value'");
  char longline[400];
  memset(longline, 'x', sizeof longline);
  longline[sizeof longline - 2] = '\n';
  longline[sizeof longline - 1] = '\0';
  expect_load_error(write_tmp("long.params", longline), "long.params:1:", "too long");
  expect_load_error("/nonexistent/x.params", "/nonexistent/x.params", "cannot open");
}
END_TEST

/* Defect 12: exactly `key = value` with '#' comments. */
START_TEST(params_format_strict) {
  expect_load_error(params_variant("M", "M: 30\n"), ":27: key 'M':", "':' is not a delimiter");
  expect_load_error(params_variant("M", "M = 15 ; c\n"), ":27: key 'M':", "';'");
  expect_load_error(params_variant(NULL, "; note\n"), ":28:", "';'");
  /* Missing key: the file, no line number. */
  sparky_params p;
  char err[1024];
  ck_assert_int_eq(cli_params_load(params_variant("T_max", NULL), &p, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "p.params: key 'T_max' is missing") != NULL, "%s", err);
  /* Comments of any length; '#' right after the value. */
  char comment[600];
  memset(comment, 'c', sizeof comment);
  comment[0] = '#';
  comment[sizeof comment - 2] = '\n';
  comment[sizeof comment - 1] = '\0';
  ck_assert_msg(cli_params_load(params_variant(NULL, comment), &p, err, sizeof err) == 0, "%s",
                err);
  ck_assert_msg(cli_params_load(params_variant("M", "M = 31#kg\n"), &p, err, sizeof err) == 0, "%s",
                err);
  ck_assert(p.M_kg == 31.0);
  /* Lines: where each key was given. */
  int lines[CLI_PARAM_COUNT];
  ck_assert_msg(
      cli_params_load_lines(params_variant("M", "M = 32\n"), &p, lines, err, sizeof err) == 0, "%s",
      err);
  ck_assert_int_eq(lines[2], 27);
  ck_assert_int_eq(lines[1], 14);
  /* The limit is CLI_PARAM_MAX_LINE characters of key = value. */
  char at[CLI_PARAM_MAX_LINE + 8], over[CLI_PARAM_MAX_LINE + 8];
  snprintf(at, sizeof at, "M = 3%0*d\n", CLI_PARAM_MAX_LINE - 5, 0);
  snprintf(over, sizeof over, "M = 3%0*d\n", CLI_PARAM_MAX_LINE - 4, 0);
  ck_assert_int_eq((int)strlen(at), CLI_PARAM_MAX_LINE + 1);
  ck_assert_msg(cli_params_load(params_variant("M", at), &p, err, sizeof err) == 0, "%s", err);
  expect_load_error(params_variant("M", over), ":27:", "too long");
}
END_TEST

/* Defect 3: each key's own range, with the reason. */
static void expect_key_error(const char *key, double v, const char *needle) {
  sparky_params p = default_params();
  *cli_param_field(&p, key) = v;
  size_t idx = 0;
  while (strcmp(cli_param_keys[idx], key) != 0)
    ++idx;
  char reason[512];
  ck_assert_int_eq(cli_param_key_check(&p, idx, reason, sizeof reason), -1);
  ck_assert_msg(strstr(reason, needle) != NULL, "%s=%g: '%s' lacks '%s'", key, v, reason, needle);
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (i != idx && strcmp(key, "e_y") != 0) {
      ck_assert_msg(cli_param_key_check(&p, i, reason, sizeof reason) == 0, "%s blamed for %s",
                    cli_param_keys[i], key);
    }
  }
  ck_assert_int_ne(sparky_params_validate(&p), SPARKY_OK); /* the library agrees */
}

START_TEST(params_key_check) {
  sparky_params p = default_params();
  char reason[512];
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i)
    ck_assert_int_eq(cli_param_key_check(&p, i, reason, sizeof reason), 0);
  expect_key_error("m2", -3, "must be positive");
  expect_key_error("m2", 0, "must be positive");
  expect_key_error("m2", 1e-4, "below 1e-3");
  expect_key_error("r1", 5e-4, "below 1e-3");
  expect_key_error("g", 2e6, "exceeds 1e6");
  expect_key_error("T_max", -1, "positive");
  expect_key_error("mu3", -0.1, "negative");
  expect_key_error("mu_L", 2e6, "exceeds 1e6");
  expect_key_error("l_L", 0.5, "e_y/2");
  expect_key_error("eq6_inertia", 0, "-1 nor +1");
  *cli_param_field(&p, "m2") = 1e-4;
  ck_assert_int_eq(cli_param_key_check(&p, 1, reason, sizeof reason), -1);
  ck_assert(strstr(reason, "exceeds") == NULL);
  /* at the limits: accepted */
  p = default_params();
  p.m2_kg = 1e-3;
  p.mu3 = 0.0;
  p.M_kg = 1e6;
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i)
    ck_assert_int_eq(cli_param_key_check(&p, i, reason, sizeof reason), 0);
  ck_assert_int_eq(sparky_params_validate(&p), SPARKY_OK);
}
END_TEST

START_TEST(params_set) {
  sparky_params p = default_params();
  char err[512];
  ck_assert_int_eq(cli_params_set(&p, "M=42.5", err, sizeof err), 0);
  ck_assert(p.M_kg == 42.5);
  ck_assert_int_eq(cli_params_set(&p, "mu3=0", err, sizeof err), 0);
  ck_assert(p.mu3 == 0.0);
  ck_assert_int_eq(cli_params_set(&p, "zz=1", err, sizeof err), -1);
  ck_assert(strstr(err, "unknown key 'zz'") != NULL);
  ck_assert_int_eq(cli_params_set(&p, "M", err, sizeof err), -1);
  ck_assert_int_eq(cli_params_set(&p, "M=", err, sizeof err), -1);
  ck_assert(strstr(err, "'M'") != NULL);
  ck_assert_int_eq(cli_params_set(&p, "M=heavy", err, sizeof err), -1);
  ck_assert_int_eq(cli_params_set(&p, "M=nan", err, sizeof err), -1);
  ck_assert(p.M_kg == 42.5);
  ck_assert_int_eq(cli_params_set(&p, "M=-1", err, sizeof err),
                   0); /* parsed; validation rejects it */
  ck_assert_int_eq(sparky_params_validate(&p), SPARKY_ERR_MASS);
}
END_TEST

/* The body keys: optional in a whole file, read by cli_params_load_body,
 * skipped by cli_params_load (the set unchanged), each once; --set checks
 * and skips them, cli_params_set_body applies them. */
START_TEST(params_body_keys) {
  char err[1024];
  sparky_params p, q;
  cli_body_set b;
  ck_assert_msg(cli_params_load(PARAMS_FILE, &q, err, sizeof err) == 0, "%s", err);
  ck_assert_msg(cli_params_load_body(PARAMS_FILE, &b, err, sizeof err) == 0, "%s", err);
  ck_assert(!b.given[0] && !b.given[1] && !b.given[2]);
  const char *path = params_variant(NULL, "J_w = 0.25\nrestitution = 1\n");
  ck_assert_msg(cli_params_load(path, &p, err, sizeof err) == 0, "%s", err);
  ck_assert(memcmp(&p, &q, sizeof p) == 0);
  ck_assert_msg(cli_params_load_body(path, &b, err, sizeof err) == 0, "%s", err);
  ck_assert(b.given[0] && b.value[0] == 0.25 && !b.given[1] && b.given[2] && b.value[2] == 1.0);
  ck_assert_msg(strstr(b.where[0], "p.params:") != NULL, "%s", b.where[0]);
  expect_load_error(params_variant(NULL, "I2 = 1\nI2 = 2\n"), "key 'I2'", "duplicate");
  expect_load_error(params_variant(NULL, "J_w = nan\n"), "key 'J_w'", "not finite");
  ck_assert_int_eq(cli_params_set(&p, "I2=0.5", err, sizeof err), 0);
  ck_assert(memcmp(&p, &q, sizeof p) == 0);
  ck_assert_int_eq(cli_params_set(&p, "I2=much", err, sizeof err), -1);
  ck_assert_int_eq(cli_params_set_body(&b, "I2=0.5", err, sizeof err), 1);
  ck_assert(b.given[1] && b.value[1] == 0.5 && strcmp(b.where[1], "--set I2=0.5") == 0);
  ck_assert_int_eq(cli_params_set_body(&b, "M=3", err, sizeof err), 0);
  ck_assert_int_eq(cli_params_set_body(&b, "J_w=", err, sizeof err), -1);
}
END_TEST

START_TEST(params_default_path_env) {
  char out[512], err[1024];
  setenv("SPARKY_DYN_PARAMS", "/some/where.params", 1);
  ck_assert_int_eq(cli_params_default_path(out, sizeof out, err, sizeof err), 0);
  ck_assert_str_eq(out, "/some/where.params");
  unsetenv("SPARKY_DYN_PARAMS");
}
END_TEST

/* --------------------------------------------------------------- profile */

START_TEST(profile_ok) {
  cli_profile p;
  char err[512];
  ck_assert_int_eq(cli_profile_parse("p.csv",
                                     "# comment\nt,torque,theta,phi\n0,0,1,0.1\n\n2,20,1.2,0.3\n",
                                     &p, err, sizeof err),
                   0);
  ck_assert_uint_eq(p.n, 2);
  sparky_input in;
  cli_profile_at(&p, 1.0, &in);
  ck_assert(fabs(in.torque_Nm - 10.0) < 1e-12);
  ck_assert(fabs(in.theta_rad - 1.1) < 1e-12);
  ck_assert(fabs(in.phi_rad - 0.2) < 1e-12);
  cli_profile_at(&p, -5.0, &in); /* held before the first knot */
  ck_assert(in.torque_Nm == 0.0);
  cli_profile_at(&p, 9.0, &in); /* and after the last */
  ck_assert(in.torque_Nm == 20.0);
  ck_assert_uint_eq(cli_profile_next_knot(&p, 0.0), 1);
  ck_assert_uint_eq(cli_profile_next_knot(&p, 2.0), 2);
  cli_profile_free(&p);
  /* columns in another order */
  ck_assert_int_eq(
      cli_profile_parse("p.csv", "phi,theta,t,torque\n0.1,1,0,5\n", &p, err, sizeof err), 0);
  cli_profile_at(&p, 0.0, &in);
  ck_assert(in.torque_Nm == 5.0 && in.theta_rad == 1.0 && in.phi_rad == 0.1);
  cli_profile_free(&p);
}
END_TEST

/* A segment holding a value gives exactly that value between its knots (the
 * plain convex combination gave 30.000000000000004 for 61 of 1000 times
 * here: above a T_max of 30, a torque violation the profile never asked
 * for), and a moving one never leaves its ends. */
START_TEST(profile_between_knots_exact) {
  cli_profile p;
  char err[512];
  ck_assert_int_eq(cli_profile_parse("p.csv", "t,torque,theta,phi\n0,30,1.2,0.1\n2,30,1.2,-0.3\n",
                                     &p, err, sizeof err),
                   0);
  for (int i = 0; i <= 1000; ++i) {
    sparky_input in;
    cli_profile_at(&p, (double)i * 0.002, &in);
    ck_assert_msg(in.torque_Nm == 30.0 && in.theta_rad == 1.2, "t=%g: torque %.17g theta %.17g",
                  (double)i * 0.002, in.torque_Nm, in.theta_rad);
    ck_assert(in.phi_rad <= 0.1 && in.phi_rad >= -0.3);
  }
  cli_profile_free(&p);
  for (int i = 0; i <= 1000; ++i) {
    double v = cli_lerp(5.0, 3.0, (double)i / 1000.0);
    ck_assert(v >= 3.0 && v <= 5.0);
  }
  ck_assert(cli_lerp(5.0, 3.0, 0.0) == 5.0 && cli_lerp(5.0, 3.0, 1.0) == 3.0);
  ck_assert(cli_lerp(-1e308, 1e308, 0.5) == 0.0); /* b - a would overflow */
}
END_TEST

static void expect_profile_error(const char *text, const char *needle) {
  cli_profile p;
  char err[512];
  ck_assert_int_eq(cli_profile_parse("p.csv", text, &p, err, sizeof err), -1);
  ck_assert_msg(strstr(err, needle) != NULL, "'%s' lacks '%s'", err, needle);
  ck_assert(strchr(err, '\n') == NULL);
}

START_TEST(profile_errors) {
  expect_profile_error("", "empty profile");
  expect_profile_error("t,torque,theta,phi\n", "no data rows");
  expect_profile_error("t,torque,theta\n0,1,1\n", "p.csv:1: header");
  expect_profile_error("t,torque,theta,psi\n0,1,1,0\n", "column 'psi': unknown");
  expect_profile_error("t,torque,t,phi\n", "duplicate");
  expect_profile_error("t,torque,theta,phi\n0,1,1,0\n1,x,1,0\n",
                       "p.csv:3: column 'torque': value 'x' is not a number");
  expect_profile_error("t,torque,theta,phi\n0,1,nan,0\n", "p.csv:2: column 'theta'");
  expect_profile_error("t,torque,theta,phi\n0,1,1,inf\n", "not finite");
  expect_profile_error("t,torque,theta,phi\n0,1,1,0\n0,1,1,0\n", "p.csv:3: column 't'");
  expect_profile_error("t,torque,theta,phi\n1,1,1,0\n0.5,1,1,0\n", "t must increase");
  /* the times as typed, not 0.10000000000000001 */
  expect_profile_error(
      "t,torque,theta,phi\n0.2,1,1,0\n0.1,1,1,0\n",
      "p.csv:3: column 't': 0.1 is not after the previous time 0.2 (t must increase)");
  expect_profile_error("t,torque,theta,phi\n0,1,1\n", "p.csv:2: expected 4 fields");
  expect_profile_error("t,torque,theta,phi\n0,1,1,0,\n", "expected 4 fields");
  expect_profile_error("t,torque,theta,phi\n0,,1,0\n", "column 'torque'");
  /* angles outside their ranges, with the line (degrees by mistake) */
  expect_profile_error(
      "t,torque,theta,phi\n0,1,1,0\n1,1,70,0\n",
      "p.csv:3: column 'theta': 70: must be in (0, pi) rad (0 < theta < 3.14159); 70 looks "
      "like degrees: 70 deg = 1.22173 rad");
  expect_profile_error("theta,phi,t,torque\n1,-20,0,1\n",
                       "p.csv:2: column 'phi': -20: must be in (-pi/2, pi/2) rad");
  expect_profile_error("t,torque,theta,phi\n0,1,0,0\n",
                       "p.csv:2: column 'theta': 0: must be in (0, pi)");
  expect_profile_error("t,torque,theta,phi\n0,1,3.1415,0\n",
                       "p.csv:2: column 'theta': 3.1415: sin(theta) = ");
  expect_profile_error("t,torque,theta,phi\n0,1,1,1.5708\n",
                       "p.csv:2: column 'phi': 1.5708: must be");
}
END_TEST

/* Velocity profiles: t,v,theta,phi in any order into v_mps (no torque
 * array); the reference and its slope per segment; each kind's header
 * refused for the other with a hint to the right option. */
START_TEST(profile_velocity_kind) {
  cli_profile p;
  char err[512];
  ck_assert_int_eq(cli_profile_parse_kind(
                       "plan",
                       "v,t,phi,theta\n0,0,0.3,1.2\n0.5,1,0.3,1.2\n0.5,3,0.4,1.3\n0,4,0.4,1.3\n",
                       CLI_PROFILE_VELOCITY, &p, err, sizeof err),
                   0);
  ck_assert_int_eq(p.kind, CLI_PROFILE_VELOCITY);
  ck_assert_ptr_null(p.torque_Nm);
  ck_assert_uint_eq(p.n, 4);
  ck_assert(p.v_mps[1] == 0.5 && p.t_s[3] == 4.0 && p.theta_rad[2] == 1.3);
  double v, a;
  const double t_a[] = {-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 3.5, 4.0, 9.0};
  const double v_want[] = {0.0, 0.0, 0.25, 0.5, 0.5, 0.5, 0.25, 0.0, 0.0};
  const double a_want[] = {0.0,  0.5,  0.5, 0.0, 0.0,
                           -0.5, -0.5, 0.0, 0.0}; /* at a knot: the segment after it */
  for (size_t i = 0; i < sizeof t_a / sizeof t_a[0]; ++i) {
    cli_profile_ref_at(&p, t_a[i], &v, &a);
    ck_assert_msg(v == v_want[i] && a == a_want[i], "t %g: v %g a %g", t_a[i], v, a);
  }
  sparky_input in = {9.0, 9.0, 9.0};
  cli_profile_at(&p, 2.0, &in);
  ck_assert(in.torque_Nm == 0.0 && in.theta_rad == 1.25 && fabs(in.phi_rad - 0.35) < 1e-15);
  cli_profile_free(&p);
  ck_assert_int_eq(cli_profile_parse_kind("one", "t,v,theta,phi\n2,0.3,1,0\n", CLI_PROFILE_VELOCITY,
                                          &p, err, sizeof err),
                   0);
  cli_profile_ref_at(&p, 2.0, &v, &a);
  ck_assert(v == 0.3 && a == 0.0); /* a single knot: held */
  cli_profile_free(&p);
  ck_assert_int_eq(cli_profile_parse_kind("x", "t,torque,theta,phi\n0,1,1,0\n",
                                          CLI_PROFILE_VELOCITY, &p, err, sizeof err),
                   -1);
  ck_assert_msg(
      strstr(err,
             "column 'torque': unknown column (header must be t,v,theta,phi; t,torque,theta,phi is "
             "a torque profile, for --profile)") != NULL,
      "%s", err);
  ck_assert_int_eq(cli_profile_parse("x", "t,v,theta,phi\n0,1,1,0\n", &p, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "t,v,theta,phi is a velocity profile, for --track-profile") != NULL,
                "%s", err);
  ck_assert_int_eq(
      cli_profile_parse_kind("x", "t,v,theta\n0,1,1\n", CLI_PROFILE_VELOCITY, &p, err, sizeof err),
      -1);
  ck_assert_msg(strstr(err, "exactly the columns t,v,theta,phi") != NULL, "%s", err);
  ck_assert_int_eq(cli_profile_parse_kind("x", "t,v,theta,phi\n0,nan,1,0\n", CLI_PROFILE_VELOCITY,
                                          &p, err, sizeof err),
                   -1);
  ck_assert_msg(strstr(err, "column 'v'") != NULL, "%s", err);
}
END_TEST

START_TEST(profile_file) {
  cli_profile p;
  char err[512];
  ck_assert_int_eq(cli_profile_load("/nonexistent.csv", &p, err, sizeof err), -1);
  ck_assert(strstr(err, "cannot open") != NULL);
  const char *path = write_tmp("ok.csv", "t,torque,theta,phi\n0,1,1,0\n1,2,1,0\n");
  ck_assert_int_eq(cli_profile_load(path, &p, err, sizeof err), 0);
  ck_assert_uint_eq(p.n, 2);
  cli_profile_free(&p);
}
END_TEST

/* An input that never ends (a pipe here, /dev/zero or a FIFO in e2e.py):
 * refused after limit + 1 bytes, and no byte more is taken from it; the
 * line of a NUL byte; a file of exactly limit bytes is accepted. */
START_TEST(text_file_limits) {
  int fds[2];
  ck_assert_int_eq(pipe(fds), 0);
  char fill[110];
  memset(fill, 'a', sizeof fill);
  ck_assert_int_eq((int)write(fds[1], fill, sizeof fill), (int)sizeof fill);
  char dev[64], err[512];
  snprintf(dev, sizeof dev, "/dev/fd/%d", fds[0]);
  char *text = NULL;
  size_t len = 0;
  /* the write end stays open: reading to the end would block */
  ck_assert_int_eq(cli_read_text_file(dev, 100, "thing", &text, &len, err, sizeof err), -1);
  ck_assert_ptr_null(text);
  ck_assert_msg(strstr(err, ": larger than 100 bytes (not a thing?)") != NULL, "%s", err);
  ck_assert_int_eq(close(fds[1]), 0);
  char rest[sizeof fill];
  ck_assert_int_eq((int)read(fds[0], rest, sizeof rest), (int)(sizeof fill - 101));
  ck_assert_int_eq(close(fds[0]), 0);

  const char *path = write_tmp("nul.txt", "a\nb\n");
  FILE *f = fopen(path, "a");
  ck_assert_ptr_nonnull(f);
  ck_assert_int_eq(fputs("c", f), 1);
  ck_assert_int_eq(fputc('\0', f), 0);
  ck_assert_int_eq(fclose(f), 0);
  ck_assert_int_eq(cli_read_text_file(path, 100, "thing", &text, &len, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "nul.txt:3: not a text file (NUL byte)") != NULL, "%s", err);

  memset(fill, 'b', 100);
  fill[100] = '\0';
  path = write_tmp("exact.txt", fill);
  ck_assert_msg(cli_read_text_file(path, 100, "thing", &text, &len, err, sizeof err) == 0, "%s",
                err);
  ck_assert_uint_eq(len, 100);
  ck_assert(text[100] == '\0' && strspn(text, "b") == 100);
  free(text);
  ck_assert_int_eq(cli_read_text_file(path, 99, "thing", &text, &len, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "exact.txt: larger than 99 bytes (not a thing?)") != NULL, "%s", err);
}
END_TEST

/* ---------------------------------------------------------------- output */

START_TEST(output_csv_roundtrip) {
  char path[400];
  snprintf(path, sizeof path, "%s/o.csv", tmpdir);
  FILE *f = fopen(path, "w+");
  ck_assert_ptr_nonnull(f);
  const out_col cols[3] = {{"x", "m", 0}, {"name", "", 1}, {"y", "N", 0}};
  out_writer w;
  out_begin(&w, f, CLI_FMT_CSV, cols, 3, 0);
  const double vals[4] = {0.1, 1.0 / 3.0, -2.5e-300, 123456789.123456789};
  for (int i = 0; i < 4; ++i) {
    out_cell c[3] = {{vals[i], NULL}, {0, i == 1 ? "a,b" : "plain"}, {-vals[i], NULL}};
    ck_assert_int_eq(out_row(&w, c), 0);
  }
  out_cell badc[3] = {{NAN, NULL}, {0, "x"}, {1, NULL}};
  ck_assert_int_eq(out_row(&w, badc), -1); /* never written */
  ck_assert_int_eq(out_end(&w), 0);
  rewind(f);
  char line[256];
  ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
  ck_assert_str_eq(line, "x,name,y\n");
  for (int i = 0; i < 4; ++i) {
    ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
    char *end = NULL;
    double back = strtod(line, &end);
    ck_assert_msg(back == vals[i], "%s", line);
    if (i == 1)
      ck_assert(strstr(line, "\"a,b\"") != NULL);
  }
  ck_assert_ptr_null(fgets(line, sizeof line, f));
  fclose(f);
}
END_TEST

START_TEST(output_json) {
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  const out_col cols[2] = {{"a", "m/s^2", 0}, {"s", "", 1}};
  out_writer w;
  out_begin(&w, f, CLI_FMT_JSON, cols, 2, 0);
  out_cell c[2] = {{0.5, NULL}, {0, "q\"\\"}};
  ck_assert_int_eq(out_row(&w, c), 0);
  ck_assert_int_eq(out_end(&w), 0);
  fclose(f);
  ck_assert(strstr(buf, "\"units\": {\"a\": \"m/s^2\", \"s\": \"\"}") != NULL);
  ck_assert(strstr(buf, "{\"a\": 0.5, \"s\": \"q\\\"\\\\\"}") != NULL);
  free(buf);
}
END_TEST

START_TEST(output_table_units) {
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  const out_col cols[2] = {{"a", "m/s^2", 0}, {"F_Lx", "N", 0}};
  out_writer w;
  out_begin(&w, f, CLI_FMT_TABLE, cols, 2, 0);
  out_cell c[2] = {{0.5, NULL}, {12.0, NULL}};
  ck_assert_int_eq(out_row(&w, c), 0);
  ck_assert_int_eq(out_end(&w), 0);
  fclose(f);
  ck_assert(strstr(buf, "[m/s^2]") != NULL && strstr(buf, "[N]") != NULL);
  free(buf);
}
END_TEST

/* Significant digits of a fmt_shortest text (sign, point, exponent,
 * leading zeros and the zeros that only pad an integer left out). */
static int sig_digits(const char *t) {
  char d[64];
  int n = 0;
  for (const char *p = t; *p != '\0' && *p != 'e'; ++p) {
    if (*p >= '0' && *p <= '9')
      d[n++] = *p;
  }
  int lo = 0;
  while (lo < n - 1 && d[lo] == '0')
    ++lo;
  while (n - 1 > lo && d[n - 1] == '0')
    --n;
  return n - lo;
}

/* Fewest digits p for which printf's correctly rounded %.{p}g reads back. */
static int min_printf_digits(double v) {
  for (int p = 1; p <= 17; ++p) {
    char b[64];
    snprintf(b, sizeof b, "%.*g", p, v);
    if (strtod(b, NULL) == v)
      return p;
  }
  return 17;
}

/* One value: reads back bit for bit, at most 24 characters, never more
 * digits than the shortest %.{p}g that reads back.  Returns 1 when good. */
static int shortest_ok(double v) {
  char b[FMT_SHORTEST_BUF + 8];
  memset(b, 'x', sizeof b);
  size_t n = fmt_shortest(b, v);
  if (n != strlen(b) || n > 24) {
    fprintf(stderr, "fmt_shortest(%.17g): length %zu of '%s'\n", v, n, b);
    return 0;
  }
  char *end = NULL;
  double back = strtod(b, &end);
  uint64_t x, y;
  memcpy(&x, &v, sizeof x);
  memcpy(&y, &back, sizeof y);
  if (*end != '\0' || x != y) {
    fprintf(stderr, "fmt_shortest(%.17g) = '%s' reads back as %.17g\n", v, b, back);
    return 0;
  }
  if (v != 0.0 && sig_digits(b) > min_printf_digits(v)) {
    fprintf(stderr, "fmt_shortest(%.17g) = '%s': %d digits, %%.%dg reads back\n", v, b,
            sig_digits(b), min_printf_digits(v));
    return 0;
  }
  return 1;
}

/* Every printed double parses back bit-identically: random bit patterns
 * (every exponent, subnormals included), random integers scaled by powers
 * of ten, values of the magnitudes the CLI prints, and the edge cases. */
START_TEST(shortest_round_trip) {
  uint64_t s = 88172645463325252ull;
  long bad = 0;
  for (long i = 0; i < 600000; ++i) {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    double v;
    switch (i % 4) {
    case 0: memcpy(&v, &s, sizeof v); break;
    case 1: v = (double)(int64_t)(s >> 20) * pow(10.0, (double)((int)(s % 40u) - 20)); break;
    case 2: { /* subnormals */
      uint64_t b = s & 0x800fffffffffffffull;
      memcpy(&v, &b, sizeof v);
      break;
    }
    default:
      v = ((double)(s >> 11) / 9007199254740992.0 - 0.5) * pow(10.0, (double)((int)(s % 16u) - 8));
      break;
    }
    if (!isfinite(v))
      continue;
    if (!shortest_ok(v))
      ++bad;
    if (bad > 5)
      break;
  }
  const double edge[] = {0.0,
                         -0.0,
                         5e-324,
                         -5e-324,
                         2.2250738585072009e-308,
                         DBL_MIN,
                         DBL_MAX,
                         -DBL_MAX,
                         1e-5,
                         1e-4,
                         9.9999999999999995e-08,
                         0.1,
                         0.3,
                         1.0 / 3.0,
                         2.0 / 3.0,
                         1e15,
                         1e16,
                         1e17,
                         9007199254740993.0,
                         123456789012345678.0,
                         1e21,
                         1e22,
                         1e23,
                         1.7976931348623157e308,
                         4.9406564584124654e-324,
                         1.5,
                         -2.25e-310,
                         0.30000000000000004,
                         100.0,
                         1e300,
                         1e-300};
  for (size_t i = 0; i < sizeof edge / sizeof edge[0]; ++i) {
    if (!shortest_ok(edge[i]))
      ++bad;
  }
  /* powers of two: the rounding interval is lopsided there */
  for (int e = -1074; e <= 1023; ++e) {
    if (!shortest_ok(ldexp(1.0, e)))
      ++bad;
  }
  ck_assert_int_eq(bad, 0);
}
END_TEST

/* The layout: %g with precision 17, shortest digits. */
START_TEST(shortest_layout) {
  static const struct {
    double v;
    const char *text;
  } cases[] = {{0.0, "0"},
               {-0.0, "-0"},
               {0.1, "0.1"},
               {-0.9, "-0.9"},
               {1.0, "1"},
               {100000.0, "100000"},
               {123456789012345.0, "123456789012345"},
               {1e16, "10000000000000000"},
               {1e17, "1e+17"},
               {1.5e17, "1.5e+17"},
               {0.0001, "0.0001"},
               {0.00012345, "0.00012345"},
               {1e-5, "1e-05"},
               {1.2345e-5, "1.2345e-05"},
               {5e-324, "5e-324"},
               {1.7976931348623157e308, "1.7976931348623157e+308"},
               {1.0 / 3.0, "0.3333333333333333"},
               {268.0, "268"},
               {-1.1750227764098182, "-1.1750227764098182"},
               {INFINITY, "inf"},
               {-INFINITY, "-inf"}};
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    char b[FMT_SHORTEST_BUF];
    size_t n = fmt_shortest(b, cases[i].v);
    ck_assert_msg(strcmp(b, cases[i].text) == 0 && n == strlen(cases[i].text),
                  "%.17g: '%s', want '%s'", cases[i].v, b, cases[i].text);
  }
  char b[FMT_SHORTEST_BUF];
  fmt_shortest(b, NAN);
  ck_assert(strstr(b, "nan") != NULL);
  /* out_format_double: the same, and a short buffer is cut, not overrun */
  char small[4];
  out_format_double(small, sizeof small, 0.125);
  ck_assert_str_eq(small, "0.1");
  out_format_double(b, sizeof b, 0.125);
  ck_assert_str_eq(b, "0.125");
}
END_TEST

/* Defect 4: blank number cells: empty in CSV, null in JSON. */
START_TEST(output_blank_cells) {
  const out_col cols[3] = {{"x", "m", 0}, {"a", "m/s^2", 0}, {"flags", "", 1}};
  out_cell c[3] = {{1.0, NULL}, {NAN, OUT_BLANK}, {0, "geometry"}};
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  out_writer w;
  out_begin(&w, f, CLI_FMT_CSV, cols, 3, 0);
  ck_assert_int_eq(out_row(&w, c), 0); /* blank: its number is not looked at */
  ck_assert_int_eq(out_end(&w), 0);
  fclose(f);
  ck_assert_str_eq(buf, "x,a,flags\n1,,geometry\n");
  free(buf);
  buf = NULL;
  f = open_memstream(&buf, &len);
  out_begin(&w, f, CLI_FMT_JSON, cols, 3, 0);
  ck_assert_int_eq(out_row(&w, c), 0);
  ck_assert_int_eq(out_end(&w), 0);
  fclose(f);
  ck_assert_msg(strstr(buf, "\"a\": null") != NULL, "%s", buf);
  ck_assert(strstr(buf, "nan") == NULL);
  free(buf);
}
END_TEST

/* Defect 6: same-file detection (links, new names). */
START_TEST(same_file) {
  char a[400], b[400], l[400];
  snprintf(a, sizeof a, "%s/a.csv", tmpdir);
  snprintf(b, sizeof b, "%s/./a.csv", tmpdir);
  ck_assert(cli_same_file(a, b)); /* neither exists */
  write_tmp("a.csv", "x\n");
  snprintf(l, sizeof l, "%s/l.csv", tmpdir);
  ck_assert_int_eq(symlink("a.csv", l), 0);
  ck_assert(cli_same_file(a, l));
  snprintf(b, sizeof b, "%s/b.csv", tmpdir);
  ck_assert(!cli_same_file(a, b));
}
END_TEST

/* ---------------------------------------------------------------- atomic */

START_TEST(atomic_commit_abort) {
  char target[400], err[512];
  snprintf(target, sizeof target, "%s/out.csv", tmpdir);
  atomic_file af;
  ck_assert_int_eq(atomic_open(&af, target, err, sizeof err), 0);
  fputs("partial", af.f);
  ck_assert_int_eq(access(target, F_OK), -1); /* nothing under the target name yet */
  atomic_abort(&af);
  ck_assert_int_eq(access(target, F_OK), -1);
  ck_assert_int_eq(access(af.tmp, F_OK), -1); /* temporary removed */
  ck_assert_int_eq(atomic_open(&af, target, err, sizeof err), 0);
  fputs("whole\n", af.f);
  ck_assert_int_eq(atomic_commit(&af, err, sizeof err), 0);
  FILE *f = fopen(target, "r");
  char line[32];
  ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
  ck_assert_str_eq(line, "whole\n");
  fclose(f);
  ck_assert_int_eq(atomic_open(&af, "/nonexistent/dir/x.csv", err, sizeof err), -1);
  ck_assert(strstr(err, "/nonexistent/dir/x.csv") != NULL);
}
END_TEST

/* Defect 1: FIFO written directly, symlinks resolved, directories refused. */
START_TEST(atomic_targets) {
  char path[400], link[400], res[4096], err[1024];
  snprintf(path, sizeof path, "%s/ff.csv", tmpdir);
  ck_assert_int_eq(mkfifo(path, 0600), 0);
  ck_assert_int_eq(atomic_classify(path, res, sizeof res, err, sizeof err), ATOMIC_DIRECT);
  snprintf(link, sizeof link, "%s/lf.csv", tmpdir);
  ck_assert_int_eq(symlink("ff.csv", link), 0);
  ck_assert_int_eq(atomic_classify(link, res, sizeof res, err, sizeof err), ATOMIC_DIRECT);
  ck_assert_int_eq(atomic_classify(tmpdir, res, sizeof res, err, sizeof err), ATOMIC_REFUSED);
  ck_assert(strstr(err, "is a directory") != NULL);
  ck_assert_int_eq(atomic_classify("", res, sizeof res, err, sizeof err), ATOMIC_REFUSED);
  ck_assert_int_eq(atomic_classify("/nonexistent/d/x.csv", res, sizeof res, err, sizeof err),
                   ATOMIC_REFUSED);
  ck_assert(strstr(err, "/nonexistent/d/x.csv") != NULL);
  /* symlink to a regular file: the target is replaced, the link kept */
  write_tmp("target.csv", "old\n");
  snprintf(link, sizeof link, "%s/link.csv", tmpdir);
  ck_assert_int_eq(symlink("target.csv", link), 0);
  ck_assert_int_eq(atomic_classify(link, res, sizeof res, err, sizeof err), ATOMIC_REPLACE);
  snprintf(path, sizeof path, "%s/target.csv", tmpdir);
  ck_assert_str_eq(res, path);
  atomic_file af;
  ck_assert_int_eq(atomic_open(&af, link, err, sizeof err), 0);
  ck_assert(strncmp(af.tmp, path, strlen(path)) == 0);
  fputs("new\n", af.f);
  ck_assert_int_eq(atomic_commit(&af, err, sizeof err), 0);
  struct stat st;
  ck_assert_int_eq(lstat(link, &st), 0);
  ck_assert(S_ISLNK(st.st_mode));
  FILE *f = fopen(path, "r");
  char line[32];
  ck_assert_ptr_nonnull(fgets(line, sizeof line, f));
  ck_assert_str_eq(line, "new\n");
  fclose(f);
  /* a loop of links is refused */
  snprintf(link, sizeof link, "%s/loop.csv", tmpdir);
  ck_assert_int_eq(symlink("loop.csv", link), 0);
  ck_assert_int_eq(atomic_classify(link, res, sizeof res, err, sizeof err), ATOMIC_REFUSED);
}
END_TEST

/* Defects 10, 11, 14: finish and install apart; a write error names the file
 * and the reason. */
START_TEST(atomic_finish_install) {
  char target[400], err[512];
  snprintf(target, sizeof target, "%s/two.csv", tmpdir);
  atomic_file af;
  ck_assert_int_eq(atomic_open(&af, target, err, sizeof err), 0);
  fputs("data\n", af.f);
  ck_assert_int_eq(atomic_finish(&af, err, sizeof err), 0);
  ck_assert_int_eq(access(target, F_OK), -1); /* not yet */
  ck_assert_int_eq(access(af.tmp, F_OK), 0);
  ck_assert_int_eq(atomic_install(&af, err, sizeof err), 0);
  ck_assert_int_eq(access(target, F_OK), 0);
  ck_assert_int_eq(access(af.tmp, F_OK), -1);
  /* the stream fails: message with the target and strerror, temp removed */
  ck_assert_int_eq(atomic_open(&af, target, err, sizeof err), 0);
  fputs("more\n", af.f);
  close(fileno(af.f));
  ck_assert_int_eq(atomic_finish(&af, err, sizeof err), -1);
  ck_assert_msg(strstr(err, target) != NULL &&
                    strstr(err, "write error: Bad file descriptor") != NULL,
                "%s", err);
  ck_assert_int_eq(access(af.tmp, F_OK), -1);
}
END_TEST

START_TEST(atomic_cleanup_pending) {
  char target[400], err[512];
  snprintf(target, sizeof target, "%s/pending.csv", tmpdir);
  atomic_file af;
  ck_assert_int_eq(atomic_open(&af, target, err, sizeof err), 0);
  fflush(af.f);
  ck_assert_int_eq(access(af.tmp, F_OK), 0);
  atomic_cleanup_all();
  ck_assert_int_eq(access(af.tmp, F_OK), -1);
  fclose(af.f);
}
END_TEST

/* ------------------------------------------------------------------ eval */

START_TEST(eval_core_matches_library) {
  sparky_params p = default_params();
  sparky_input in = {1.0, 0.1, 10.0};
  sparky_state st, ref;
  char err[256];
  ck_assert_int_eq(eval_run(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st, err, sizeof err),
                   0);
  sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &ref);
  ck_assert(st.a_mps2 == ref.a_mps2 && st.F_Lx_N == ref.F_Lx_N && st.F_Oy_N == ref.F_Oy_N &&
            st.flags == ref.flags);
  ck_assert(memcmp(&st.margins, &ref.margins, sizeof st.margins) == 0);
  out_col cols[EVAL_NCOLS];
  out_cell cells[EVAL_NCOLS];
  char flags[256];
  eval_columns(cols);
  eval_cells(&in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st, cells, flags, sizeof flags);
  const char *want[] = {"a", "N_x", "N_y", "F_Wx", "F_Wy", "F_Lx", "F_Ly", "F_Ox", "F_Oy"};
  for (size_t k = 0; k < 9; ++k) {
    int found = 0;
    for (size_t i = 0; i < EVAL_NCOLS; ++i)
      found |= strcmp(cols[i].name, want[k]) == 0;
    ck_assert_msg(found, "column %s", want[k]);
  }
  ck_assert(cells[5].num == ref.a_mps2);
}
END_TEST

START_TEST(eval_core_invalid) {
  sparky_params p = default_params();
  sparky_input in = {0.0, 0.1, 10.0}; /* theta = 0: Eq. 12 singular */
  sparky_state st;
  char err[256];
  ck_assert_int_eq(eval_run(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st, err, sizeof err),
                   -1);
  ck_assert(strstr(err, "geometry") != NULL);
}
END_TEST

START_TEST(flag_names_join) {
  char buf[128];
  ck_assert_str_eq(cli_flag_names(0, buf, sizeof buf), "none");
  ck_assert_str_eq(cli_flag_names(SPARKY_FLAG_TIP_FRONT | SPARKY_FLAG_SLIP, buf, sizeof buf),
                   "tip_front|slip");
}
END_TEST

/* -------------------------------------------------------------- simulate */

typedef struct collect {
  sim_sample s[4096];
  size_t n;
} collect;

static int collect_sink(const sim_sample *s, void *ctx) {
  collect *c = ctx;
  if (c->n < 4096)
    c->s[c->n++] = *s;
  return 0;
}

static collect col;

/* Constant inputs: constant acceleration, x = x0 + v0 t + a t^2/2 (1e-9
 * relative), and, decelerating, the stop at -v0/a, then rest. */
START_TEST(sim_analytic_decelerating) {
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.u = (sparky_input){1.0, 0.1, 2.0};
  c.x0_m = 0.25;
  c.v0_mps = 1.0;
  c.duration_s = 2.0;
  c.dt_out_s = 0.05;
  sparky_state ref;
  sparky_forward(&c.p, &c.u, SPARKY_DIR_FORWARD, c.mode, &ref);
  double a = ref.a_mps2;
  ck_assert(a < 0.0);
  double tstop = -c.v0_mps / a;
  ck_assert(tstop < c.duration_s);
  col.n = 0;
  sim_result res;
  char err[512];
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  int saw_stop = 0;
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *s = &col.s[i];
    double t = fmin(s->t_s, tstop);
    double x = c.x0_m + c.v0_mps * t + 0.5 * a * t * t;
    ck_assert_msg(fabs(s->x_m - x) <= 1e-9 * fabs(x), "t=%g x=%.17g want %.17g", s->t_s, s->x_m, x);
    if (s->t_s < tstop * (1 - 1e-9)) {
      double v = c.v0_mps + a * s->t_s;
      ck_assert_msg(fabs(s->v_mps - v) <= 1e-9 * fabs(c.v0_mps), "t=%g v=%.17g want %.17g", s->t_s,
                    s->v_mps, v);
      ck_assert(s->st.a_mps2 == a);
    } else {
      ck_assert(s->v_mps == 0.0);
      ck_assert_int_eq(s->dir, SPARKY_DIR_REST);
    }
    if (s->event != NULL && strcmp(s->event, "stop") == 0) {
      saw_stop = 1;
      ck_assert_msg(fabs(s->t_s - tstop) <= 1e-9 * tstop, "stop at %.17g want %.17g", s->t_s,
                    tstop);
    }
  }
  ck_assert(saw_stop);
  ck_assert(col.s[col.n - 1].t_s == c.duration_s);
}
END_TEST

START_TEST(sim_analytic_accelerating) {
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  /* A posture where the default push violates no constraint: no events. */
  c.u = (sparky_input){1.2, 0.3, 10.0};
  c.x0_m = 0.5;
  c.v0_mps = 0.3;
  c.duration_s = 1.5;
  c.dt_out_s = 0.1;
  sparky_state ref;
  sparky_forward(&c.p, &c.u, SPARKY_DIR_FORWARD, c.mode, &ref);
  double a = ref.a_mps2;
  ck_assert(a > 0.0);
  col.n = 0;
  sim_result res;
  char err[512];
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(res.samples, 16);
  ck_assert_int_eq(res.events, 0);
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *s = &col.s[i];
    double x = c.x0_m + c.v0_mps * s->t_s + 0.5 * a * s->t_s * s->t_s;
    ck_assert_msg(fabs(s->x_m - x) <= 1e-9 * fabs(x), "t=%g x=%.17g want %.17g", s->t_s, s->x_m, x);
  }
}
END_TEST

/* From rest with too little torque the object sticks (static friction); with
 * enough torque it starts. */
START_TEST(sim_static_friction) {
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.u = (sparky_input){1.0, 0.1, 2.0};
  c.duration_s = 0.5;
  c.dt_out_s = 0.1;
  col.n = 0;
  sim_result res;
  char err[512];
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 0);
  for (size_t i = 0; i < col.n; ++i) {
    ck_assert(col.s[i].x_m == 0.0 && col.s[i].v_mps == 0.0);
    ck_assert_int_eq(col.s[i].dir, SPARKY_DIR_REST);
  }
  c.u.torque_Nm = 10.0;
  col.n = 0;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 0);
  ck_assert(col.s[1].event != NULL && strcmp(col.s[1].event, "start") == 0);
  ck_assert(col.s[col.n - 1].v_mps > 0.0);
}
END_TEST

/* A torque ramp from a profile: the stick margin crosses zero and the object
 * starts at the time the REST solution's stick margin says. */
START_TEST(sim_profile_start_event) {
  cli_profile prof;
  char err[512];
  ck_assert_int_eq(cli_profile_parse("ramp", "t,torque,theta,phi\n0,0,1,0.1\n1,10,1,0.1\n", &prof,
                                     err, sizeof err),
                   0);
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.source = SIM_PROFILE;
  c.profile = &prof;
  c.duration_s = 1.0;
  c.dt_out_s = 0.1;
  col.n = 0;
  sim_result res;
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  double t_start = -1;
  for (size_t i = 0; i < col.n; ++i) {
    if (col.s[i].event != NULL && strcmp(col.s[i].event, "start") == 0)
      t_start = col.s[i].t_s;
  }
  ck_assert(t_start > 0.0 && t_start < 1.0);
  /* just before: FORWARD gives a <= 0; just after: a > 0 */
  sparky_state st;
  sparky_input in = {1.0, 0.1, (sparky_real)(10.0 * (t_start - 1e-6))};
  sparky_forward(&c.p, &in, SPARKY_DIR_FORWARD, c.mode, &st);
  ck_assert(st.a_mps2 <= 0.0);
  in.torque_Nm = (sparky_real)(10.0 * (t_start + 1e-6));
  sparky_forward(&c.p, &in, SPARKY_DIR_FORWARD, c.mode, &st);
  ck_assert(st.a_mps2 > 0.0);
  cli_profile_free(&prof);
}
END_TEST

/* Violations are found as events; --on-violation stop ends the run there. */
START_TEST(sim_violation_stop) {
  cli_profile prof;
  char err[512];
  /* torque rising past T_max = 30 at t = 0.75 */
  ck_assert_int_eq(cli_profile_parse("ramp", "t,torque,theta,phi\n0,0,1.4,0.1\n1,40,1.4,0.1\n",
                                     &prof, err, sizeof err),
                   0);
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.source = SIM_PROFILE;
  c.profile = &prof;
  c.duration_s = 1.0;
  c.dt_out_s = 0.1;
  c.stop_on_violation = 1;
  col.n = 0;
  sim_result res;
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  ck_assert(res.stopped);
  const sim_sample *last = &col.s[col.n - 1];
  ck_assert_ptr_nonnull(last->event);
  ck_assert(res.t_end_s < 1.0);
  ck_assert(last->violated != 0u);
  cli_profile_free(&prof);
}
END_TEST

START_TEST(sim_torque_event_time) {
  cli_profile prof;
  char err[512];
  ck_assert_int_eq(cli_profile_parse("ramp", "t,torque,theta,phi\n0,20,1.4,0.1\n1,40,1.4,0.1\n",
                                     &prof, err, sizeof err),
                   0);
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.source = SIM_PROFILE;
  c.profile = &prof;
  c.duration_s = 1.0;
  c.dt_out_s = 0.25;
  col.n = 0;
  sim_result res;
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  double t_torque = -1;
  for (size_t i = 0; i < col.n; ++i) {
    if (col.s[i].event != NULL && strcmp(col.s[i].event, "torque") == 0)
      t_torque = col.s[i].t_s;
  }
  ck_assert_msg(fabs(t_torque - 0.5) < 1e-6, "torque event at %.17g",
                t_torque); /* |T| = 30 at t = 0.5 */
  cli_profile_free(&prof);
}
END_TEST

/* A kink in the inputs at a profile knot that is also an output time (the
 * torque held, then ramped down): the integration restarts there, so the
 * state matches the closed form (a is affine in the torque, so v and x are
 * polynomials in t on each segment): x within 4.4e-13 m here.  Without the
 * restart (CVODE reports the knot as the output time reached, not as the
 * stop time) the history of the first segment crossed the kink and x was
 * off by 1.0e-9 m, the tolerance's size (rtol 1e-10 of x = 11.5 m). */
START_TEST(sim_profile_knot_on_output_grid) {
  cli_profile prof;
  char err[512];
  ck_assert_int_eq(cli_profile_parse("kink",
                                     "t,torque,theta,phi\n0,20,1,0.1\n1,20,1,0.1\n2,5,1,0.1\n",
                                     &prof, err, sizeof err),
                   0);
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.source = SIM_PROFILE;
  c.profile = &prof;
  c.v0_mps = 2.0;
  c.duration_s = 2.0;
  c.dt_out_s = 0.25; /* the knots at 1 and 2 are output times */
  col.n = 0;
  sim_result res;
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  sparky_state st;
  sparky_input in = {1.0, 0.1, 20.0};
  sparky_forward(&c.p, &in, SPARKY_DIR_FORWARD, c.mode, &st);
  const double a20 = st.a_mps2;
  in.torque_Nm = 5.0;
  sparky_forward(&c.p, &in, SPARKY_DIR_FORWARD, c.mode, &st);
  const double a5 = st.a_mps2;
  const double v1 = 2.0 + a20, x1 = 2.0 + a20 / 2.0;
  const double v2 = v1 + a20 + (a5 - a20) / 2.0, x2 = x1 + v1 + a20 / 2.0 + (a5 - a20) / 6.0;
  ck_assert(v2 > 0.0 && res.t_end_s == 2.0); /* moving forward throughout: no event */
  ck_assert_msg(fabs(res.x_end_m - x2) < 1e-11 && fabs(res.v_end_mps - v2) < 1e-9,
                "x %.17g vs %.17g, v %.17g vs %.17g", res.x_end_m, x2, res.v_end_mps, v2);
  cli_profile_free(&prof);
}
END_TEST

/* The velocity controller on a constant reference at theta 1.2, phi 0.3,
 * run into col. */
static void run_tracking(sim_config *c, double v_ref, double gain, double duration_s, double dt_s,
                         sim_result *res) {
  sim_config_defaults(c);
  c->p = default_params();
  c->source = SIM_TRACK;
  c->u = (sparky_input){1.2, 0.3, 0.0};
  c->v_ref_mps = v_ref;
  c->gain_per_s = gain;
  c->duration_s = duration_s;
  c->dt_out_s = dt_s;
  c->max_events = 100000;
  col.n = 0;
  char err[512];
  ck_assert_msg(sim_run(c, collect_sink, &col, res, err, sizeof err) == 0, "%s", err);
}

START_TEST(sim_controller_tracks) {
  sim_config c;
  sim_result res;
  run_tracking(&c, 0.5, 4.0, 3.0, 0.1, &res);
  ck_assert(fabs(res.v_end_mps - 0.5) < 1e-3);
  for (size_t i = 0; i < col.n; ++i) {
    ck_assert(fabs(col.s[i].in.torque_Nm) <= c.p.T_max_Nm);
  }
}
END_TEST

/* Tracking a planned motion (accelerate, cruise while the arm straightens,
 * brake to rest): from v0 = v_ref(0) the feed forward follows the plan
 * exactly (every sample within 1e-8 m/s, the distance the plan's area); at
 * the end of the braking ramp the box stops, it is not driven backwards
 * (no reverse event: only the plan's direction is tried at v = 0). */
/* The controller following the velocity profile text (parsed into prof),
 * from v0, run into col. */
static void run_plan_from(const char *text, double v0, double duration_s, double dt_s,
                          cli_profile *prof, sim_result *res) {
  char err[512];
  ck_assert_msg(cli_profile_parse_kind("plan", text, CLI_PROFILE_VELOCITY, prof, err, sizeof err) ==
                    0,
                "%s", err);
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.source = SIM_TRACK_PROFILE;
  c.profile = prof;
  c.v0_mps = v0;
  c.duration_s = duration_s;
  c.dt_out_s = dt_s;
  col.n = 0;
  ck_assert_msg(sim_run(&c, collect_sink, &col, res, err, sizeof err) == 0, "%s", err);
}

/* The same from rest. */
static void run_plan(const char *text, double duration_s, double dt_s, cli_profile *prof,
                     sim_result *res) {
  run_plan_from(text, 0.0, duration_s, dt_s, prof, res);
}

START_TEST(sim_track_profile_follows_plan) {
  cli_profile prof;
  sim_result res;
  /* dt 0.25: the knots are output times */
  run_plan("t,v,theta,phi\n0,0,1.2,0.3\n1,0.5,1.2,0.3\n3,0.5,1.3,0.35\n4,0,1.3,0.35\n", 5.0, 0.25,
           &prof, &res);
  int stops = 0, starts = 0;
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *q = &col.s[i];
    double v_ref, a_ref;
    cli_profile_ref_at(&prof, q->t_s, &v_ref, &a_ref);
    ck_assert(q->v_ref_mps == v_ref);
    ck_assert_msg(fabs(q->v_mps - v_ref) < 1e-8, "t %.17g: v %.17g, v_ref %.17g", q->t_s, q->v_mps,
                  v_ref);
    ck_assert_msg(q->event == NULL || strcmp(q->event, "reverse") != 0, "reverse at t %.17g",
                  q->t_s);
    stops += q->event != NULL && strcmp(q->event, "stop") == 0;
    starts += q->event != NULL && strcmp(q->event, "start") == 0;
  }
  ck_assert_int_eq(starts, 1);
  ck_assert_int_eq(stops, 1);
  ck_assert_msg(fabs(res.x_end_m - 1.5) < 1e-8 && res.v_end_mps == 0.0, "x %.17g",
                res.x_end_m); /* 0.25 + 1 + 0.25 */
  cli_profile_free(&prof);
}
END_TEST

/* Away from the plan by e0 = v0 - v_ref(0) with no saturation or event, the
 * error obeys e' = -K e whatever the plan's slope (the feed forward cancels
 * it): e = e0 exp(-K t) at every sample, within 5.6e-11 m/s here (rtol 1e-10
 * of v).  The slope fed forward is the one of the segment being integrated
 * up to its end: CVODE evaluates the RHS at the stop time, the next knot,
 * where the next segment's slope jumped the error at every knot (by 1.4e-8
 * m/s at t = 1, 300 times rtol). */
START_TEST(sim_track_profile_error_decays) {
  cli_profile prof;
  sim_result res;
  run_plan_from("t,v,theta,phi\n0,0.3,1.2,0.3\n1,0.3,1.2,0.3\n2,0.5,1.2,0.3\n3,0.5,1.25,0.32\n4,0."
                "2,1.25,0.32\n",
                0.35, 5.0, 0.01, &prof, &res);
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *q = &col.s[i];
    ck_assert_msg(q->event == NULL, "event %s at t %.17g", q->event, q->t_s);
    const double e = 0.05 * exp(-5.0 * q->t_s);
    ck_assert_msg(fabs(q->v_mps - q->v_ref_mps - e) < 5e-10,
                  "t %.17g: v - v_ref %.17g, closed form %.17g", q->t_s, q->v_mps - q->v_ref_mps,
                  e);
  }
  ck_assert(res.t_end_s == 5.0);
  cli_profile_free(&prof);
}
END_TEST

/* A plan that reverses (0.3 m/s to -0.3 m/s in 1 s, from v0 = 0.3): the box
 * reverses with it and follows it within 1e-10 m/s at every sample (1.4e-13
 * here).  A root at a knot (the slope fed forward used to jump there, and a
 * margin with it) skipped the restart, and the next segment began with the
 * history of the one before: 8.4e-7 m/s off after t = 2. */
START_TEST(sim_track_profile_reverses) {
  cli_profile prof;
  sim_result res;
  run_plan_from("t,v,theta,phi\n0,0.3,1.2,0.3\n1,0.3,1.2,0.3\n2,-0.3,1.2,0.3\n3,-0.3,1.2,0.3\n",
                0.3, 3.0, 0.3, &prof, &res);
  int reverses = 0;
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *q = &col.s[i];
    ck_assert_msg(fabs(q->v_mps - q->v_ref_mps) < 1e-10, "t %.17g: v %.17g, v_ref %.17g", q->t_s,
                  q->v_mps, q->v_ref_mps);
    reverses += q->event != NULL && strcmp(q->event, "reverse") == 0;
  }
  ck_assert_int_eq(reverses, 1);
  ck_assert_msg(fabs(res.x_end_m) < 1e-9 && res.t_end_s == 3.0, "x %.17g",
                res.x_end_m); /* 0.3 + 0 - 0.3 */
  cli_profile_free(&prof);
}
END_TEST

/* At rest until the knot 0.5, where the plan sets off: the slope fed
 * forward, and with it the torque, jumps there, which no root finding sees
 * (the stick margin is already negative when the next integration starts);
 * the box is started at the knot and then follows the plan. */
START_TEST(sim_track_profile_starts_at_knot) {
  cli_profile prof;
  sim_result res;
  run_plan("t,v,theta,phi\n0,0,1.2,0.3\n0.5,0,1.2,0.3\n1.5,0.3,1.2,0.3\n2.5,0.3,1.2,0.3\n", 2.5,
           0.25, &prof, &res);
  int starts = 0;
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *q = &col.s[i];
    if (q->event != NULL && strcmp(q->event, "start") == 0) {
      ck_assert_msg(q->t_s == 0.5 && q->dir == SPARKY_DIR_FORWARD, "start at t %.17g", q->t_s);
      ++starts;
    }
    ck_assert_msg(fabs(q->v_mps - q->v_ref_mps) < 1e-10, "t %.17g: v %.17g, v_ref %.17g", q->t_s,
                  q->v_mps, q->v_ref_mps);
  }
  ck_assert_int_eq(starts, 1);
  ck_assert_msg(fabs(res.x_end_m - 0.45) < 1e-9, "x %.17g", res.x_end_m); /* 0.15 + 0.3 */
  cli_profile_free(&prof);
}
END_TEST

/* Knots two ulps apart (1 and 1.0000000000000002: a step) are stepped
 * over: the run does not fail with CVODE's "tout too close to t0", whether
 * the first knot is an output time or not, and the slope fed forward after
 * a step in v is the next segment's, not the sliver's 1e15 m/s^2: past the
 * step the error decays as 0.2 exp(-5 (t - 1)). */
START_TEST(sim_profile_knots_ulps_apart) {
  cli_profile prof;
  char err[512];
  ck_assert_int_eq(
      cli_profile_parse("ulps",
                        "t,torque,theta,phi\n0,10,1.2,0.3\n1,12,1.2,0.3\n1.0000000000000002,14,1.2,"
                        "0.3\n2,14,1.2,0.3\n",
                        &prof, err, sizeof err),
      0);
  double x_end[2];
  const double dts[2] = {0.5, 0.3};
  for (int k = 0; k < 2; ++k) {
    sim_config c;
    sim_config_defaults(&c);
    c.p = default_params();
    c.source = SIM_PROFILE;
    c.profile = &prof;
    c.dt_out_s = dts[k];
    col.n = 0;
    sim_result res;
    ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "dt %g: %s", dts[k],
                  err);
    x_end[k] = res.x_end_m;
  }
  ck_assert_msg(fabs(x_end[0] - x_end[1]) < 1e-9, "x %.17g vs %.17g", x_end[0], x_end[1]);
  cli_profile_free(&prof);
  for (int k = 0; k < 2; ++k) {
    sim_result res;
    run_plan("t,v,theta,phi\n0,0,1.2,0.3\n1,0.3,1.2,0.3\n1.0000000000000002,0.5,1.2,0.3\n2,0.5,1.2,"
             "0.3\n",
             2.0, dts[k], &prof, &res);
    for (size_t i = 0; i < col.n; ++i) {
      const sim_sample *q = &col.s[i];
      if (q->t_s <= 1.0)
        continue;
      double want = 0.5 - 0.2 * exp(-5.0 * (q->t_s - 1.0));
      ck_assert_msg(fabs(q->v_mps - want) < 1e-9, "dt %g t %.17g: v %.17g, want %.17g", dts[k],
                    q->t_s, q->v_mps, want);
    }
    cli_profile_free(&prof);
  }
}
END_TEST

/* The motion from rest is what the controller's torque does, whatever the
 * plan's direction: at t = 0 the plan moves backward (v_ref -0.01 m/s) but
 * turns forward at 10 m/s^2, so the controller pushes forward with the top
 * of its range, beyond static friction, and the box starts forward at once.
 * It was held at rest (only the plan's direction was tried) with the stick
 * margin negative, static friction exceeded, until the next knot.  At rest
 * the stick margin is never below its tolerance. */
START_TEST(sim_track_profile_rest_obeys_friction) {
  cli_profile prof;
  sim_result res;
  run_plan("t,v,theta,phi\n0,-0.01,1.2,0.3\n0.002,0.01,1.2,0.3\n1,0.3,1.2,0.3\n", 1.0, 0.1, &prof,
           &res);
  const double tol =
      1e-9 *
      (double)((default_params().M_kg + 2 * default_params().m1_kg + default_params().m2_kg) *
               default_params().g_mps2);
  int started = 0;
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *q = &col.s[i];
    ck_assert_msg(q->dir != SPARKY_DIR_REST || (double)q->st.margins.stick_N >= -tol,
                  "t %.17g: at rest with the stick margin %.17g", q->t_s,
                  (double)q->st.margins.stick_N);
    if (q->event != NULL && strcmp(q->event, "start") == 0) {
      ck_assert_msg(q->t_s == 0.0 && q->dir == SPARKY_DIR_FORWARD, "start at t %.17g, direction %d",
                    q->t_s, (int)q->dir);
      started = 1;
    }
  }
  ck_assert(started && res.x_end_m > 0.0);
  cli_profile_free(&prof);
}
END_TEST

/* The plan brakes to rest at t = 4 and holds it (data/profiles/push-plan.csv):
 * followed exactly, the box reaches v = 0 at the knot to within rounding,
 * on either side of it.  Reached from above (v ~ 4e-13 m/s at the knot with
 * dt 0.25 or 1) it used to creep on, pushed with 6.7 N*m against friction,
 * until a stop at 4.4 to 5.9 s or none at all, depending on --dt-out alone;
 * now it stops at 4 s (within 1e-9 s) for every dt, and from then on it is
 * at rest with no torque. */
static const double plan_dts[] = {0.01, 0.25, 0.3, 0.5, 1.0};

START_TEST(sim_track_profile_stops_at_plan_end) {
  cli_profile prof;
  sim_result res;
  run_plan("t,v,theta,phi\n0,0,1.2,0.3\n1,0.4,1.2,0.3\n3,0.4,1.35,0.4\n4,0,1.35,0.4\n", 6.0,
           plan_dts[_i], &prof, &res);
  int stops = 0;
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *q = &col.s[i];
    if (q->event != NULL && strcmp(q->event, "stop") == 0) {
      ck_assert_msg(fabs(q->t_s - 4.0) <= 1e-9, "dt %g: stop at t %.17g", plan_dts[_i], q->t_s);
      ++stops;
    }
    ck_assert_msg(q->t_s < 4.0 ||
                      (q->dir == SPARKY_DIR_REST && q->v_mps == 0.0 && q->in.torque_Nm == 0.0),
                  "dt %g, t %.17g: v %.17g, torque %.17g, direction %d", plan_dts[_i], q->t_s,
                  q->v_mps, (double)q->in.torque_Nm, (int)q->dir);
  }
  ck_assert_int_eq(stops, 1);
  ck_assert_msg(fabs(res.x_end_m - 1.2) < 1e-9, "x %.17g", res.x_end_m);
  cli_profile_free(&prof);
}
END_TEST

/* At rest, a braking command (a_cmd < 0 while the plan still moves forward,
 * v_ref > 0) leaves the box at rest: only the plan's direction is tried, so
 * it is not started backwards, which no plan here asks for. */
START_TEST(sim_track_profile_not_against_plan) {
  cli_profile prof;
  sim_result res;
  /* v_ref 0.01 m/s braking at 1 m/s^2: a_cmd = -1 + 5 (0.01 - 0) < 0 at rest */
  run_plan("t,v,theta,phi\n0,0.01,1.2,0.3\n0.01,0,1.2,0.3\n", 0.5, 0.1, &prof, &res);
  for (size_t i = 0; i < col.n; ++i) {
    ck_assert_msg(col.s[i].v_mps >= 0.0 && col.s[i].dir != SPARKY_DIR_BACKWARD,
                  "t %.17g: v %.17g, direction %d", col.s[i].t_s, col.s[i].v_mps,
                  (int)col.s[i].dir);
  }
  ck_assert(res.x_end_m == 0.0);
  cli_profile_free(&prof);
}
END_TEST

/* A command beyond the inverse's domain (|a_cmd| > 1e6) saturates the
 * torque at the top of the feasible range; it used to give the torque 0, and
 * the box did not move. */
START_TEST(sim_track_huge_command_saturates) {
  sim_config c;
  sim_result res;
  run_tracking(&c, 1e6, 1e6, 0.1, 0.05, &res);
  sparky_torque_interval r;
  (void)sparky_torque_range(&c.p, &c.u, SPARKY_DIR_FORWARD, c.mode, &r);
  ck_assert_msg(col.s[0].in.torque_Nm > 0.0 && fabs(col.s[0].in.torque_Nm - r.hi_Nm) < 1e-9,
                "torque %.17g, hi %.17g", col.s[0].in.torque_Nm, r.hi_Nm);
  ck_assert((col.s[0].violated & (1u << SIM_V_SATURATION)) != 0u);
  ck_assert(res.v_end_mps > 0.0);
}
END_TEST

/* --------------------------------------------------------------- jamming */

/* The masses, lengths and floor friction of a parameter set that jams, the
 * rest the default set's; with the source's printed Eq. 6, where the
 * searches over random sets found such jams (with Newton-Euler these do not
 * jam). */
typedef struct jam_set {
  double m1_kg, m2_kg, M_kg, r1_m, r2_m, l2_m, mu3;
} jam_set;

static sparky_params jam_params(jam_set j) {
  sparky_params p = default_params();
  p.eq6_inertia = -1;
  p.m1_kg = (sparky_real)j.m1_kg;
  p.m2_kg = (sparky_real)j.m2_kg;
  p.M_kg = (sparky_real)j.M_kg;
  p.r1_m = (sparky_real)j.r1_m;
  p.r2_m = (sparky_real)j.r2_m;
  p.l2_m = (sparky_real)j.l2_m;
  p.mu3 = (sparky_real)j.mu3;
  return p;
}

/* The parameters of a run whose backward direction is jammed (ill-posed)
 * at its constant theta 0.347, phi 0.225 while forward is well-posed. */
static void jam_example(sim_config *c) {
  sim_config_defaults(c);
  c->p = jam_params((jam_set){0.970644525926069, 57.53482139703773, 43.42049815155451,
                              0.21959587646736062, 0.2220618760839718, 0.5729809388420977,
                              0.6163406861754592});
  c->u = (sparky_input){0.34704597550108895, 0.22504416045367565, 4.947153563179023};
  c->v0_mps = 0.5;
  c->duration_s = 2.0;
}

static int has_event(const sim_sample *q, const char *name) {
  return q->event != NULL && strcmp(q->event, name) == 0;
}

/* A jammed direction the motion never takes does not refuse the run: the
 * box decelerates forward at -1.13 m/s^2, stops at -v0/a = 0.44 s and is
 * held at rest by static friction (stick margin 274 N) until 2 s.  It was
 * refused up front, "no physical solution (ill_posed)", exit 2. */
START_TEST(sim_jam_direction_not_taken) {
  sim_config c;
  jam_example(&c);
  sparky_state fwd, back;
  (void)sparky_forward(&c.p, &c.u, SPARKY_DIR_FORWARD, c.mode, &fwd);
  (void)sparky_forward(&c.p, &c.u, SPARKY_DIR_BACKWARD, c.mode, &back);
  ck_assert((fwd.flags & SPARKY_FLAGS_INVALID) == 0u && (back.flags & SPARKY_FLAG_ILL_POSED) != 0u);
  const double tstop = -c.v0_mps / (double)fwd.a_mps2;
  col.n = 0;
  sim_result res;
  char err[512];
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  ck_assert(!res.jammed && res.t_end_s == 2.0 && res.v_end_mps == 0.0);
  int stops = 0;
  for (size_t i = 0; i < col.n; ++i) {
    const sim_sample *q = &col.s[i];
    ck_assert_msg(!has_event(q, "jam"), "jam at t %.17g", q->t_s);
    if (has_event(q, "stop")) {
      ck_assert_msg(fabs(q->t_s - tstop) <= 1e-9 * tstop, "stop at %.17g, want %.17g", q->t_s,
                    tstop);
      ++stops;
    }
    if (q->t_s > tstop) {
      ck_assert_int_eq(q->dir, SPARKY_DIR_REST);
      ck_assert_msg(fabs((double)q->st.margins.stick_N - 274.4) < 0.1, "stick %.17g",
                    (double)q->st.margins.stick_N);
    }
  }
  ck_assert_int_eq(stops, 1);
  ck_assert(fabs(tstop - 0.4439) < 1e-4);
}
END_TEST

/* Starting in the jammed direction is refused at t = 0 (2), with v0 < 0 or
 * from rest where static friction cannot hold the box and it would slide
 * the jammed way (the parameters of sim_jam_at_stop, found by a search over
 * random sets). */
static void jam_at_stop_example(sim_config *c) {
  sim_config_defaults(c);
  c->p = jam_params((jam_set){1.5, 41.0, 10.0, 0.1, 0.48, 0.37, 0.88});
  c->u = (sparky_input){0.59, -0.28, -9.0};
  c->v0_mps = 0.5;
  c->duration_s = 2.0;
  c->dt_out_s = 0.05;
}

START_TEST(sim_jam_refused_at_start) {
  sim_config c;
  jam_example(&c);
  c.v0_mps = -0.5;
  sim_result res;
  char err[512];
  col.n = 0;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  ck_assert_msg(strstr(err, "no physical solution (ill_posed) moving backward at t = 0") != NULL,
                "%s", err);
  ck_assert_int_eq(col.n, 0);
  jam_at_stop_example(&c);
  c.v0_mps = 0.0;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  ck_assert_msg(strstr(err, "ill_posed") != NULL &&
                    strstr(err, "static friction cannot hold") != NULL,
                "%s", err);
  ck_assert_int_eq(col.n, 0);
}
END_TEST

/* Decelerating forward, the box stops at -v0/a = 0.917 s where static
 * friction cannot hold it (stick margin -72 N at rest) and the way it would
 * slide, backward, is jammed: the run ends there with the event jam, its
 * row in the backward direction (flags ill_posed) at v = 0, after every
 * sample before it.  Found by a search over random parameter sets for a
 * forward-decelerating, well-posed run whose rest solution cannot stick
 * and whose backward direction is ill-posed. */
START_TEST(sim_jam_at_stop) {
  sim_config c;
  jam_at_stop_example(&c);
  sparky_state fwd, rest;
  (void)sparky_forward(&c.p, &c.u, SPARKY_DIR_FORWARD, c.mode, &fwd);
  (void)sparky_forward(&c.p, &c.u, SPARKY_DIR_REST, c.mode, &rest);
  ck_assert(fwd.a_mps2 < 0 && rest.margins.stick_N < -70.0);
  const double tjam = -c.v0_mps / (double)fwd.a_mps2;
  col.n = 0;
  sim_result res;
  char err[512];
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  ck_assert(res.jammed && res.jam_dir == SPARKY_DIR_BACKWARD);
  ck_assert_msg(fabs(res.jam_t_s - tjam) <= 1e-9 * tjam, "jam at %.17g, want %.17g", res.jam_t_s,
                tjam);
  ck_assert(res.t_end_s == res.jam_t_s && res.v_end_mps == 0.0);
  const sim_sample *last = &col.s[col.n - 1];
  ck_assert(has_event(last, "jam") && last->t_s == res.jam_t_s && last->dir == SPARKY_DIR_BACKWARD);
  ck_assert((last->st.flags & SPARKY_FLAG_ILL_POSED) != 0u);
  ck_assert_int_eq(res.samples, (long)floor(tjam / c.dt_out_s) + 1);
  for (size_t i = 0; i + 1 < col.n; ++i) {
    ck_assert(col.s[i].t_s < tjam && col.s[i].dir == SPARKY_DIR_FORWARD &&
              !has_event(&col.s[i], "jam"));
  }
}
END_TEST

/* Moving backward while the link is lowered (theta 0.75 to 0.13 in 1 s),
 * the backward direction becomes ill-posed: the jam is located where the
 * well-posedness margin of theta(t) crosses zero (bisected here, 0.9288 s),
 * the box still moving at -2.08 m/s.  Found by a search over random
 * parameter sets and theta ramps (rounded). */
START_TEST(sim_jam_while_moving) {
  cli_profile prof;
  char err[512];
  ck_assert_int_eq(cli_profile_parse("lower",
                                     "t,torque,theta,phi\n0,-8.57,0.75,0\n1,-8.57,0.13,0\n", &prof,
                                     err, sizeof err),
                   0);
  sim_config c;
  sim_config_defaults(&c);
  c.p = jam_params((jam_set){1.78, 54.25, 12.26, 0.107, 0.361, 0.316, 0.102});
  c.source = SIM_PROFILE;
  c.profile = &prof;
  c.v0_mps = -1.0;
  c.duration_s = 1.0;
  c.dt_out_s = 0.01;
  double lo = 0.0, hi = 1.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    sparky_input in = {(sparky_real)(0.75 - 0.62 * mid), 0.0, -8.57};
    sparky_state st;
    (void)sparky_forward(&c.p, &in, SPARKY_DIR_BACKWARD, c.mode, &st);
    if (st.margins.wellposed >= 0)
      lo = mid;
    else
      hi = mid;
  }
  col.n = 0;
  sim_result res;
  ck_assert_msg(sim_run(&c, collect_sink, &col, &res, err, sizeof err) == 0, "%s", err);
  ck_assert(res.jammed && res.jam_dir == SPARKY_DIR_BACKWARD);
  ck_assert_msg(fabs(res.jam_t_s - hi) <= 1e-9 && fabs(hi - 0.9288) < 1e-4,
                "jam at %.17g, want %.17g", res.jam_t_s, hi);
  ck_assert_msg(res.v_end_mps < -2.0, "v %.17g", res.v_end_mps);
  const sim_sample *last = &col.s[col.n - 1];
  ck_assert(has_event(last, "jam") && last->v_mps == res.v_end_mps &&
            last->dir == SPARKY_DIR_BACKWARD);
  ck_assert_int_eq(res.samples, 93); /* t = 0 .. 0.92 */
  for (size_t i = 0; i + 1 < col.n; ++i) {
    ck_assert(col.s[i].t_s < res.jam_t_s && (col.s[i].st.flags & SPARKY_FLAGS_INVALID) == 0u);
  }
  cli_profile_free(&prof);
}
END_TEST

static uint64_t jam_rng = 0x5eed1234abcdULL;

/* splitmix64: a fixed sequence of uniform numbers in [lo, hi). */
static double jam_uniform(double lo, double hi) {
  uint64_t z = (jam_rng += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return lo + (hi - lo) * (double)(z >> 11) * 0x1.0p-53;
}

/* Over random parameter sets (fixed seed) like the unit tests': every run that
 * starts in a well-posed direction runs (0), to its end or to a jam whose
 * row is ill-posed; one that starts in an ill-posed direction is refused
 * (2).  Before, one run in seven was refused for a direction it never
 * took. */
START_TEST(sim_jam_random_runs) {
  int untaken_jammed = 0, jams = 0, refused = 0;
  for (int i = 0; i < 3000; ++i) { /* 0.3 s */
    sim_config c;
    sim_config_defaults(&c);
    c.p = default_params();
    /* both signs of Eq. 6's inertial term; the printed one jams more often */
    c.p.eq6_inertia = (i % 2 == 0) ? 1 : -1;
    c.p.m1_kg = jam_uniform(0.5, 3.0);
    c.p.m2_kg = jam_uniform(5.0, 60.0);
    c.p.M_kg = jam_uniform(5.0, 60.0);
    c.p.r1_m = jam_uniform(0.05, 0.3);
    c.p.r2_m = jam_uniform(0.1, 0.5);
    c.p.l2_m = jam_uniform(0.3, 1.0);
    c.p.mu3 = jam_uniform(0.1, 0.9);
    c.u = (sparky_input){jam_uniform(0.2, 1.4), jam_uniform(-0.5, 0.5), jam_uniform(-30.0, 30.0)};
    c.v0_mps = jam_uniform(0.0, 1.0) < 0.5 ? -0.5 : 0.5;
    c.dt_out_s = 0.05;
    const sparky_direction d = c.v0_mps > 0 ? SPARKY_DIR_FORWARD : SPARKY_DIR_BACKWARD;
    sparky_state st, other;
    (void)sparky_forward(&c.p, &c.u, d, c.mode, &st);
    (void)sparky_forward(&c.p, &c.u,
                         d == SPARKY_DIR_FORWARD ? SPARKY_DIR_BACKWARD : SPARKY_DIR_FORWARD, c.mode,
                         &other);
    const int starts_ok = (st.flags & SPARKY_FLAGS_INVALID) == 0u;
    untaken_jammed += starts_ok && (other.flags & SPARKY_FLAG_ILL_POSED) != 0u;
    col.n = 0;
    sim_result res;
    char err[512];
    const int rc = sim_run(&c, collect_sink, &col, &res, err, sizeof err);
    ck_assert_msg(rc == (starts_ok ? 0 : 2), "set %d: rc %d (%s), start direction %s", i, rc, err,
                  starts_ok ? "well-posed" : "invalid");
    refused += rc == 2;
    if (rc != 0)
      continue;
    const sim_sample *last = &col.s[col.n - 1];
    if (res.jammed) {
      ++jams;
      ck_assert(has_event(last, "jam") && (last->st.flags & SPARKY_FLAG_ILL_POSED) != 0u);
    } else {
      ck_assert_msg(res.t_end_s == c.duration_s, "set %d: ended at %.17g", i, res.t_end_s);
    }
  }
  /* the sets do reach the cases in question */
  ck_assert_msg(untaken_jammed >= 100 && refused >= 100 && jams >= 3,
                "untaken jammed %d, refused %d, jams %d", untaken_jammed, refused, jams);
}
END_TEST

START_TEST(sim_bad_config) {
  sim_config c;
  sim_config_defaults(&c);
  c.p = default_params();
  c.u = (sparky_input){1.0, 0.1, 2.0};
  sim_result res;
  char err[512];
  c.duration_s = -1;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  c.duration_s = 1;
  c.dt_out_s = 0;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  c.dt_out_s = 0.1;
  c.rtol = 0;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  c.rtol = 1e-15; /* defect 13: below the floor is bad input, not a run-time failure */
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  ck_assert(strstr(err, "--rtol") != NULL);
  c.rtol = 1e-8;
  c.atol = 1e-300;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  ck_assert(strstr(err, "--atol") != NULL);
  c.atol = 1e-12;
  c.duration_s = 1e9;
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  ck_assert(strstr(err, "--duration") != NULL);
  c.duration_s = 1;
  c.u.theta_rad = 0.0; /* singular */
  ck_assert_int_eq(sim_run(&c, collect_sink, &col, &res, err, sizeof err), 2);
  ck_assert(strstr(err, "geometry") != NULL);
}
END_TEST

/* ----------------------------------------------------------------- sweep */

typedef struct sweep_count {
  long n;
  double first[2], last[2];
  long feasible;
} sweep_count;

static int count_cell(const double *v, const sparky_state *st, void *ctx) {
  sweep_count *c = ctx;
  if (c->n == 0)
    memcpy(c->first, v, sizeof c->first);
  memcpy(c->last, v, sizeof c->last);
  c->n++;
  c->feasible += st->flags == 0u;
  return 0;
}

/* The default Sparky at theta 1, phi 0.1, torque 10, forward, push; no axis. */
static void base_spec(sweep_spec *s) {
  memset(s, 0, sizeof *s);
  s->p = default_params();
  s->in = (sparky_input){1.0, 0.1, 10.0};
  s->dir = SPARKY_DIR_FORWARD;
}

START_TEST(sweep_grid) {
  sweep_spec s;
  base_spec(&s);
  char err[512];
  ck_assert_int_eq(cli_parse_range("theta=0.2:1.4:60", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(cli_parse_range("torque=0:40:80", &s.axis[1], err, sizeof err), 0);
  s.naxes = 2;
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), 0);
  sweep_count c;
  memset(&c, 0, sizeof c);
  ck_assert_int_eq(sweep_run(&s, count_cell, &c), 0);
  ck_assert_int_eq(c.n, 4800);
  ck_assert(c.first[0] == 0.2 && c.first[1] == 0.0 && c.last[0] == 1.4 && c.last[1] == 40.0);
  ck_assert(c.feasible > 0 && c.feasible < c.n);
}
END_TEST

START_TEST(sweep_params_axis) {
  sweep_spec s;
  base_spec(&s);
  char err[512];
  s.naxes = 1;
  ck_assert_int_eq(cli_parse_range("M=5:60:12", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), 0);
  ck_assert_int_eq(cli_parse_range("M=-5:60:12", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert(strstr(err, "M=-5") != NULL);
  ck_assert_int_eq(cli_parse_range("bogus=0:1:2", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert(strstr(err, "unknown name 'bogus'") != NULL);
  ck_assert_int_eq(cli_parse_range("eq6_inertia=-1:1:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
}
END_TEST

/* Defects 2 and 4: grid cap and input domain, checked before running. */
START_TEST(sweep_limits) {
  sweep_spec s;
  base_spec(&s);
  char err[512];
  s.naxes = 2;
  ck_assert_int_eq(cli_parse_range("theta=0.2:1.4:10000", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(cli_parse_range("torque=0:40:10000", &s.axis[1], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), 0); /* exactly 1e8 */
  ck_assert_int_eq(cli_parse_range("torque=0:40:10001", &s.axis[1], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "1e8") != NULL, "%s", err);
  s.naxes = 1;
  ck_assert_int_eq(cli_parse_range("phi=-1e7:1:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(
      strstr(err, "--vary phi=-10000000:1: START -10000000: must be in (-pi/2, pi/2) rad") != NULL,
      "%s", err);
  ck_assert_int_eq(cli_parse_range("theta=-4096:4096:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "START -4096: must be in (0, pi) rad") != NULL, "%s", err);
  ck_assert_int_eq(cli_parse_range("theta=0.5:70:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(
      strstr(err, "STOP 70: must be in (0, pi) rad (0 < theta < 3.14159); 70 looks like degrees") !=
          NULL,
      "%s", err);
  /* inside the open ranges, singular points included (they are flagged) */
  ck_assert_int_eq(cli_parse_range("theta=0.0001:3.1415:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_msg(sweep_check(&s, err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(cli_parse_range("phi=-1.5707:1.5707:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_msg(sweep_check(&s, err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(cli_parse_range("torque=0:2e6:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_int_eq(cli_parse_range("M=5:10:3", &s.axis[0], err, sizeof err), 0);
  s.in.phi_rad = 5000.0; /* a fixed input out of the domain */
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "--phi 5000: must be in (-pi/2, pi/2)") != NULL, "%s", err);
  s.in.phi_rad = 0.1;
  s.in.theta_rad = (sparky_real)NAN; /* a caller's spec */
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "--theta") != NULL, "%s", err);
}
END_TEST

/* ------------------------------------------------------ sweep writers */

static void grid_spec(sweep_spec *s, const char *a0, const char *a1) {
  base_spec(s);
  char err[512];
  ck_assert_int_eq(cli_parse_range(a0, &s->axis[0], err, sizeof err), 0);
  s->naxes = 1;
  if (a1 != NULL) {
    ck_assert_int_eq(cli_parse_range(a1, &s->axis[1], err, sizeof err), 0);
    s->naxes = 2;
  }
  /* an acceleration axis: the inverse mode, as sweep sets it */
  s->accel_mode = strcmp(s->axis[0].name, "accel") == 0 ||
                  (a1 != NULL && strcmp(s->axis[1].name, "accel") == 0);
  ck_assert_msg(sweep_check(s, err, sizeof err) == 0, "%s", err);
}

/* The generic writer's rows of the same grid, cell by cell from
 * cli_state_cells (the path eval uses), as the reference. */
typedef struct generic_ref {
  out_writer w;
  const sweep_col *cols;
  size_t ncols;
} generic_ref;

static int generic_cell(const double *vals, const sparky_state *st, void *ctx) {
  generic_ref *g = ctx;
  out_cell state[CLI_STATE_NCOLS], cells[SWEEP_MAX_COLS];
  char flagbuf[512];
  cli_state_cells(st, state, flagbuf, sizeof flagbuf);
  for (size_t i = 0; i < g->ncols; ++i) {
    if (g->cols[i].kind == SWEEP_COL_AXIS) {
      cells[i] = (out_cell){vals[g->cols[i].arg], NULL};
      continue;
    }
    if (g->cols[i].kind == SWEEP_COL_SOLVED) {
      ck_assert_str_eq(g->cols[i].name, "torque");
      cells[i] = (out_cell){vals[2], (st->flags & SPARKY_FLAGS_INVALID) != 0u ? OUT_BLANK : NULL};
      continue;
    }
    size_t k = 0; /* by name: independent of sweep_col.state */
    while (strcmp(cli_state_cols[k].name, g->cols[i].name) != 0)
      ++k;
    ck_assert_uint_eq(g->cols[i].state, k);
    cells[i] = state[k];
    if ((st->flags & SPARKY_FLAGS_INVALID) != 0u && g->cols[i].kind == SWEEP_COL_REAL)
      cells[i].text = OUT_BLANK;
  }
  return out_row(&g->w, cells);
}

static int writer_cell(const double *vals, const sparky_state *st, void *ctx) {
  return sweep_writer_point(ctx, vals, st);
}

static sweep_writer the_writer; /* 256 KiB buffer: not on the stack */

/* The fast CSV writer gives byte for byte the generic writer's text, for
 * the short and the full column sets, valid and invalid points (theta
 * from 0.0005: singular), one and two axes, an axis over a parameter; the
 * output is larger than the buffer, so flushing in blocks is covered. */
START_TEST(sweep_csv_matches_generic) {
  static const char *const axes[][2] = {{"theta=0.0005:1.4:40", "torque=-30:40:50"},
                                        {"torque=-30:40:33", "theta=0.0005:1.4:25"},
                                        {"phi=-0.6:0.6:301", NULL},
                                        {"mu3=0:0.8:17", "theta=0.05:1.5:19"},
                                        {"accel=-1:1:21", "theta=0.0005:1.4:15"}};
  for (size_t g = 0; g < sizeof axes / sizeof axes[0]; ++g) {
    for (int all = 0; all <= 1; ++all) {
      sweep_spec s;
      grid_spec(&s, axes[g][0], axes[g][1]);
      sweep_col cols[SWEEP_MAX_COLS];
      size_t n = sweep_columns(&s, all, 0, cols);
      ck_assert_uint_eq(n, s.naxes + (size_t)s.accel_mode + (all ? CLI_STATE_NCOLS : 9u));
      out_col ocols[SWEEP_MAX_COLS];
      for (size_t i = 0; i < n; ++i)
        ocols[i] = (out_col){cols[i].name, cols[i].unit, cols[i].kind == SWEEP_COL_FLAGS};
      char *gbuf = NULL, *fbuf = NULL;
      size_t glen = 0, flen = 0;
      FILE *gf = open_memstream(&gbuf, &glen);
      FILE *ff = open_memstream(&fbuf, &flen);
      generic_ref ref = {.cols = cols, .ncols = n};
      out_begin(&ref.w, gf, CLI_FMT_CSV, ocols, n, 0);
      ck_assert_int_eq(sweep_run(&s, generic_cell, &ref), 0);
      ck_assert_int_eq(out_end(&ref.w), 0);
      char err[256];
      ck_assert_int_eq(sweep_writer_begin(&the_writer, ff, SWEEP_ENC_CSV, cols, n,
                                          (unsigned long long)sweep_points(&s), err, sizeof err),
                       0);
      ck_assert_int_eq(sweep_run(&s, writer_cell, &the_writer), 0);
      ck_assert_int_eq(sweep_writer_end(&the_writer), 0);
      fclose(gf);
      fclose(ff);
      ck_assert_msg(glen == flen && memcmp(gbuf, fbuf, glen) == 0,
                    "grid %zu all=%d: %zu vs %zu bytes", g, all, glen, flen);
      if (g == 0) {
        ck_assert(strstr(fbuf, "geometry") != NULL); /* invalid points present */
        ck_assert(strstr(fbuf, ",,") != NULL);       /* and blank */
        ck_assert(strstr(fbuf, "nan") == NULL);
      }
      if (g == 0 && all)
        ck_assert(flen > SWEEP_BUF_BYTES); /* several blocks */
      if (s.accel_mode) {                  /* the torque column; theta 0.0005 (geometry): blank */
        ck_assert(strncmp(fbuf, "accel,theta,torque,a,", 21) == 0);
        ck_assert(strstr(fbuf, "\n-1,0.0005,,,") != NULL);
      }
      free(gbuf);
      free(fbuf);
    }
  }
}
END_TEST

/* Columns: the short set's order and names, npy without the text column. */
START_TEST(sweep_column_sets) {
  sweep_spec s;
  grid_spec(&s, "theta=0.2:1.4:3", "torque=0:40:3");
  sweep_col cols[SWEEP_MAX_COLS];
  size_t n = sweep_columns(&s, 0, 0, cols);
  const char *want[] = {"theta", "torque", "a",        "F_Lx",      "F_Ly", "F_Ox",
                        "F_Oy",  "x_p",    "feasible", "flag_bits", "flags"};
  ck_assert_uint_eq(n, 11);
  for (size_t i = 0; i < n; ++i)
    ck_assert_str_eq(cols[i].name, want[i]);
  ck_assert_str_eq(cols[0].unit, "rad");
  ck_assert_str_eq(cols[1].unit, "N*m");
  n = sweep_columns(&s, 0, 1, cols);
  ck_assert_uint_eq(n, 10);
  ck_assert_str_eq(cols[9].name, "flag_bits");
  n = sweep_columns(&s, 1, 1, cols);
  ck_assert_uint_eq(n, 2 + CLI_STATE_NCOLS - 1);
  for (size_t i = 0; i < n; ++i)
    ck_assert_int_ne(cols[i].kind, SWEEP_COL_FLAGS);
}
END_TEST

/* The npy header: magic, version 1.0, little-endian length, the dict,
 * spaces, '\n', data aligned to 64 bytes; bad names and overflows refused. */
START_TEST(npy_header_layout) {
  const out_npy_field f[3] = {
      {"theta", OUT_NPY_F8}, {"flag_bits", OUT_NPY_U4}, {"feasible", OUT_NPY_U1}};
  char buf[1024], err[256];
  size_t h = out_npy_header(buf, sizeof buf, f, 3, 1234567ull, err, sizeof err);
  ck_assert_uint_eq(h % 64, 0);
  ck_assert_uint_gt(h, 10);
  ck_assert(memcmp(buf, "\x93NUMPY\x01\x00", 8) == 0);
  size_t hlen = (size_t)(unsigned char)buf[8] | (size_t)(unsigned char)buf[9] << 8;
  ck_assert_uint_eq(hlen + 10, h);
  ck_assert_int_eq(buf[h - 1], '\n');
  const char *dict = "{'descr': [('theta', '<f8'), ('flag_bits', '<u4'), ('feasible', '|u1')], "
                     "'fortran_order': False, 'shape': (1234567,), }";
  ck_assert(memcmp(buf + 10, dict, strlen(dict)) == 0);
  for (size_t i = 10 + strlen(dict); i < h - 1; ++i)
    ck_assert_int_eq(buf[i], ' ');
  ck_assert_uint_eq(out_npy_size(OUT_NPY_F8) + out_npy_size(OUT_NPY_U4) + out_npy_size(OUT_NPY_U1),
                    13);
  /* names numpy could not take as written */
  const out_npy_field bad[1] = {{"it's", OUT_NPY_F8}};
  ck_assert_uint_eq(out_npy_header(buf, sizeof buf, bad, 1, 1, err, sizeof err), 0);
  ck_assert(strstr(err, "it's") != NULL);
  const out_npy_field empty[1] = {{"", OUT_NPY_F8}};
  ck_assert_uint_eq(out_npy_header(buf, sizeof buf, empty, 1, 1, err, sizeof err), 0);
  /* too small a buffer, and a header beyond version 1.0's 65535 bytes */
  ck_assert_uint_eq(out_npy_header(buf, 64, f, 3, 1, err, sizeof err), 0);
  static out_npy_field many[3000];
  static char big[200000];
  for (size_t i = 0; i < 3000; ++i)
    many[i] = (out_npy_field){"a_rather_long_field_name", OUT_NPY_F8};
  ck_assert_uint_eq(out_npy_header(big, sizeof big, many, 3000, 1, err, sizeof err), 0);
  ck_assert(strstr(err, "does not fit") != NULL);
}
END_TEST

static uint32_t get_u32(const unsigned char *p) {
  uint32_t v;
  memcpy(&v, p, sizeof v);
  return v;
}

/* Where the test puts an axis value (independent of sweep_core's own). */
static void set_axis(sparky_params *p, sparky_input *in, const char *name, double v) {
  if (strcmp(name, "theta") == 0) {
    in->theta_rad = v;
  } else if (strcmp(name, "phi") == 0) {
    in->phi_rad = v;
  } else if (strcmp(name, "torque") == 0) {
    in->torque_Nm = v;
  } else {
    sparky_real *f = cli_param_field(p, name);
    ck_assert_ptr_nonnull(f);
    *f = v;
  }
}

/* The npy records: for every point, the axes, each result field (NaN at
 * points with no physical solution), flag_bits and feasible, at the
 * offsets the header's descr says (packed), in grid order, equal bit for
 * bit to the library's at that point, for every way sweep_run walks a
 * grid: torque inner (one linearisation per row: sparky_forward exactly),
 * torque alone (one for the grid), torque outer, inputs only, a parameter
 * outer or inner (sparky_model_forward at each point). */
START_TEST(npy_records_match_library) {
  static const char *const axes[][2] = {{"theta=0.0005:1.4:37", "torque=-30:40:41"},
                                        {"torque=-30:40:9", "theta=0.0005:1.4:11"},
                                        {"torque=-300:400:57", NULL},
                                        {"phi=-0.6:0.6:13", "theta=0.0005:1.5:7"},
                                        {"mu3=0:0.8:9", "torque=-30:40:8"},
                                        {"theta=0.1:1.5:6", "M=5:60:7"}};
  for (size_t g = 0; g < sizeof axes / sizeof axes[0]; ++g) {
    for (int all = 0; all <= 1; ++all) {
      sweep_spec s;
      grid_spec(&s, axes[g][0], axes[g][1]);
      sweep_col cols[SWEEP_MAX_COLS];
      size_t n = sweep_columns(&s, all, 1, cols);
      char *buf = NULL;
      size_t len = 0;
      FILE *f = open_memstream(&buf, &len);
      char err[256];
      unsigned long long pts = (unsigned long long)sweep_points(&s);
      ck_assert_int_eq(
          sweep_writer_begin(&the_writer, f, SWEEP_ENC_NPY, cols, n, pts, err, sizeof err), 0);
      ck_assert_int_eq(sweep_run(&s, writer_cell, &the_writer), 0);
      ck_assert_int_eq(sweep_writer_end(&the_writer), 0);
      fclose(f);
      size_t h = (size_t)(unsigned char)buf[8] + ((size_t)(unsigned char)buf[9] << 8) + 10;
      size_t rec = 0;
      for (size_t i = 0; i < n; ++i) {
        rec += cols[i].kind == SWEEP_COL_FLAG_BITS ? 4 : cols[i].kind == SWEEP_COL_FEASIBLE ? 1 : 8;
      }
      ck_assert_uint_eq(rec, s.naxes * 8 + (all ? 21 * 8 + 4 + 1 : 6 * 8 + 4 + 1));
      ck_assert_uint_eq(len, h + pts * rec);
      long invalid = 0, k = 0;
      long n1 = s.naxes > 1 ? s.axis[1].n : 1;
      for (long i = 0; i < s.axis[0].n; ++i) {
        for (long j = 0; j < n1; ++j, ++k) {
          sparky_params p = s.p;
          sparky_input in = s.in;
          double v0 = cli_range_value(&s.axis[0], i),
                 v1 = s.naxes > 1 ? cli_range_value(&s.axis[1], j) : 0.0;
          set_axis(&p, &in, s.axis[0].name, v0);
          if (s.naxes > 1)
            set_axis(&p, &in, s.axis[1].name, v1);
          sparky_state st;
          /* torque innermost: sparky_forward() exactly; else the model's
           * direct evaluation, itself within rounding of sparky_forward() */
          uint32_t flags;
          const char *inner = s.axis[s.naxes - 1].name;
          if (strcmp(inner, "torque") == 0) {
            flags = sparky_forward(&p, &in, s.dir, s.mode, &st);
          } else {
            sparky_model mdl;
            ck_assert_uint_eq(sparky_model_init(&mdl, &p), 0);
            flags = sparky_model_forward(&mdl, &in, s.dir, s.mode, &st);
            sparky_state ref;
            uint32_t rf = sparky_forward(&p, &in, s.dir, s.mode, &ref);
            ck_assert_uint_eq(rf & SPARKY_FLAGS_INVALID, flags & SPARKY_FLAGS_INVALID);
            double scale = fabs(ref.F_Wy_N) + fabs(ref.F_Oy_N) + fabs(ref.N_y_N) + 1.0;
            ck_assert_msg((rf & SPARKY_FLAGS_INVALID) != 0u ||
                              fabs(st.a_mps2 - ref.a_mps2) <= 1e-9 * scale,
                          "model_forward a %.17g vs sparky_forward %.17g", st.a_mps2, ref.a_mps2);
          }
          int bad = (flags & SPARKY_FLAGS_INVALID) != 0u;
          invalid += bad;
          const unsigned char *r = (const unsigned char *)buf + h + (size_t)k * rec;
          out_cell cells[CLI_STATE_NCOLS];
          char fb[256];
          cli_state_cells(&st, cells, fb, sizeof fb);
          for (size_t c = 0; c < n; ++c) {
            if (cols[c].kind == SWEEP_COL_FLAG_BITS) {
              ck_assert_msg(get_u32(r) == flags, "grid %zu point %ld: flags %u vs %u", g, k,
                            get_u32(r), flags);
              r += 4;
              continue;
            }
            if (cols[c].kind == SWEEP_COL_FEASIBLE) {
              ck_assert_uint_eq(*r, flags == 0u ? 1u : 0u);
              r += 1;
              continue;
            }
            double v;
            memcpy(&v, r, 8);
            r += 8;
            if (cols[c].kind == SWEEP_COL_AXIS) {
              ck_assert(v == (c == 0 ? v0 : v1));
              continue;
            }
            size_t q = 0;
            while (strcmp(cli_state_cols[q].name, cols[c].name) != 0)
              ++q;
            if (bad) {
              ck_assert_msg(isnan(v), "%s at an invalid point: %g", cols[c].name, v);
            } else {
              ck_assert_msg(memcmp(&v, &cells[q].num, 8) == 0,
                            "grid %zu point %ld %s: %.17g vs %.17g", g, k, cols[c].name, v,
                            cells[q].num);
            }
          }
        }
      }
      if (g == 0) {
        ck_assert_int_gt(invalid, 0);
        ck_assert_int_lt(invalid, k);
      }
      free(buf);
    }
  }
}
END_TEST

/* sweep_check in the inverse mode: what it refuses, and that the torque is
 * no longer an input (a fixed torque out of the domain is not read). */
START_TEST(sweep_accel_check) {
  sweep_spec s;
  base_spec(&s);
  char err[512];
  s.naxes = 1;
  ck_assert_int_eq(cli_parse_range("accel=-1:1:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1); /* an accel axis needs the mode */
  ck_assert_msg(strstr(err, "accel_mode") != NULL, "%s", err);
  s.accel_mode = 1;
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), 0);
  s.in.torque_Nm = 5e6; /* not an input here */
  ck_assert_msg(sweep_check(&s, err, sizeof err) == 0, "%s", err);
  s.dir = SPARKY_DIR_REST;
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "--direction rest") != NULL, "%s", err);
  s.dir = SPARKY_DIR_BACKWARD;
  ck_assert_int_eq(cli_parse_range("torque=0:1:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "the torque is the result") != NULL, "%s", err);
  ck_assert_int_eq(cli_parse_range("accel=0:2e6:3", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "|accel| must be at most") != NULL, "%s", err);
  ck_assert_int_eq(cli_parse_range("theta=0.2:1.4:3", &s.axis[0], err, sizeof err), 0);
  s.accel_mps2 = -2e6; /* a fixed target out of the domain */
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "--accel") != NULL, "%s", err);
  s.accel_mps2 = NAN;
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), -1);
  s.accel_mps2 = 1e6; /* the edge is in */
  ck_assert_msg(sweep_check(&s, err, sizeof err) == 0, "%s", err);
}
END_TEST

/* Checks each point of an inverse-mode grid against the library called
 * directly: sparky_inverse() for the torque, then sparky_forward() at it
 * (what eval --accel does), bit for bit; where either is invalid, a zero
 * torque and only the invalid flags. */
typedef struct accel_ref {
  const sweep_spec *s;
  long k, invalid, feasible;
} accel_ref;

static int accel_point(const double *vals, const sparky_state *st, void *ctx) {
  accel_ref *r = ctx;
  const sweep_spec *s = r->s;
  sparky_params p = s->p;
  sparky_input in = s->in;
  double a = s->accel_mps2;
  for (size_t ax = 0; ax < s->naxes; ++ax) {
    if (strcmp(s->axis[ax].name, "accel") == 0) {
      a = vals[ax];
    } else {
      set_axis(&p, &in, s->axis[ax].name, vals[ax]);
    }
  }
  sparky_real T = 0.0;
  uint32_t fi = sparky_inverse(&p, &in, s->dir, a, &T);
  sparky_state ref;
  memset(&ref, 0, sizeof ref);
  in.torque_Nm = T;
  uint32_t ff = sparky_forward(&p, &in, s->dir, s->mode, &ref);
  if (((fi | ff) & SPARKY_FLAGS_INVALID) != 0u) {
    ck_assert_msg(st->flags == ((fi | ff) & SPARKY_FLAGS_INVALID), "point %ld: flags %#x, want %#x",
                  r->k, st->flags, (fi | ff) & SPARKY_FLAGS_INVALID);
    ck_assert(vals[2] == 0.0);
    r->invalid++;
  } else {
    ck_assert_msg(memcmp(&vals[2], &T, sizeof T) == 0, "point %ld: torque %.17g vs %.17g", r->k,
                  vals[2], T);
    /* field by field: the padding after flags is not part of the state */
    out_cell got[CLI_STATE_NCOLS], want[CLI_STATE_NCOLS];
    char fg[256], fw[256];
    cli_state_cells(st, got, fg, sizeof fg);
    cli_state_cells(&ref, want, fw, sizeof fw);
    ck_assert_uint_eq(st->flags, ref.flags);
    for (size_t q = 0; q < CLI_STATE_NCOLS; ++q) {
      ck_assert_msg(memcmp(&got[q].num, &want[q].num, sizeof got[q].num) == 0,
                    "point %ld %s: %.17g vs %.17g", r->k, cli_state_cols[q].name, got[q].num,
                    want[q].num);
    }
    r->feasible += st->flags == 0u;
  }
  r->k++;
  return 0;
}

START_TEST(sweep_accel_matches_library) {
  static const struct {
    const char *a0, *a1;
    double accel;
    sparky_direction dir;
    sparky_mode mode;
  } grids[] = {
      {"theta=0.0005:1.4:15", NULL, 0.4, SPARKY_DIR_FORWARD,
       SPARKY_MODE_PUSH}, /* one linearisation a point */
      {"accel=-1:1:9", NULL, 0.0, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH}, /* one for the grid */
      {"accel=-2:2:7", "theta=0.0005:1.4:8", 0.0, SPARKY_DIR_BACKWARD,
       SPARKY_MODE_LIFT_PULL}, /* accel outer */
      {"theta=0.0005:1.4:8", "accel=-2:2:7", 0.0, SPARKY_DIR_FORWARD,
       SPARKY_MODE_LIFT_PUSH}, /* one a row */
      {"M=5:80:6", "accel=0:1:5", 0.0, SPARKY_DIR_FORWARD,
       SPARKY_MODE_PUSH}, /* a parameter outer */
      {"accel=0:1:5", "mu3=0:0.9:6", 0.0, SPARKY_DIR_BACKWARD,
       SPARKY_MODE_PUSH},                                                  /* a parameter inner */
      {"phi=-0.6:0.6:9", NULL, 1e6, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH}, /* torques beyond 1e6 */
  };
  for (size_t g = 0; g < sizeof grids / sizeof grids[0]; ++g) {
    sweep_spec s;
    base_spec(&s);
    s.in.theta_rad = 1.2;
    s.dir = grids[g].dir;
    s.mode = grids[g].mode;
    s.accel_mode = 1;
    s.accel_mps2 = grids[g].accel;
    char err[512];
    ck_assert_int_eq(cli_parse_range(grids[g].a0, &s.axis[0], err, sizeof err), 0);
    s.naxes = 1;
    if (grids[g].a1 != NULL) {
      ck_assert_int_eq(cli_parse_range(grids[g].a1, &s.axis[1], err, sizeof err), 0);
      s.naxes = 2;
    }
    ck_assert_msg(sweep_check(&s, err, sizeof err) == 0, "grid %zu: %s", g, err);
    accel_ref r = {&s, 0, 0, 0};
    ck_assert_int_eq(sweep_run(&s, accel_point, &r), 0);
    ck_assert_int_eq(r.k, (long)sweep_points(&s));
    if (strstr(grids[g].a0, "theta=0.0005:") != NULL ||
        (grids[g].a1 && strstr(grids[g].a1, "theta=0.0005:") != NULL)) {
      ck_assert_int_gt(r.invalid, 0); /* sin(theta) < 1e-3: geometry */
      ck_assert_int_lt(r.invalid, r.k);
    }
    if (grids[g].accel == 1e6)
      ck_assert_int_eq(r.invalid, r.k); /* every torque beyond the domain */
    if (g == 1)
      ck_assert_int_gt(r.feasible, 0);
  }
}
END_TEST

static int block_to_writer(const sweep_block *b, void *ctx) {
  ck_assert(b->n >= 1 && b->n <= SWEEP_BLOCK);
  return sweep_writer_block(ctx, b);
}

/* The block path (sweep_run_blocks + sweep_writer_block, what sweep runs)
 * writes the same bytes as point by point, for a grid that is not a whole
 * number of blocks, both encodings, both column sets. */
START_TEST(sweep_blocks_match_points) {
  sweep_spec s;
  /* 143 points: 2 blocks and 15; the second grid the inverse mode */
  grid_spec(&s, _i == 0 ? "theta=0.0005:1.4:13" : "accel=-1:1:13",
            _i == 0 ? "torque=-30:40:11" : "theta=0.0005:1.4:11");
  static sweep_block blk;
  for (int npy = 0; npy <= 1; ++npy) {
    for (int all = 0; all <= 1; ++all) {
      sweep_col cols[SWEEP_MAX_COLS];
      size_t n = sweep_columns(&s, all, npy, cols);
      char *b1 = NULL, *b2 = NULL;
      size_t l1 = 0, l2 = 0;
      char err[256];
      FILE *f = open_memstream(&b1, &l1);
      ck_assert_int_eq(sweep_writer_begin(&the_writer, f, npy ? SWEEP_ENC_NPY : SWEEP_ENC_CSV, cols,
                                          n, 143, err, sizeof err),
                       0);
      ck_assert_int_eq(sweep_run(&s, writer_cell, &the_writer), 0);
      ck_assert_int_eq(sweep_writer_end(&the_writer), 0);
      fclose(f);
      f = open_memstream(&b2, &l2);
      ck_assert_int_eq(sweep_writer_begin(&the_writer, f, npy ? SWEEP_ENC_NPY : SWEEP_ENC_CSV, cols,
                                          n, 143, err, sizeof err),
                       0);
      ck_assert_int_eq(sweep_run_blocks(&s, &blk, block_to_writer, &the_writer), 0);
      ck_assert_int_eq(sweep_writer_end(&the_writer), 0);
      fclose(f);
      ck_assert_msg(l1 == l2 && memcmp(b1, b2, l1) == 0, "npy=%d all=%d: %zu vs %zu bytes", npy,
                    all, l1, l2);
      free(b1);
      free(b2);
    }
  }
}
END_TEST

/* A column list of another order (the column-by-column npy writer): the
 * same bytes as the fixed ones would put there. */
START_TEST(npy_other_column_order) {
  sweep_spec s;
  grid_spec(&s, "theta=0.0005:1.4:15", "torque=-30:40:4");
  sweep_col all[SWEEP_MAX_COLS];
  size_t na = sweep_columns(&s, 1, 1, all);
  /* torque, x_p, flag_bits, theta, a, feasible, margin_slip */
  const char *want[] = {"torque", "x_p", "flag_bits", "theta", "a", "feasible", "margin_slip"};
  sweep_col cols[7];
  for (size_t i = 0; i < 7; ++i) {
    size_t k = 0;
    while (k < na && strcmp(all[k].name, want[i]) != 0)
      ++k;
    ck_assert_uint_lt(k, na);
    cols[i] = all[k];
  }
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  char err[256];
  ck_assert_int_eq(sweep_writer_begin(&the_writer, f, SWEEP_ENC_NPY, cols, 7, 60, err, sizeof err),
                   0);
  ck_assert_int_eq(sweep_run(&s, writer_cell, &the_writer), 0);
  ck_assert_int_eq(sweep_writer_end(&the_writer), 0);
  fclose(f);
  size_t h = (size_t)(unsigned char)buf[8] + ((size_t)(unsigned char)buf[9] << 8) + 10;
  const size_t rec = 8 + 8 + 4 + 8 + 8 + 1 + 8;
  ck_assert_uint_eq(len, h + 60 * rec);
  long k = 0, invalid = 0;
  for (long i = 0; i < 15; ++i) {
    for (long j = 0; j < 4; ++j, ++k) {
      sparky_input in = s.in;
      in.theta_rad = cli_range_value(&s.axis[0], i);
      in.torque_Nm = cli_range_value(&s.axis[1], j);
      sparky_state st;
      uint32_t fl = sparky_forward(&s.p, &in, s.dir, s.mode, &st);
      int bad = (fl & SPARKY_FLAGS_INVALID) != 0u;
      invalid += bad;
      const unsigned char *r = (const unsigned char *)buf + h + (size_t)k * rec;
      double d[5];
      memcpy(&d[0], r, 8);
      memcpy(&d[1], r + 8, 8);
      memcpy(&d[2], r + 20, 8);
      memcpy(&d[3], r + 28, 8);
      memcpy(&d[4], r + 37, 8);
      ck_assert(d[0] == in.torque_Nm && d[2] == in.theta_rad);
      ck_assert_uint_eq(get_u32(r + 16), fl);
      ck_assert_uint_eq(r[36], fl == 0u);
      if (bad) {
        ck_assert(isnan(d[1]) && isnan(d[3]) && isnan(d[4]));
      } else {
        ck_assert(d[1] == st.x_p_m && d[3] == st.a_mps2 && d[4] == st.margins.slip_N);
      }
    }
  }
  ck_assert_int_gt(invalid, 0);
  free(buf);
}
END_TEST

/* A non-finite result at a valid point is an internal error and writes
 * nothing; fewer points than announced fail the npy file; a failing stream
 * is reported. */
START_TEST(sweep_writer_errors) {
  sweep_spec s;
  grid_spec(&s, "theta=0.2:1.4:3", NULL);
  sweep_col cols[SWEEP_MAX_COLS];
  char err[256];
  const double vals[2] = {1.0, 0.0};
  sparky_state st;
  sparky_forward(&s.p, &s.in, s.dir, s.mode, &st);
  for (int npy = 0; npy <= 1; ++npy) {
    size_t n = sweep_columns(&s, 1, npy, cols);
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    ck_assert_int_eq(sweep_writer_begin(&the_writer, f, npy ? SWEEP_ENC_NPY : SWEEP_ENC_CSV, cols,
                                        n, 2, err, sizeof err),
                     0);
    size_t before = the_writer.used;
    sparky_state bad = st;
    bad.flags = 0u;
    bad.margins.slip_N = (sparky_real)INFINITY;
    ck_assert_int_eq(sweep_writer_point(&the_writer, vals, &bad), -1);
    ck_assert_uint_eq(the_writer.used, before);
    bad.margins.slip_N = st.margins.slip_N;
    bad.F_Ox_N = (sparky_real)NAN;
    ck_assert_int_eq(sweep_writer_point(&the_writer, vals, &bad), -1);
    bad.flags = SPARKY_FLAG_GEOMETRY; /* no physical solution: NaN is not looked at */
    ck_assert_int_eq(sweep_writer_point(&the_writer, vals, &bad), 0);
    int rc = sweep_writer_end(&the_writer); /* 1 of 2 announced points */
    fclose(f);
    if (npy) {
      ck_assert_int_eq(rc, -1);
    } else {
      ck_assert_int_eq(rc, 0);
      ck_assert(strstr(buf, "nan") == NULL && strstr(buf, "inf") == NULL);
    }
    free(buf);
  }
  /* the text column has no place in npy */
  size_t n = sweep_columns(&s, 0, 0, cols);
  ck_assert_int_eq(
      sweep_writer_begin(&the_writer, stdout, SWEEP_ENC_NPY, cols, n, 3, err, sizeof err), -1);
  ck_assert(strstr(err, "flags") != NULL);
  /* a full device: the failing block write is reported */
  FILE *full = fopen("/dev/full", "w");
  if (full != NULL) {
    grid_spec(&s, "theta=0.2:1.4:20000", NULL);
    n = sweep_columns(&s, 1, 1, cols);
    ck_assert_int_eq(
        sweep_writer_begin(&the_writer, full, SWEEP_ENC_NPY, cols, n, 20000, err, sizeof err), 0);
    int rc = sweep_run(&s, writer_cell, &the_writer);
    if (rc == 0)
      rc = sweep_writer_end(&the_writer);
    ck_assert_int_ne(rc, 0);
    fclose(full);
  }
}
END_TEST

/* ------------------------------------------------------------- push-pull */

/* envelope's and push-pull's grids: both ends of each in the angle's range. */
START_TEST(angle_grids_checked) {
  cli_range th, ph;
  pp_default_grids(&th, &ph);
  ck_assert_int_eq(pp_check_angle_grids("envelope", &th, &ph), CLI_OK);
  ck_assert_int_eq(pp_grid_option("envelope", "theta", "0:1.5:3", &th), CLI_OK);
  ck_assert_int_eq(pp_check_angle_grids("envelope", &th, &ph), CLI_USAGE);
  ck_assert_int_eq(pp_grid_option("envelope", "theta", "0.0001:3.1415:3", &th), CLI_OK);
  ck_assert_int_eq(pp_check_angle_grids("envelope", &th, &ph), CLI_OK);
  ck_assert_int_eq(pp_grid_option("envelope", "phi", "-0.6:1.6:3", &ph), CLI_OK);
  ck_assert_int_eq(pp_check_angle_grids("envelope", &th, &ph), CLI_USAGE);
  ck_assert_int_eq(pp_grid_option("envelope", "phi", "-1.5707:1.5707:3", &ph), CLI_OK);
  ck_assert_int_eq(pp_check_angle_grids("envelope", &th, &ph), CLI_OK);
}
END_TEST

START_TEST(push_pull_best_is_grid_max) {
  sparky_params p = default_params();
  cli_range th, ph;
  char err[256];
  ck_assert_int_eq(cli_parse_range("theta=0.3:1.5:9", &th, err, sizeof err), 0);
  ck_assert_int_eq(cli_parse_range("phi=-0.4:0.4:7", &ph, err, sizeof err), 0);
  pp_best b;
  pp_best_over_grid(&p, &th, &ph, &b);
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    double best = -1e300;
    int any = 0;
    for (long i = 0; i < th.n; ++i) {
      for (long j = 0; j < ph.n; ++j) {
        sparky_input in = {(sparky_real)cli_range_value(&th, i),
                           (sparky_real)cli_range_value(&ph, j), 0};
        sparky_strategy_comparison cmp;
        sparky_push_pull(&p, &in, &cmp);
        if (cmp.feasible_mask & (1u << m)) {
          any = 1;
          if (cmp.gain_mps2[m] > best)
            best = cmp.gain_mps2[m];
        }
      }
    }
    ck_assert_int_eq(b.feasible[m], any);
    if (any)
      ck_assert(b.gain_mps2[m] == best);
  }
  ck_assert(b.winner >= 0);
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    if (b.feasible[m])
      ck_assert(b.gain_mps2[b.winner] >= b.gain_mps2[m]);
  }
}
END_TEST

/* --- ode.c: the CVODE wrapper, run against each SUNDIALS it is built with
 * (Debian's 6.4 in check-cli-unit, 7.1.1 in check-cli-sundials7) --- */

static int decay_rhs(double t, const double *y, double *ydot, void *user) {
  (void)t;
  (void)user;
  ydot[0] = -y[0];
  return 0;
}

static int half_root(double t, const double *y, double *g, void *user) {
  (void)t;
  (void)user;
  g[0] = y[0] - 0.5;
  return 0;
}

static int failing_rhs(double t, const double *y, double *ydot, void *user) {
  (void)t;
  (void)y;
  (void)user;
  ydot[0] = 0.0;
  return -1;
}

START_TEST(ode_root_and_reach) {
  ode_problem pb = {1, 1, decay_rhs, half_root, NULL};
  double y0 = 1.0, y = 0.0, t = 0.0;
  int roots[1] = {0};
  char err[256] = "";
  ode *o = ode_create(&pb, 0.0, &y0, 1e-10, 1e-12, err, sizeof err);
  ck_assert_msg(o != NULL, "ode_create: %s", err);
  ck_assert_int_eq(ode_advance(o, 2.0, &t, &y, roots), ODE_ROOT);
  ck_assert_int_eq(roots[0], -1); /* y - 0.5 falling */
  ck_assert_double_eq_tol(t, log(2.0), 1e-8);
  ck_assert_double_eq_tol(y, 0.5, 1e-8);
  ck_assert_int_eq(ode_advance(o, 2.0, &t, &y, roots), ODE_REACHED);
  ck_assert_double_eq(t, 2.0);
  ck_assert_double_eq_tol(y, exp(-2.0), 1e-8);
  ck_assert_int_gt(ode_steps(o), 10);
  ode_free(o);
}
END_TEST

/* A failure comes back as a message with CVODE's own text, and CVODE prints
 * nothing itself (SUNDIALS 7's default handler would write to stderr). */
START_TEST(ode_failure_message) {
  ode_problem pb = {1, 0, failing_rhs, NULL, NULL};
  double y0 = 1.0, y = 0.0, t = 0.0;
  char err[256] = "";
  ode *o = ode_create(&pb, 0.0, &y0, 1e-8, 1e-10, err, sizeof err);
  ck_assert_msg(o != NULL, "ode_create: %s", err);
  char path[] = "/tmp/check_cli_ode_XXXXXX";
  int fd = mkstemp(path);
  ck_assert_int_ge(fd, 0);
  (void)unlink(path);
  (void)fflush(stderr);
  int saved = dup(2);
  ck_assert_int_ge(saved, 0);
  ck_assert_int_eq(dup2(fd, 2), 2);
  int r = ode_advance(o, 1.0, &t, &y, NULL);
  (void)fflush(stderr);
  ck_assert_int_eq(dup2(saved, 2), 2);
  (void)close(saved);
  off_t printed = lseek(fd, 0, SEEK_END);
  (void)close(fd);
  const char *msg = ode_message(o);
  ck_assert_int_eq(r, -1);
  ck_assert_msg(strncmp(msg, "CVODE at t = 0 s: ", 18) == 0, "%s", msg);
  ck_assert_msg(strstr(msg, "(flag -8)") != NULL, "%s", msg); /* CV_RHSFUNC_FAIL */
  ck_assert_msg(strstr(msg, "CVode: ") != NULL && strstr(msg, "right-hand side") != NULL,
                "CVODE's text missing: %s", msg);
  ck_assert_msg(printed == 0, "CVODE printed %ld bytes to stderr", (long)printed);
  ode_free(o);
}
END_TEST

/* ------------------------------------------------------------ constraints */
START_TEST(constraint_table) {
  sparky_margins m;
  memset(&m, 0, sizeof m);
  m.floor_N = 1;
  m.contact_N = 2;
  m.contact_dir_N = 3;
  m.tip_front_Nm = 4;
  m.tip_back_Nm = 5;
  m.slip_N = 6;
  m.torque_Nm = 7;
  m.stick_N = 8;
  static const char *const units[CLI_CONSTRAINT_COUNT] = {"N",   "N", "N",   "N*m",
                                                          "N*m", "N", "N*m", "N"};
  for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
    /* the flag bits' order, and the library's names */
    ck_assert_uint_eq(cli_constraint_flag(i), 1u << i);
    ck_assert_str_eq(cli_constraint_name(i), sparky_flag_name(1u << i));
    ck_assert_str_eq(cli_constraint_unit(i), units[i]);
    ck_assert_double_eq(cli_constraint_margin(&m, i), (double)(i + 1));
    for (int mode = 0; mode < SPARKY_MODE_COUNT; ++mode) {
      ck_assert_uint_gt(strlen(cli_constraint_meaning(i, (sparky_mode)mode)), 10);
    }
    char buf[256];
    char want[256];
    snprintf(want, sizeof want, "%s (%s)", cli_constraint_name(i),
             cli_constraint_meaning(i, SPARKY_MODE_PUSH));
    ck_assert_str_eq(cli_constraint_describe(i, SPARKY_MODE_PUSH, buf, sizeof buf), want);
  }
  /* the grasp decides what contact and contact_dir mean */
  ck_assert_ptr_nonnull(strstr(cli_constraint_meaning(2, SPARKY_MODE_PUSH), "friction cone"));
  ck_assert_ptr_nonnull(strstr(cli_constraint_meaning(2, SPARKY_MODE_LIFT_PUSH), "presses down"));
  ck_assert_ptr_nonnull(strstr(cli_constraint_meaning(2, SPARKY_MODE_LIFT_PULL), "presses down"));
  ck_assert_ptr_nonnull(strstr(cli_constraint_meaning(1, SPARKY_MODE_PUSH), "pull (F_Lx < 0)"));
  ck_assert_ptr_nonnull(
      strstr(cli_constraint_meaning(1, SPARKY_MODE_LIFT_PULL), "push (F_Lx > 0)"));
  ck_assert_ptr_nonnull(strstr(cli_constraint_meaning(3, SPARKY_MODE_PUSH), "not the robot"));
  /* out of range */
  for (int i = -1; i <= CLI_CONSTRAINT_COUNT; i += CLI_CONSTRAINT_COUNT + 1) {
    ck_assert_ptr_null(cli_constraint_name(i));
    ck_assert_uint_eq(cli_constraint_flag(i), 0u);
    ck_assert_str_eq(cli_constraint_unit(i), "");
    ck_assert_str_eq(cli_constraint_meaning(i, SPARKY_MODE_PUSH), "");
    ck_assert_double_eq(cli_constraint_margin(&m, i), 0.0);
    char buf[8] = "x";
    ck_assert_str_eq(cli_constraint_describe(i, SPARKY_MODE_PUSH, buf, sizeof buf), "");
  }
  char small[8];
  ck_assert_str_eq(cli_constraint_describe(0, SPARKY_MODE_PUSH, small, sizeof small), "floor (");
}
END_TEST

/* ------------------------------------------------------------ sim report */
static sim_sample report_sample(double t, unsigned violated, double margin, double v, double v_ref,
                                int no_torque) {
  sim_sample s;
  memset(&s, 0, sizeof s);
  s.t_s = t;
  s.v_mps = v;
  s.v_ref_mps = v_ref;
  s.violated = violated;
  s.st.margins.contact_dir_N = (sparky_real)margin;
  s.st.margins.floor_N = (sparky_real)margin;
  s.no_feasible_torque = no_torque;
  return s;
}

static char *report_text(const sim_report *r, int *lines) {
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  ck_assert_ptr_nonnull(f);
  *lines = sim_report_print(r, f);
  ck_assert_int_eq(fclose(f), 0);
  return buf;
}

START_TEST(sim_report_spans) {
  sim_config c;
  sim_config_defaults(&c);
  sim_report r;
  sim_report_init(&r, &c);
  const unsigned cd = 1u << SIM_V_CONTACT_DIR, fl = 1u << SIM_V_FLOOR;
  /* contact_dir in four intervals, the last open at the end; floor for an
   * instant (a violation at t = 1 cleared at once) */
  const double times[] = {0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0, 1.0, 1.5};
  const unsigned masks[] = {0, cd, 0, cd, 0, cd, 0, cd, cd | fl, cd, cd};
  const double margins[] = {1, -2, 1, -7.5, 1, -3, 1, -1, -4, -1, -1};
  for (size_t k = 0; k < sizeof times / sizeof times[0]; ++k) {
    sim_sample smp = report_sample(times[k], masks[k], margins[k], 0, 0, 0);
    sim_report_add(&r, &smp);
  }
  ck_assert_uint_eq(sim_report_violated(&r), cd | fl);
  int lines = 0;
  char *text = report_text(&r, &lines);
  ck_assert_int_eq(lines, 2);
  char want[1024];
  snprintf(want, sizeof want,
           "sparky-dyn: simulate: floor violated at t = 1 s (0 s in all), worst margin -4 N at t = "
           "1 s: %s\n"
           "sparky-dyn: simulate: contact_dir violated in 4 intervals: 0.1..0.2, 0.3..0.4, "
           "0.5..0.6, ..., last "
           "0.7..1.5 s (1.1 s in all), worst margin -7.5 N at t = 0.3 s: %s\n",
           cli_constraint_meaning(0, SPARKY_MODE_PUSH),
           cli_constraint_meaning(2, SPARKY_MODE_PUSH));
  ck_assert_str_eq(text, want);
  free(text);
}
END_TEST

START_TEST(sim_report_controller) {
  sim_config c;
  sim_config_defaults(&c);
  c.source = SIM_TRACK;
  sim_report r;
  sim_report_init(&r, &c);
  /* a clean start, then saturated from 1 s to the end, no torque at all from 2 s */
  const unsigned sat = 1u << SIM_V_SATURATION;
  const double times[] = {0, 1, 2, 3};
  const double v[] = {0.4, 0.5, 1.5, 2.5};
  const unsigned masks[] = {0, sat, sat, sat};
  const int none[] = {0, 0, 1, 1};
  int lines = 0;
  for (size_t k = 0; k < 4; ++k) {
    sim_sample smp = report_sample(times[k], masks[k], 1, v[k], 0.5, none[k]);
    sim_report_add(&r, &smp);
    if (k == 0) {
      /* tracking well so far: nothing to say */
      char *text = report_text(&r, &lines);
      ck_assert_int_eq(lines, 0);
      ck_assert_str_eq(text, "");
      free(text);
    }
  }
  ck_assert_uint_eq(sim_report_violated(&r), sat);
  char *text = report_text(&r, &lines);
  ck_assert_int_eq(lines, 3);
  ck_assert_str_eq(text, "sparky-dyn: simulate: no feasible torque from t = 2 to 3 s (1 of 3 s): "
                         "every torque violates a "
                         "constraint there: the motion shown is not physically achievable (the "
                         "controller clamped into "
                         "[-T_max, T_max])\n"
                         "sparky-dyn: simulate: the controller saturated (its torque clamped to "
                         "the feasible range) from t "
                         "= 1 to 3 s (2 of 3 s)\n"
                         "sparky-dyn: simulate: the controller's tracking error v_ref - v: final "
                         "-2 m/s, largest -2 m/s at "
                         "t = 3 s\n");
  free(text);
}
END_TEST

/* --- the violation report: constraint.c's tally, sweep's and envelope's
 * use of it, push-pull's infeasible lines --- */

/* What f (an open_memstream) holds, closed; the caller frees it. */
static char *mem_text(FILE *f, char **buf) {
  ck_assert_int_eq(fclose(f), 0);
  return *buf;
}

START_TEST(violation_tally) {
  cli_tally t;
  cli_tally_init(&t);
  sparky_margins m;
  memset(&m, 0, sizeof m);
  const double a0[2] = {0.5, 10}, a1[2] = {0.7, 20}, a2[2] = {0.9, 30}, a3[2] = {1.1, 40};
  cli_tally_add(&t, 0u, &m, a0); /* feasible */
  m.slip_N = -2.5;
  m.torque_Nm = -1;
  cli_tally_add(&t, SPARKY_FLAG_SLIP | SPARKY_FLAG_TORQUE, &m, a1);
  m.slip_N = -2.5; /* a tie: the first point is kept */
  m.torque_Nm = -3;
  cli_tally_add(&t, SPARKY_FLAG_SLIP | SPARKY_FLAG_TORQUE, &m, a2);
  m.slip_N = -100; /* an invalid point's margins mean nothing */
  cli_tally_add(&t, SPARKY_FLAG_SLIP | SPARKY_FLAG_GEOMETRY | SPARKY_FLAG_ILL_POSED, &m, a3);
  cli_tally_add(&t, SPARKY_FLAG_ILL_POSED, NULL, a3);
  ck_assert_uint_eq(t.points, 5);
  ck_assert_uint_eq(t.invalid, 2);
  ck_assert_uint_eq(t.invalid_by[0], 1); /* geometry */
  ck_assert_uint_eq(t.invalid_by[1], 2); /* ill_posed */
  ck_assert_uint_eq(t.violated[5], 2);   /* slip */
  ck_assert_uint_eq(t.violated[6], 2);   /* torque */
  ck_assert_double_eq(t.worst[5], -2.5);
  ck_assert(t.at[5][0] == 0.7 && t.at[5][1] == 20);
  ck_assert_double_eq(t.worst[6], -3);
  ck_assert(t.at[6][0] == 0.9 && t.at[6][1] == 30);
  for (int i = 0; i < 5; ++i)
    ck_assert_uint_eq(t.violated[i], 0);
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  ck_assert_ptr_nonnull(f);
  const char *axes[2] = {"theta", "torque"};
  ck_assert_int_eq(cli_tally_report(f, &t, "sweep", SPARKY_MODE_PUSH, axes, 2), 0);
  ck_assert_str_eq(mem_text(f, &buf),
                   "sparky-dyn: sweep: slip violated at 2 of 5 points; worst margin -2.5 N at "
                   "theta=0.7, torque=20: the wheels slip on the floor: |F_Wx| > mu_w F_Wy\n"
                   "sparky-dyn: sweep: torque violated at 2 of 5 points; worst margin -3 N*m at "
                   "theta=0.9, torque=30: the motor torque exceeds T_max\n"
                   "sparky-dyn: sweep: no physical solution at 2 of 5 points (geometry 1, "
                   "ill_posed 2)\n");
  free(buf);
  /* one axis; nothing at all when every point is feasible */
  f = open_memstream(&buf, &len);
  ck_assert_int_eq(cli_tally_report(f, &t, "sweep", SPARKY_MODE_PUSH, axes, 1), 0);
  ck_assert_ptr_nonnull(strstr(mem_text(f, &buf), "worst margin -3 N*m at theta=0.9: the motor"));
  free(buf);
  cli_tally_init(&t);
  cli_tally_add(&t, 0u, &m, a0);
  f = open_memstream(&buf, &len);
  ck_assert_int_eq(cli_tally_report(f, &t, "sweep", SPARKY_MODE_PUSH, axes, 2), 0);
  ck_assert_str_eq(mem_text(f, &buf), "");
  free(buf);
}
END_TEST

START_TEST(violation_state_lines) {
  sparky_state st;
  memset(&st, 0, sizeof st);
  st.flags = SPARKY_FLAG_CONTACT_DIR | SPARKY_FLAG_TIP_BACK;
  st.margins.contact_dir_N = -3.21;
  st.margins.tip_back_Nm = -0.5;
  st.margins.slip_N = -7; /* not flagged: not said */
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  ck_assert_int_eq(cli_report_state(f, "eval", NULL, SPARKY_MODE_LIFT_PUSH, &st), 0);
  ck_assert_str_eq(mem_text(f, &buf),
                   "sparky-dyn: eval: contact_dir violated, margin -3.21 N: the hand presses down "
                   "on the box's corner (F_Ly < 0), which a corner grasp cannot\n"
                   "sparky-dyn: eval: tip_back violated, margin -0.5 N*m: the box tips backward "
                   "over its rear edge (not the robot)\n");
  free(buf);
  f = open_memstream(&buf, &len);
  st.flags = SPARKY_FLAG_TIP_BACK;
  ck_assert_int_eq(cli_report_state(f, "eval", "by X", SPARKY_MODE_PUSH, &st), 0);
  ck_assert_str_eq(mem_text(f, &buf), "sparky-dyn: eval: tip_back violated by X, margin -0.5 "
                                      "N*m: the box tips backward over its rear edge (not the "
                                      "robot)\n");
  free(buf);
  /* feasible, or no solution at all (eval refuses that): nothing */
  for (int k = 0; k < 2; ++k) {
    st.flags = k == 0 ? 0u : SPARKY_FLAG_TIP_BACK | SPARKY_FLAG_NUMERIC;
    f = open_memstream(&buf, &len);
    ck_assert_int_eq(cli_report_state(f, "eval", NULL, SPARKY_MODE_PUSH, &st), 0);
    ck_assert_str_eq(mem_text(f, &buf), "");
    free(buf);
  }
}
END_TEST

/* sweep_tally_block over a grid: the counts and worst margins of the
 * points one by one (sparky_forward). */
typedef struct tally_check {
  cli_tally t;
} tally_check;

static int tally_blocks(const sweep_block *b, void *ctx) {
  sweep_tally_block(&((tally_check *)ctx)->t, b);
  return 0;
}

START_TEST(sweep_tally_matches_points) {
  sweep_spec s;
  base_spec(&s);
  char err[512];
  ck_assert_int_eq(cli_parse_range("theta=0.0005:1.5005:31", &s.axis[0], err, sizeof err), 0);
  ck_assert_int_eq(cli_parse_range("torque=0:40:37", &s.axis[1], err, sizeof err), 0);
  s.naxes = 2;
  ck_assert_int_eq(sweep_check(&s, err, sizeof err), 0);
  static sweep_block b;
  tally_check c;
  cli_tally_init(&c.t);
  ck_assert_int_eq(sweep_run_blocks(&s, &b, tally_blocks, &c), 0);
  unsigned long long n = 0, invalid = 0, violated[CLI_CONSTRAINT_COUNT] = {0};
  double worst[CLI_CONSTRAINT_COUNT] = {0};
  for (long i = 0; i < s.axis[0].n; ++i) {
    for (long j = 0; j < s.axis[1].n; ++j) {
      sparky_input in = s.in;
      in.theta_rad = cli_range_value(&s.axis[0], i);
      in.torque_Nm = cli_range_value(&s.axis[1], j);
      sparky_state st;
      uint32_t fl = sparky_forward(&s.p, &in, s.dir, s.mode, &st);
      ++n;
      if (fl & SPARKY_FLAGS_INVALID) {
        ++invalid;
        continue;
      }
      for (int k = 0; k < CLI_CONSTRAINT_COUNT; ++k) {
        if (!(fl & cli_constraint_flag(k)))
          continue;
        double g = cli_constraint_margin(&st.margins, k);
        if (violated[k]++ == 0 || g < worst[k])
          worst[k] = g;
      }
    }
  }
  ck_assert_uint_eq(c.t.points, n);
  ck_assert_uint_eq(c.t.invalid, invalid);
  ck_assert_uint_gt(invalid, 0); /* theta -0.1 .. 0: geometry */
  int some = 0;
  for (int k = 0; k < CLI_CONSTRAINT_COUNT; ++k) {
    ck_assert_uint_eq(c.t.violated[k], violated[k]);
    ck_assert(c.t.worst[k] == worst[k]); /* torque inner: eval's numbers exactly */
    some |= violated[k] > 0;
  }
  ck_assert(some);
}
END_TEST

START_TEST(envelope_conflict) {
  /* the library's affine constraints map onto the flags as its evaluation
   * sets them: a row clearly negative sets its flag, all clearly positive
   * clear it */
  sparky_params p = default_params();
  int infeasible = 0;
  for (int mode = 0; mode < SPARKY_MODE_COUNT; ++mode) {
    for (int i = 0; i < 15; ++i) {
      for (int k = 0; k < 13; ++k) {
        sparky_input in = {0.1 + 0.1 * i, -0.6 + 0.1 * k, 0};
        sparky_direction dir =
            mode == SPARKY_MODE_LIFT_PULL ? SPARKY_DIR_BACKWARD : SPARKY_DIR_FORWARD;
        sparky_linear lin;
        if (sparky_linearize(&p, &in, dir, (sparky_mode)mode, &lin) & SPARKY_FLAGS_INVALID)
          continue;
        for (double T = -30; T <= 30; T += 7.5) {
          sparky_state st;
          in.torque_Nm = T;
          uint32_t fl = sparky_forward(&p, &in, dir, (sparky_mode)mode, &st);
          for (int c = 0; c < SPARKY_CONSTRAINT_COUNT; ++c) {
            double v = lin.constraint[c].c0 + lin.constraint[c].c1 * T;
            if (v < -1e-6)
              ck_assert(fl & cli_constraint_flag(cli_constraint_of_affine(c)));
          }
        }
        sparky_envelope_result env;
        uint32_t fl = sparky_envelope(&p, &in, dir, (sparky_mode)mode, &env);
        unsigned c = pp_conflict(&lin);
        if (fl & SPARKY_FLAG_INFEASIBLE) {
          ck_assert_uint_ne(c, 0u);
          ++infeasible;
        } else {
          ck_assert_uint_eq(c, 0u);
        }
      }
    }
  }
  ck_assert_int_gt(infeasible, 0);
  ck_assert_int_eq(cli_constraint_of_affine(-1), -1);
  ck_assert_int_eq(cli_constraint_of_affine(SPARKY_CONSTRAINT_COUNT), -1);
  ck_assert_int_eq(cli_constraint_of_affine(11), 7);
  /* the torque limit against a bound above it: exactly those two */
  sparky_linear lin;
  memset(&lin, 0, sizeof lin);
  for (int c = 0; c < SPARKY_CONSTRAINT_COUNT; ++c)
    lin.constraint[c].c0 = 1;                  /* always holds */
  lin.constraint[4] = (sparky_affine){-50, 1}; /* tip front: T >= 50 */
  lin.constraint[8] = (sparky_affine){20, -1}; /* torque: T <= 20 */
  lin.constraint[9] = (sparky_affine){20, 1};  /* torque: T >= -20 */
  ck_assert_uint_eq(pp_conflict(&lin), (1u << 3) | (1u << 6));
  lin.constraint[0] = (sparky_affine){-1, 0}; /* floor fails at every torque */
  ck_assert_uint_eq(pp_conflict(&lin), 1u | (1u << 3) | (1u << 6));
  lin.flags = SPARKY_FLAG_GEOMETRY;
  ck_assert_uint_eq(pp_conflict(&lin), 0u);
}
END_TEST

START_TEST(envelope_report_lines) {
  sparky_params p = default_params();
  p.eq6_inertia = -1; /* the report below was read with the printed sign */
  env_tally e, e2;
  env_tally_init(&e);
  env_tally_init(&e2);
  unsigned long long infeasible = 0;
  for (int i = 0; i < 17; ++i) {
    for (int k = 0; k < 5; ++k) {
      sparky_input in = {-0.1 + 0.1 * i, -0.4 + 0.2 * k, 0};
      sparky_envelope_result env;
      uint32_t fl = sparky_envelope(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &env);
      infeasible += (fl & SPARKY_FLAG_INFEASIBLE) != 0u;
      env_tally_add(&e, &p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, fl);
      /* the conflict found once (envelope's data) tallies the same */
      const unsigned c = env_conflict(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, fl);
      env_tally_add_conflict(&e2, &in, fl, c);
      sparky_linear lin;
      (void)sparky_linearize(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &lin);
      if ((fl & SPARKY_FLAG_INFEASIBLE) && !(fl & SPARKY_FLAGS_INVALID)) {
        ck_assert_uint_eq(c, pp_conflict(&lin));
        ck_assert_uint_ne(c, 0u);
      } else {
        ck_assert_uint_eq(c, 0u);
      }
    }
  }
  ck_assert_mem_eq(&e, &e2, sizeof e);
  ck_assert_uint_eq(e.t.points, 85);
  ck_assert_uint_eq(e.infeasible, infeasible);
  ck_assert_uint_gt(e.t.invalid, 0); /* theta <= 0 */
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  ck_assert_int_eq(env_tally_report(f, &e, SPARKY_MODE_PUSH), 0);
  char want[256];
  snprintf(want, sizeof want,
           "sparky-dyn: envelope: no feasible torque at %llu of 85 grid points (theta -0.1..",
           infeasible);
  const char *text = mem_text(f, &buf);
  ck_assert_msg(strncmp(text, want, strlen(want)) == 0, "%s", text);
  ck_assert_ptr_nonnull(strstr(text, " excludes every torque the other constraints allow at "));
  ck_assert_ptr_nonnull(strstr(text, "sparky-dyn: envelope: no physical solution at "));
  ck_assert_ptr_nonnull(strstr(text, " of 85 grid points (geometry "));
  free(buf);
  env_tally_init(&e);
  f = open_memstream(&buf, &len);
  ck_assert_int_eq(env_tally_report(f, &e, SPARKY_MODE_PUSH), 0);
  ck_assert_str_eq(mem_text(f, &buf), "");
  free(buf);
}
END_TEST

START_TEST(push_pull_infeasible_lines) {
  cli_range v;
  char err[256];
  ck_assert_int_eq(cli_parse_range("M=10:100:10", &v, err, sizeof err), 0);
  static pp_best best[10];
  memset(best, 0, sizeof best);
  for (int i = 0; i < 10; ++i) {
    best[i].feasible[0] = 1;
    best[i].feasible[1] = i < 7;                /* lift-push: M 80..100 */
    best[i].feasible[2] = i % 2 == 1 && i != 9; /* lift-pull: every other, and the last */
  }
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  ck_assert_int_eq(pp_report_infeasible(f, best, &v), 0);
  ck_assert_str_eq(mem_text(f, &buf),
                   "sparky-dyn: push-pull: lift-push: no feasible torque on the theta x phi grid "
                   "at 3 of 10 values (M 80..100)\n"
                   "sparky-dyn: push-pull: lift-pull: no feasible torque on the theta x phi grid "
                   "at 6 of 10 values (M 10, 30, 50, 70, ...)\n");
  free(buf);
  for (int i = 0; i < 10; ++i)
    best[i].feasible[1] = best[i].feasible[2] = 1;
  f = open_memstream(&buf, &len);
  ck_assert_int_eq(pp_report_infeasible(f, best, &v), 0);
  ck_assert_str_eq(mem_text(f, &buf), "");
  free(buf);
}
END_TEST

START_TEST(constraint_help_names_every_flag) {
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  ck_assert_ptr_nonnull(f);
  cli_constraint_print_help(f);
  ck_assert_int_eq(fclose(f), 0);
  for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b) {
    char entry[64];
    snprintf(entry, sizeof entry, "\n  %-13s ", sparky_flag_name(1u << b));
    ck_assert_msg(strstr(buf, entry) != NULL, "no entry for %s", sparky_flag_name(1u << b));
  }
  /* wrapped to 80 columns */
  for (const char *line = buf; *line != '\0';) {
    size_t n = strcspn(line, "\n");
    ck_assert_uint_le(n, 80);
    line += n + (line[n] == '\n');
  }
  ck_assert_ptr_nonnull(strstr(buf, "not the robot"));
  ck_assert_ptr_nonnull(strstr(buf, "friction cone"));
  ck_assert_ptr_nonnull(strstr(buf, "presses"));
  free(buf);
  ck_assert_str_eq(cli_invalid_meaning(SPARKY_FLAG_SLIP), "");
}
END_TEST

/* ---- plant frames (plant_frames.h) -------------------------------------- */

/* A sample packs into the DBC's raw values, rounded at the DBC's scales in
 * double (a wheel travel of 1234.56789 m survives, which float does not). */
START_TEST(plant_pack_round_trip) {
  const plant_sample s = {0.01234, -1.5, 1234.56789, 0.4567, 200, 0x1ABCDEFu};
  uint8_t imu[8], wheel[8];
  ck_assert_int_eq(plant_pack_sensors(&s, imu, wheel), 0);
  struct sparky_can_sensor_imu_t im;
  struct sparky_can_sensor_wheel_t wh;
  ck_assert_int_eq(sparky_can_sensor_imu_unpack(&im, imu, 8), 0);
  ck_assert_int_eq(sparky_can_sensor_wheel_unpack(&wh, wheel, 8), 0);
  ck_assert_int_eq(im.pitch, 123);
  ck_assert_int_eq(im.pitch_rate, -1500);
  ck_assert_int_eq(im.imu_seq, 200);
  ck_assert_uint_eq(im.sample_time_us, 0xABCDEFu); /* modulo 2^24 */
  ck_assert_int_eq(wh.wheel_position, 123456789);
  ck_assert_int_eq(wh.wheel_velocity, 457);
  ck_assert_int_eq(wh.wheel_seq, 200);
  /* the scales are the DBC's: the generated decoders agree */
  ck_assert_double_eq_tol(sparky_can_sensor_imu_pitch_decode(im.pitch), 0.0123, 1e-7);
  ck_assert_double_eq_tol(sparky_can_sensor_imu_pitch_rate_decode(im.pitch_rate), -1.5, 1e-6);
  ck_assert_double_eq_tol(sparky_can_sensor_wheel_wheel_velocity_decode(wh.wheel_velocity), 0.457,
                          1e-6);
  ck_assert_double_eq_tol(sparky_can_sensor_wheel_wheel_position_decode(100000), 1.0, 1e-6);
}
END_TEST

/* Outside its range or not finite: the raw minimum ("no valid
 * measurement"), said in the result's bits; the other signals unchanged. */
START_TEST(plant_pack_out_of_range) {
  const plant_sample s = {3.2, NAN, -25000.0, 31.0, 1, 0};
  uint8_t imu[8], wheel[8];
  ck_assert_int_eq(plant_pack_sensors(&s, imu, wheel),
                   PLANT_BAD_PITCH | PLANT_BAD_PITCH_RATE | PLANT_BAD_WHEEL | PLANT_BAD_WHEEL_RATE);
  struct sparky_can_sensor_imu_t im;
  struct sparky_can_sensor_wheel_t wh;
  ck_assert_int_eq(sparky_can_sensor_imu_unpack(&im, imu, 8), 0);
  ck_assert_int_eq(sparky_can_sensor_wheel_unpack(&wh, wheel, 8), 0);
  ck_assert_int_eq(im.pitch, INT16_MIN);
  ck_assert_int_eq(im.pitch_rate, INT16_MIN);
  ck_assert_int_eq(wh.wheel_position, INT32_MIN);
  ck_assert_int_eq(wh.wheel_velocity, INT16_MIN);
  ck_assert(!sparky_can_sensor_imu_pitch_is_in_range(im.pitch));
  ck_assert(!sparky_can_sensor_wheel_wheel_position_is_in_range(wh.wheel_position));
  /* the edges are in range */
  const plant_sample e = {3.1416, -30.0, 20000.0, -30.0, 2, 0};
  ck_assert_int_eq(plant_pack_sensors(&e, imu, wheel), 0);
}
END_TEST

static void drive_frame(int16_t torque_raw, uint8_t state, uint8_t fresh, uint8_t d[8]) {
  struct sparky_can_drive_torque_t m;
  memset(&m, 0, sizeof m);
  m.torque_applied = torque_raw;
  m.state = state;
  m.sensors_fresh = fresh;
  m.imu_seq_echo = 7;
  m.sample_time_echo = 123456;
  ck_assert_int_eq(sparky_can_drive_torque_pack(d, &m, 8), 8);
}

/* DriveTorque: decoded in N*m; every malformed frame rejected by class,
 * the output untouched. */
START_TEST(plant_unpack_drive_classes) {
  uint8_t d[8];
  plant_drive out;
  drive_frame(-1234, 2, 3, d);
  ck_assert_int_eq(plant_unpack_drive(0, 0, 0, 8, d, &out), PLANT_REJ_NONE);
  ck_assert_double_eq_tol(out.torque_Nm, -12.34, 1e-12);
  ck_assert_int_eq(out.state, 2);
  ck_assert_int_eq(out.sensors_fresh, 3);
  ck_assert_int_eq(out.imu_seq_echo, 7);
  ck_assert_uint_eq(out.sample_echo_us, 123456u);
  plant_drive keep = out;
  ck_assert_int_eq(plant_unpack_drive(1, 0, 0, 8, d, &out), PLANT_REJ_FORMAT);
  ck_assert_int_eq(plant_unpack_drive(0, 1, 0, 8, d, &out), PLANT_REJ_FORMAT);
  ck_assert_int_eq(plant_unpack_drive(0, 0, 1, 8, d, &out), PLANT_REJ_FORMAT);
  ck_assert_int_eq(plant_unpack_drive(0, 0, 0, 7, d, &out), PLANT_REJ_DLC);
  drive_frame(30001, 2, 3, d);
  ck_assert_int_eq(plant_unpack_drive(0, 0, 0, 8, d, &out), PLANT_REJ_RANGE);
  drive_frame(100, 5, 3, d);
  ck_assert_int_eq(plant_unpack_drive(0, 0, 0, 8, d, &out), PLANT_REJ_RANGE);
  ck_assert_double_eq(out.torque_Nm, keep.torque_Nm);
  ck_assert_str_eq(plant_reject_name(PLANT_REJ_RANGE), "range");
  ck_assert_str_eq(plant_reject_name(PLANT_REJ_DLC), "dlc");
  ck_assert_str_eq(plant_reject_name(PLANT_REJ_FORMAT), "format");
}
END_TEST

static Suite *suite(void) {
  Suite *s = suite_create("cli");
  TCase *t = tcase_create("parse");
  tcase_add_test(t, num_ok);
  tcase_add_test(t, num_bad);
  tcase_add_test(t, count_parse);
  tcase_add_test(t, whole_parse);
  tcase_add_test(t, can_send_velocity);
  tcase_add_test(t, range_ok);
  tcase_add_test(t, range_decimal_points);
  tcase_add_test(t, range_bad);
  tcase_add_test(t, common_parse_exact_names);
  tcase_add_test(t, angle_ranges);
  tcase_add_test(t, constraint_table);
  tcase_add_test(t, constraint_help_names_every_flag);
  tcase_add_test(t, violation_tally);
  tcase_add_test(t, violation_state_lines);
  suite_add_tcase(s, t);
  t = tcase_create("params");
  tcase_add_checked_fixture(t, setup_tmp, teardown_tmp);
  tcase_add_test(t, params_default_file);
  tcase_add_test(t, params_errors);
  tcase_add_test(t, params_set);
  tcase_add_test(t, params_body_keys);
  tcase_add_test(t, params_format_strict);
  tcase_add_test(t, params_key_check);
  tcase_add_test(t, params_default_path_env);
  tcase_add_test(t, params_overlay);
  suite_add_tcase(s, t);
  t = tcase_create("profile");
  tcase_add_checked_fixture(t, setup_tmp, teardown_tmp);
  tcase_add_test(t, profile_ok);
  tcase_add_test(t, profile_between_knots_exact);
  tcase_add_test(t, profile_errors);
  tcase_add_test(t, profile_velocity_kind);
  tcase_add_test(t, profile_file);
  tcase_add_test(t, text_file_limits);
  suite_add_tcase(s, t);
  t = tcase_create("output");
  tcase_set_timeout(t, 120);
  tcase_add_checked_fixture(t, setup_tmp, teardown_tmp);
  tcase_add_test(t, output_csv_roundtrip);
  tcase_add_test(t, output_json);
  tcase_add_test(t, output_table_units);
  tcase_add_test(t, shortest_round_trip);
  tcase_add_test(t, shortest_layout);
  tcase_add_test(t, atomic_commit_abort);
  tcase_add_test(t, atomic_cleanup_pending);
  tcase_add_test(t, atomic_targets);
  tcase_add_test(t, atomic_finish_install);
  tcase_add_test(t, output_blank_cells);
  tcase_add_test(t, same_file);
  suite_add_tcase(s, t);
  t = tcase_create("eval");
  tcase_add_test(t, eval_core_matches_library);
  tcase_add_test(t, eval_core_invalid);
  tcase_add_test(t, flag_names_join);
  suite_add_tcase(s, t);
  t = tcase_create("simulate");
  tcase_set_timeout(t, 60);
  tcase_add_test(t, sim_report_spans);
  tcase_add_test(t, sim_report_controller);
  tcase_add_test(t, sim_analytic_decelerating);
  tcase_add_test(t, sim_analytic_accelerating);
  tcase_add_test(t, sim_static_friction);
  tcase_add_test(t, sim_profile_start_event);
  tcase_add_test(t, sim_violation_stop);
  tcase_add_test(t, sim_torque_event_time);
  tcase_add_test(t, sim_profile_knot_on_output_grid);
  tcase_add_test(t, sim_controller_tracks);
  tcase_add_test(t, sim_track_profile_follows_plan);
  tcase_add_test(t, sim_track_huge_command_saturates);
  tcase_add_test(t, sim_track_profile_not_against_plan);
  tcase_add_test(t, sim_track_profile_error_decays);
  tcase_add_test(t, sim_track_profile_reverses);
  tcase_add_test(t, sim_track_profile_starts_at_knot);
  tcase_add_test(t, sim_track_profile_rest_obeys_friction);
  tcase_add_test(t, sim_profile_knots_ulps_apart);
  tcase_add_loop_test(t, sim_track_profile_stops_at_plan_end, 0,
                      (int)(sizeof plan_dts / sizeof plan_dts[0]));
  tcase_add_test(t, sim_bad_config);
  tcase_add_test(t, sim_jam_direction_not_taken);
  tcase_add_test(t, sim_jam_refused_at_start);
  tcase_add_test(t, sim_jam_at_stop);
  tcase_add_test(t, sim_jam_while_moving);
  tcase_add_test(t, sim_jam_random_runs);
  suite_add_tcase(s, t);
  t = tcase_create("ode");
  tcase_add_test(t, ode_root_and_reach);
  tcase_add_test(t, ode_failure_message);
  suite_add_tcase(s, t);
  t = tcase_create("sweep");
  tcase_add_test(t, sweep_grid);
  tcase_add_test(t, sweep_params_axis);
  tcase_add_test(t, sweep_limits);
  tcase_add_test(t, sweep_csv_matches_generic);
  tcase_add_test(t, sweep_column_sets);
  tcase_add_test(t, npy_header_layout);
  tcase_add_test(t, npy_records_match_library);
  tcase_add_test(t, sweep_writer_errors);
  tcase_add_test(t, npy_other_column_order);
  tcase_add_loop_test(t, sweep_blocks_match_points, 0, 2);
  tcase_add_test(t, sweep_accel_check);
  tcase_add_test(t, sweep_accel_matches_library);
  tcase_add_test(t, push_pull_best_is_grid_max);
  tcase_add_test(t, sweep_tally_matches_points);
  tcase_add_test(t, envelope_conflict);
  tcase_add_test(t, envelope_report_lines);
  tcase_add_test(t, push_pull_infeasible_lines);
  tcase_add_test(t, angle_grids_checked);
  suite_add_tcase(s, t);
  t = tcase_create("plant");
  tcase_add_test(t, plant_pack_round_trip);
  tcase_add_test(t, plant_pack_out_of_range);
  tcase_add_test(t, plant_unpack_drive_classes);
  suite_add_tcase(s, t);
  return s;
}

int main(void) {
  SRunner *r = srunner_create(suite());
  srunner_run_all(r, CK_NORMAL);
  int failed = srunner_ntests_failed(r);
  srunner_free(r);
  return failed == 0 ? 0 : 1;
}
