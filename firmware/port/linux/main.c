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
  (void)fprintf(f,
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
          "  --duration S           stop after S seconds (default: run until SIGINT/SIGTERM)\n"
          "  --quiet                no messages on stderr\n"
          "  --version              print the version and exit\n"
          "Protocol: data/sparky.dbc, docs/protocol.md.\n");
}

static int parse_num(const char *opt, const char *s, double lo, double hi, double *out) {
  char *end = NULL;
  errno = 0;
  double v = strtod(s, &end);
  if (s[0] == '\0' || end == NULL || *end != '\0' || errno != 0 || !(v >= lo && v <= hi)) {
    (void)fprintf(stderr, "sparky-fw: %s: '%s' is not a number in [%g, %g]\n", opt, s, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

typedef struct fw_args {
  const char *iface;
  double node, rate, telemetry_hz, heartbeat_hz, watchdog_s, stop_ramp, duration_s;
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

/* 1 if option o already appeared before argv[i]: a node started with two
 * different rates or ids is an operator's mistake, not "the last wins". */
static int given_before(char **argv, int i, const char *o) {
  for (int k = 1; k < i; ++k) {
    if (strcmp(argv[k], o) == 0) {
      (void)fprintf(stderr, "sparky-fw: option '%s' given twice\n", o);
      return 1;
    }
  }
  return 0;
}

static int parse_args(int argc, char **argv, fw_args *a) {
  memset(a, 0, sizeof *a);
  a->node = -1;
  a->rate = 1000;
  a->watchdog_s = 0.1;
  a->stop_ramp = 100;
  a->duration_s = -1;
  for (int i = 1; i < argc; ++i) {
    const char *o = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    int r = 0, used = 1;
    if (strncmp(o, "--", 2) == 0 && given_before(argv, i, o)) {
      return -1;
    }
    if (strcmp(o, "--help") == 0 || strcmp(o, "-h") == 0) {
      usage(stdout);
      exit(0);
    } else if (strcmp(o, "--version") == 0) {
      (void)printf("sparky-fw %d.%d.%d (protocol %d.%d, build %06x)\n", FW_VERSION_MAJOR, FW_VERSION_MINOR,
             FW_VERSION_PATCH, FW_PROTOCOL_MAJOR, FW_PROTOCOL_MINOR, (unsigned)(FW_BUILD_ID & 0xFFFFFF));
      exit(0);
    } else if (strcmp(o, "--reply-on-command") == 0) {
      a->reply = 1;
      used = 0;
    } else if (strcmp(o, "--quiet") == 0) {
      g_quiet = 1;
      used = 0;
    } else if (v == NULL) {
      (void)fprintf(stderr, "sparky-fw: %s: %s\n", o,
              strncmp(o, "--", 2) == 0 ? "missing value (or unknown option)" : "unexpected argument");
      return -1;
    } else if (strcmp(o, "--iface") == 0) {
      a->iface = v;
      if (!lx_iface_name_ok(v)) {
        /* the port retries a missing interface for ever: a name Linux cannot
         * give one must fail here */
        (void)fprintf(
            stderr,
            "sparky-fw: --iface: '%s' is not a network interface name (1 to 15 characters, "
            "no '/', ':' or spaces)\n",
            printable(v) ? v : "(with control characters)");
        r = -1;
      }
    } else if (strcmp(o, "--node") == 0) {
      r = parse_num(o, v, 1, 63, &a->node);
      if (r == 0 && a->node != (double)(int)a->node) {
        (void)fprintf(stderr, "sparky-fw: --node: '%s' is not a whole number\n", v);
        r = -1;
      }
    } else if (strcmp(o, "--rate") == 0) {
      r = parse_num(o, v, 1, 10000, &a->rate);
      if (r == 0 && a->rate != (double)(int)a->rate) {
        (void)fprintf(stderr, "sparky-fw: --rate: '%s' is not a whole number\n", v);
        r = -1;
      }
    } else if (strcmp(o, "--telemetry-hz") == 0) {
      r = parse_num(o, v, 0, 10000, &a->telemetry_hz);
      /* The core takes 0 (off) or 0.1 Hz and up: name that rule here, not
       * the "rates must not exceed --rate" of the check below. */
      if (r == 0 && a->telemetry_hz > 0 && a->telemetry_hz < 0.1) {
        (void)fprintf(stderr, "sparky-fw: %s: '%s' is neither 0 (off) nor in [0.1, 10000]\n", o, v);
        r = -1;
      }
      a->have_tlm = 1;
    } else if (strcmp(o, "--heartbeat-hz") == 0) {
      r = parse_num(o, v, 0.1, 10000, &a->heartbeat_hz);
      a->have_hb = 1;
    } else if (strcmp(o, "--watchdog-s") == 0) {
      r = parse_num(o, v, 0.001, 60, &a->watchdog_s);
    } else if (strcmp(o, "--stop-ramp") == 0) {
      r = parse_num(o, v, 0.001, 1e5, &a->stop_ramp);
    } else if (strcmp(o, "--duration") == 0) {
      r = parse_num(o, v, 0, 1e9, &a->duration_s);
    } else if (strcmp(o, "--timeout-action") == 0) {
      if (strcmp(v, "zero") == 0) {
        a->ramp = 0;
      } else if (strcmp(v, "ramp") == 0) {
        a->ramp = 1;
      } else {
        (void)fprintf(stderr, "sparky-fw: --timeout-action: '%s' is neither zero nor ramp\n", v);
        r = -1;
      }
    } else {
      (void)fprintf(stderr, "sparky-fw: unknown option '%s'\n", o);
      return -1;
    }
    if (r != 0) {
      return -1;
    }
    i += used;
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
    (void)fprintf(stderr, "sparky-fw: rates must not exceed --rate (telemetry %g Hz, heartbeat %g Hz, rate %g Hz)\n",
            (double)cfg.telemetry_hz, (double)cfg.heartbeat_hz, a.rate);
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

  long period_ns = (long)(1e9 / a.rate + 0.5);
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
