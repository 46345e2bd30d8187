/*
 * main.c - sparky-fw: the motor-controller core on a SocketCAN interface.
 *
 *   sparky-fw --iface vcan0 --node 1 [--rate 1000] [--telemetry-hz 100]
 *             [--heartbeat-hz 10] [--watchdog-s 0.1] [--timeout-action zero|ramp]
 *             [--stop-ramp NMPS] [--reply-on-command] [--duration S] [--quiet]
 *
 * Ticks at --rate Hz on CLOCK_MONOTONIC (clock_nanosleep, absolute deadlines;
 * a tick more than one period late is counted and the schedule restarts
 * from now instead of bursting).  Messages go to stderr, one line per state
 * change of the link.  SIGINT / SIGTERM: torque 0, close, exit 0.
 * Exit status: 0 clean stop, 1 runtime failure (no CAN in the kernel),
 * 2 usage error.
 */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fw_core.h"
#include "lx_ifname.h"
#include "lx_link.h"
#include "sparky_params_default.h"

#ifndef FW_BUILD_ID
#define FW_BUILD_ID 0
#endif

static volatile sig_atomic_t g_stop;
static void on_signal(int sig) {
  (void)sig;
  g_stop = 1;
}

static int g_quiet;
static void log_line(void *arg, const char *msg) {
  (void)arg;
  if (!g_quiet) {
    (void)fprintf(stderr, "sparky-fw: %s\n", msg);
  }
}

static void usage(FILE *f) {
  (void)fprintf(
      f, "usage: sparky-fw --iface IFACE --node N [options]\n"
         "  --iface IFACE          SocketCAN interface (vcan0, can0)\n"
         "  --node N               node id 1..63 (frame id = N << 5 | command)\n"
         "  --rate HZ              control rate, 1..10000 (default 1000)\n"
         "  --telemetry-hz HZ      telemetry rate, 0 (off) or 0.1..rate (default 100)\n"
         "  --heartbeat-hz HZ      heartbeat rate, 0.1..rate (default 10)\n"
         "  --watchdog-s S         command timeout, 0.001..60 (default 0.1)\n"
         "  --timeout-action A     zero (torque 0 at once) or ramp (controlled stop)\n"
         "  --stop-ramp NMPS       ramp rate of the controlled stop, N*m/s (default 100)\n"
         "  --reply-on-command     send TelemetryTorque in the tick of each accepted Command\n"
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

typedef struct fw_args {
  const char *iface;
  long node, rate;
  double telemetry_hz, heartbeat_hz, watchdog_s, stop_ramp, duration_s;
  int ramp, reply, have_tlm, have_hb;
} fw_args;

/* 1 if s has no control bytes (it may be echoed to the terminal). */
static int printable(const char *s) {
  for (const unsigned char *p = (const unsigned char *)s; *p != '\0'; ++p) {
    if (*p < ' ' || *p == 0x7fu) {
      return 0;
    }
  }
  return 1;
}

enum {
  OPT_HELP,
  OPT_H,
  OPT_VERSION,
  OPT_REPLY,
  OPT_QUIET, /* flags: no value */
  OPT_IFACE,
  OPT_NODE,
  OPT_RATE,
  OPT_TELEMETRY,
  OPT_HEARTBEAT,
  OPT_WATCHDOG,
  OPT_STOP_RAMP,
  OPT_DURATION,
  OPT_TIMEOUT_ACTION,
  OPT_COUNT
};
static const char *const opt_names[OPT_COUNT] = {
    "--help",       "-h",          "--version",  "--reply-on-command", "--quiet",
    "--iface",      "--node",      "--rate",     "--telemetry-hz",     "--heartbeat-hz",
    "--watchdog-s", "--stop-ramp", "--duration", "--timeout-action"};

/* The option command-line element elt names in full ("--name" or
 * "--name=VALUE"), or -1. */
static int opt_index(const char *elt) {
  size_t len = strncmp(elt, "--", 2) == 0 ? strcspn(elt, "=") : strlen(elt);
  for (int k = 0; k < OPT_COUNT; ++k) {
    if (strlen(opt_names[k]) == len && strncmp(elt, opt_names[k], len) == 0) {
      return k;
    }
  }
  return -1;
}

/* The value of option k (not a flag) into a; 0 or -1 (said on stderr). */
static int take_value(int k, const char *o, const char *v, fw_args *a) {
  switch (k) {
  case OPT_IFACE:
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
  case OPT_NODE: return parse_whole(o, v, 1, 63, &a->node);
  case OPT_RATE: return parse_whole(o, v, 1, 10000, &a->rate);
  case OPT_TELEMETRY:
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
  case OPT_HEARTBEAT: a->have_hb = 1; return parse_num(o, v, 0.1, 10000, &a->heartbeat_hz);
  case OPT_WATCHDOG: return parse_num(o, v, 0.001, 60, &a->watchdog_s);
  case OPT_STOP_RAMP: return parse_num(o, v, 0.001, 1e5, &a->stop_ramp);
  case OPT_DURATION: return parse_num(o, v, 0, 1e9, &a->duration_s);
  case OPT_TIMEOUT_ACTION:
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
static int parse_args(int argc, char **argv, fw_args *a) {
  memset(a, 0, sizeof *a);
  a->node = -1;
  a->rate = 1000;
  a->watchdog_s = 0.1;
  a->stop_ramp = 100;
  a->duration_s = -1;
  unsigned char seen[OPT_COUNT] = {0};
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
    if (k <= OPT_QUIET && eq != NULL) {
      (void)fprintf(stderr, "sparky-fw: %s takes no value\n", o);
      return -1;
    }
    if (k == OPT_HELP || k == OPT_H) {
      usage(stdout);
      exit(0);
    } else if (k == OPT_VERSION) {
      (void)printf("sparky-fw %d.%d.%d (protocol %d.%d, build %06x)\n", FW_VERSION_MAJOR,
                   FW_VERSION_MINOR, FW_VERSION_PATCH, FW_PROTOCOL_MAJOR, FW_PROTOCOL_MINOR,
                   (unsigned)(FW_BUILD_ID & 0xFFFFFF));
      exit(0);
    } else if (k == OPT_REPLY) {
      a->reply = 1;
    } else if (k == OPT_QUIET) {
      g_quiet = 1;
    } else if (eq == NULL && i + 1 >= argc) {
      (void)fprintf(stderr, "sparky-fw: %s: missing value\n", o);
      return -1;
    } else if (take_value(k, o, eq != NULL ? eq + 1 : argv[++i], a) != 0) {
      return -1;
    }
  }
  if (a->iface == NULL || a->node < 0) {
    (void)fprintf(stderr, "sparky-fw: --iface and --node are required\n");
    return -1;
  }
  return 0;
}

static void add_ns(struct timespec *t, long ns) {
  t->tv_nsec += ns;
  while (t->tv_nsec >= 1000000000L) {
    t->tv_nsec -= 1000000000L;
    t->tv_sec++;
  }
}

static int ts_before(const struct timespec *a, const struct timespec *b) {
  return a->tv_sec < b->tv_sec || (a->tv_sec == b->tv_sec && a->tv_nsec < b->tv_nsec);
}

int main(int argc, char **argv) {
  fw_args a;
  if (parse_args(argc, argv, &a) != 0) {
    (void)fprintf(stderr, "sparky-fw: try 'sparky-fw --help'\n");
    return 2;
  }
  fw_config cfg = fw_config_default((uint8_t)a.node, (uint32_t)a.rate);
  cfg.watchdog_s = (sparky_real)a.watchdog_s;
  cfg.timeout_action = a.ramp ? FW_TIMEOUT_RAMP : FW_TIMEOUT_ZERO;
  cfg.stop_ramp_Nmps = (sparky_real)a.stop_ramp;
  cfg.reply_on_command = (uint8_t)a.reply;
  if (a.have_tlm) {
    cfg.telemetry_hz = (sparky_real)a.telemetry_hz;
  }
  if (a.have_hb) {
    cfg.heartbeat_hz = (sparky_real)a.heartbeat_hz;
  }
  if (fw_config_check(&cfg) != 0) {
    (void)fprintf(
        stderr,
        "sparky-fw: rates must not exceed --rate (telemetry %g Hz, heartbeat %g Hz, rate %g Hz)\n",
        (double)cfg.telemetry_hz, (double)cfg.heartbeat_hz, (double)a.rate);
    return 2;
  }

  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  if (sigaction(SIGINT, &sa, NULL) != 0 || sigaction(SIGTERM, &sa, NULL) != 0) {
    (void)perror("sparky-fw: sigaction");
    return 1;
  }

  static lx_link link;
  lx_link_init(&link, a.iface, (uint8_t)a.node, &lx_socketcan_ops);
  lx_link_service(&link, lx_now_us()); /* first attempt, silent: reported below */
  if (link.fd < 0 && (link.last_err == EAFNOSUPPORT || link.last_err == EPROTONOSUPPORT)) {
    (void)fprintf(stderr, "sparky-fw: %s: cannot create a CAN socket: %s\n", a.iface, lx_error_hint(link.last_err));
    return 1;
  }
  link.log = log_line;
  if (link.fd < 0) {
    char msg[512];
    (void)snprintf(msg, sizeof msg, "%s: cannot open: %s; retrying with back-off (ticking meanwhile)", a.iface,
             lx_error_hint(link.last_err));
    log_line(NULL, msg);
  } else {
    char msg[256];
    (void)snprintf(msg, sizeof msg, "%s: up", a.iface);
    log_line(NULL, msg);
  }

  static fw_core core;
  fw_hw hw = lx_link_hw(&link);
  sparky_params params = SPARKY_PARAMS_DEFAULT_INIT;
  fw_identity ident = {(uint32_t)(FW_BUILD_ID & 0xFFFFFF)};
  if (fw_core_init(&core, &hw, &cfg, &params, &ident) != 0) {
    (void)fprintf(stderr, "sparky-fw: internal error: core init failed\n");
    return 1;
  }
  if (!g_quiet) {
    (void)fprintf(stderr,
            "sparky-fw: node %u on %s at %u Hz (ids 0x%03x-0x%03x; telemetry %g Hz, heartbeat %g Hz, "
            "watchdog %g s, timeout action %s)\n",
            (unsigned)cfg.node_id, a.iface, (unsigned)cfg.tick_hz, (unsigned)cfg.node_id << 5,
            ((unsigned)cfg.node_id << 5) | 0x1Fu, (double)cfg.telemetry_hz, (double)cfg.heartbeat_hz,
            (double)cfg.watchdog_s, a.ramp ? "ramp" : "zero");
  }

  long period_ns = (long)(1e9 / (double)a.rate + 0.5);
  struct timespec next;
  if (clock_gettime(CLOCK_MONOTONIC, &next) != 0) {
    (void)fprintf(stderr, "sparky-fw: clock_gettime(CLOCK_MONOTONIC): %s\n", strerror(errno));
    return 1;
  }
  uint64_t start_us = lx_now_us();
  uint64_t late_ticks = 0;
  /* The whole tick (link service + core) and the periods skipped after a
   * stall reach the bus in TickStats / Counters (fw_core_port_report). */
  fw_tick_report rep = {0u, 0u};
  while (!g_stop) {
    uint32_t c0 = hw.cycles(hw.ctx);
    uint64_t now = lx_now_us();
    if (a.duration_s >= 0 && (double)(now - start_us) >= a.duration_s * 1e6) {
      break;
    }
    lx_link_service(&link, now);
    fw_core_tick(&core);
    uint32_t whole = hw.cycles(hw.ctx) - c0;
    rep.tick_cycles_max = whole > rep.tick_cycles_max ? whole : rep.tick_cycles_max;
    add_ns(&next, period_ns);
    struct timespec t;
    if (clock_gettime(CLOCK_MONOTONIC, &t) != 0) {
      t = next; /* cannot fail once it worked above (EINVAL/EFAULT only): count as on time */
    }
    struct timespec late = next;
    add_ns(&late, period_ns);
    if (ts_before(&late, &t)) {
      late_ticks++;
      /* Periods that passed without a tick (at least one). */
      double behind_ns = (double)(t.tv_sec - next.tv_sec) * 1e9 + (double)(t.tv_nsec - next.tv_nsec);
      double skipped = behind_ns / (double)period_ns;
      uint64_t add = skipped >= 4e9 ? 4000000000u : (uint64_t)skipped;
      uint64_t total = (uint64_t)rep.missed_ticks + (add < 1u ? 1u : add);
      rep.missed_ticks = total > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)total;
      fw_core_port_report(&core, &rep);
      next = t; /* more than a period behind: restart the schedule */
      continue;
    }
    fw_core_port_report(&core, &rep);
    int r;
    do {
      r = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
    } while (r == EINTR && !g_stop);
  }
  hw.set_torque(hw.ctx, (sparky_real)0.0);
  lx_link_close(&link);
  if (!g_quiet) {
    /* Summed wide: each count may be near 2^32 (they saturate there). */
    unsigned long long rejected = 0;
    for (int r = 0; r < FW_REJ_COUNT; ++r) {
      rejected += core.rejects[r];
    }
    (void)fprintf(stderr,
                  "sparky-fw: stopped after %llu ticks (%llu late, %llu frames in, %llu out, %llu "
                  "rejected, %llu reopen(s))\n",
                  (unsigned long long)core.ticks, (unsigned long long)late_ticks,
                  (unsigned long long)link.rx_frames, (unsigned long long)link.tx_frames, rejected,
                  (unsigned long long)link.reopen_count);
  }
  return 0;
}
