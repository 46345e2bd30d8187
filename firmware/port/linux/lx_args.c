/*
 * lx_args.c - sparky-fw's command line (lx_args.h).
 */
#include "lx_args.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "lx_ifname.h"

void lx_usage(FILE *f) {
  (void)fprintf(
      f,
      "usage: sparky-fw --iface IFACE --node N [options]\n"
      "  --iface IFACE          SocketCAN interface (vcan0, can0)\n"
      "  --node N               node id 1..63 (frame id = N << 5 | command)\n"
      "  --rate HZ              control rate, 1..10000 (default 1000)\n"
      "  --telemetry-hz HZ      telemetry rate, 0 (off) or 0.1..rate (default 100)\n"
      "  --heartbeat-hz HZ      heartbeat rate, 0.1..rate (default 10)\n"
      "  --watchdog-s S         command timeout, 0.001..60 (default 0.1)\n"
      "  --timeout-action A     zero (torque 0 at once) or ramp (controlled stop)\n"
      "  --stop-ramp NMPS       ramp rate of the controlled stop, N*m/s (default 100)\n"
      "  --reply-on-command     send TelemetryTorque in the tick of each accepted Command\n"
      "  --param-file PATH      saved parameters: loaded at start (newest valid copy), written\n"
      "                         by ParamSave (two copies, each with a CRC); created if missing\n"
      "  --tick SOURCE          clock (default: tick_hz on CLOCK_MONOTONIC) or sync: one tick\n"
      "                         per Sync frame of a simulated bench (the clock until the first;\n"
      "                         the node's time advances one period per tick)\n"
      "  --sync-timeout-ms MS   with --tick sync: no Sync for MS ms of wall time is a loss,\n"
      "                         said and counted: back on the clock (the samples go stale:\n"
      "                         fault sensor in closed loop); 1..60000 (default 1000)\n"
      "  --sensor-max-age-ticks N  a sensor sample older than N tick periods is stale,\n"
      "                         1..1000 (default 3; for a bench that delays or drops\n"
      "                         its sensor frames on purpose)\n"
      "  --duration S           stop after S seconds (default: run until SIGINT/SIGTERM)\n"
      "  --quiet                no messages on stderr\n"
      "  --version              print the version and exit\n"
      "A value follows its option or is joined to it (--node=3); numbers are decimal,\n"
      "N and HZ of --node and --rate digits only.\n"
      "Protocol: data/sparky.dbc, docs/protocol.md.\n");
}

/* A decimal number in [lo, hi].  strtod alone would also take C's
 * hexadecimal floats (0x1p0), which sparky-dyn refuses as well. */
static int parse_num(const char *opt, const char *s, double lo, double hi, double *out) {
  const char *digits = s[0] == '+' || s[0] == '-' ? s + 1 : s;
  int hex = digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X');
  char *end = NULL;
  errno = 0;
  double v = strtod(s, &end);
  if (hex || s[0] == '\0' || end == NULL || *end != '\0' || errno != 0 || !(v >= lo && v <= hi)) {
    (void)fprintf(stderr, "sparky-fw: %s: '%s' is not a number in [%g, %g]\n", opt, s, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

/* A whole number in [lo, hi], in decimal digits (no sign, exponent or
 * fraction: "1e0" or "3.0" for a node id is a typo, not 1 or 3). */
static int parse_whole(const char *opt, const char *s, long lo, long hi, long *out) {
  char *end = NULL;
  errno = 0;
  long v = s[0] >= '0' && s[0] <= '9' ? strtol(s, &end, 10) : -1;
  if (end == NULL || *end != '\0' || errno != 0 || v < lo || v > hi) {
    (void)fprintf(stderr, "sparky-fw: %s: '%s' is not a whole number in [%ld, %ld] (in digits)\n",
                  opt, s, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

/* 1 if s has no control bytes (it may be echoed to the terminal). */
static int printable(const char *s) {
  for (const unsigned char *p = (const unsigned char *)s; *p != '\0'; ++p) {
    if (*p < ' ' || *p == 0x7fu) {
      return 0;
    }
  }
  return 1;
}

static const char *const opt_names[LX_OPT_COUNT] = {"--help",
                                                    "-h",
                                                    "--version",
                                                    "--reply-on-command",
                                                    "--quiet",
                                                    "--iface",
                                                    "--node",
                                                    "--rate",
                                                    "--telemetry-hz",
                                                    "--heartbeat-hz",
                                                    "--watchdog-s",
                                                    "--stop-ramp",
                                                    "--duration",
                                                    "--timeout-action",
                                                    "--param-file",
                                                    "--tick",
                                                    "--sync-timeout-ms",
                                                    "--sensor-max-age-ticks"};

/* The option command-line element elt names in full ("--name" or
 * "--name=VALUE"), or -1. */
static int opt_index(const char *elt) {
  size_t len = strncmp(elt, "--", 2) == 0 ? strcspn(elt, "=") : strlen(elt);
  for (int k = 0; k < LX_OPT_COUNT; ++k) {
    if (strlen(opt_names[k]) == len && strncmp(elt, opt_names[k], len) == 0) {
      return k;
    }
  }
  return -1;
}

/* The value of option k (not a flag) into a; 0 or -1 (said on stderr). */
static int take_value(int k, const char *o, const char *v, lx_args *a) {
  switch (k) {
  case LX_OPT_PARAM_FILE: a->param_file = v; return 0;
  case LX_OPT_IFACE:
    a->iface = v;
    if (!lx_iface_name_ok(v)) {
      /* the port retries a missing interface for ever: a name Linux cannot
       * give one must fail here */
      (void)fprintf(stderr,
                    "sparky-fw: --iface: '%s' is not a network interface name (1 to 15 characters, "
                    "no '/', ':' or spaces)\n",
                    printable(v) ? v : "(with control characters)");
      return -1;
    }
    return 0;
  case LX_OPT_NODE: return parse_whole(o, v, 1, 63, &a->node);
  case LX_OPT_RATE: return parse_whole(o, v, 1, 10000, &a->rate);
  case LX_OPT_TELEMETRY:
    a->have_tlm = 1;
    if (parse_num(o, v, 0, 10000, &a->telemetry_hz) != 0) {
      return -1;
    }
    /* The core takes 0 (off) or 0.1 Hz and up: name that rule here, not
     * the "rates must not exceed --rate" of the check in main. */
    if (a->telemetry_hz > 0 && a->telemetry_hz < 0.1) {
      (void)fprintf(stderr, "sparky-fw: %s: '%s' is neither 0 (off) nor in [0.1, 10000]\n", o, v);
      return -1;
    }
    return 0;
  case LX_OPT_HEARTBEAT: a->have_hb = 1; return parse_num(o, v, 0.1, 10000, &a->heartbeat_hz);
  case LX_OPT_WATCHDOG: return parse_num(o, v, 0.001, 60, &a->watchdog_s);
  case LX_OPT_STOP_RAMP: return parse_num(o, v, 0.001, 1e5, &a->stop_ramp);
  case LX_OPT_DURATION: return parse_num(o, v, 0, 1e9, &a->duration_s);
  case LX_OPT_SYNC_TIMEOUT: return parse_whole(o, v, 1, 60000, &a->sync_timeout_ms);
  case LX_OPT_SENSOR_AGE: return parse_whole(o, v, 1, 1000, &a->sensor_age);
  case LX_OPT_TICK:
    if (strcmp(v, "clock") == 0 || strcmp(v, "sync") == 0) {
      a->tick_sync = strcmp(v, "sync") == 0;
      return 0;
    }
    (void)fprintf(stderr, "sparky-fw: --tick: '%s' is neither clock nor sync\n",
                  printable(v) ? v : "(with control characters)");
    return -1;
  case LX_OPT_TIMEOUT_ACTION:
    if (strcmp(v, "zero") == 0 || strcmp(v, "ramp") == 0) {
      a->ramp = strcmp(v, "ramp") == 0;
      return 0;
    }
    (void)fprintf(stderr, "sparky-fw: --timeout-action: '%s' is neither zero nor ramp\n",
                  printable(v) ? v : "(with control characters)");
    return -1;
  default: return -1;
  }
}

/* Options as sparky-dyn takes them: "--name VALUE" or "--name=VALUE", names
 * in full, each at most once (a node started with two different rates or
 * ids is an operator's mistake, not "the last wins"). */
int lx_parse_args(int argc, char **argv, lx_args *a) {
  memset(a, 0, sizeof *a);
  a->node = -1;
  a->rate = 1000;
  a->watchdog_s = 0.1;
  a->stop_ramp = 100;
  a->duration_s = -1;
  a->sync_timeout_ms = 1000;
  unsigned char *seen = a->seen;
  for (int i = 1; i < argc; ++i) {
    const char *elt = argv[i];
    int k = opt_index(elt);
    if (k < 0) {
      (void)fprintf(stderr, "sparky-fw: %s '%s'\n",
                    elt[0] == '-' ? "unknown option" : "unexpected argument",
                    printable(elt) ? elt : "(with control characters)");
      return -1;
    }
    const char *o = opt_names[k];
    if (seen[k]++ != 0) {
      (void)fprintf(stderr, "sparky-fw: option '%s' given twice\n", o);
      return -1;
    }
    const char *eq = strncmp(elt, "--", 2) == 0 ? strchr(elt, '=') : NULL;
    if (k <= LX_OPT_QUIET && eq != NULL) {
      (void)fprintf(stderr, "sparky-fw: %s takes no value\n", o);
      return -1;
    }
    if (k == LX_OPT_HELP || k == LX_OPT_H) {
      lx_usage(stdout);
      return 1;
    } else if (k == LX_OPT_VERSION) {
      a->version = 1;
      return 1;
    } else if (k == LX_OPT_REPLY) {
      a->reply = 1;
    } else if (k == LX_OPT_QUIET) {
      a->quiet = 1;
    } else if (eq == NULL && i + 1 >= argc) {
      (void)fprintf(stderr, "sparky-fw: %s: missing value\n", o);
      return -1;
    } else if (take_value(k, o, eq != NULL ? eq + 1 : argv[++i], a) != 0) {
      return -1;
    }
  }
  if (a->iface == NULL || (a->node < 0 && a->param_file == NULL)) {
    (void)fprintf(stderr, "sparky-fw: --iface and --node are required (--node may come from a "
                          "--param-file with a saved boot_node_id)\n");
    return -1;
  }
  if (seen[LX_OPT_SYNC_TIMEOUT] && !a->tick_sync) {
    (void)fprintf(stderr, "sparky-fw: --sync-timeout-ms needs --tick sync\n");
    return -1;
  }
  return 0;
}
