/*
 * main.c - sparky-fw: the motor-controller core on a SocketCAN interface.
 *
 *   sparky-fw --iface vcan0 --node 1 [--rate 1000] [--telemetry-hz 100]
 *             [--heartbeat-hz 10] [--watchdog-s 0.1] [--timeout-action zero|ramp]
 *             [--stop-ramp NMPS] [--reply-on-command] [--param-file PATH] [--duration S]
 *             [--tick clock|sync] [--sync-timeout-ms MS] [--sensor-max-age-ticks N]
 *             [--quiet]
 *
 * With --param-file the saved parameters (lx_store.h, fw_store.h) are loaded
 * over the compiled-in defaults; options given on the command line win over
 * saved values (a saved boot_node_id is the node id unless --node is given).
 * Ticks at --rate Hz on CLOCK_MONOTONIC (clock_nanosleep, absolute deadlines;
 * a tick more than one period late is counted and the schedule restarts
 * from now instead of bursting).  With --tick sync it runs one tick per Sync
 * frame of a simulated bench instead, on the sync clock of lx_sync.h (the
 * clock until the first Sync and after a loss).  Messages go to stderr, one line per state
 * change of the link.  SIGINT / SIGTERM: torque 0, close, exit 0.
 * Exit status: 0 clean stop, 1 runtime failure (no CAN in the kernel),
 * 2 usage error.
 */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fw_core.h"
#include "lx_args.h"
#include "lx_link.h"
#include "lx_store.h"
#include "lx_sync.h"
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

/* The settings: defaults, then the saved ones (params, cfg on entry), then
 * the options given.  0, or -1 with the reason said. */
static int apply_options(const lx_args *a, fw_config *cfg) {
  const unsigned char *seen = a->seen;
  if (a->node >= 0) {
    cfg->node_id = (uint8_t)a->node;
  } else if (cfg->boot_node_id != 0u) {
    cfg->node_id = cfg->boot_node_id;
  } else {
    (void)fprintf(stderr, "sparky-fw: no --node, and %s has no saved boot_node_id\n",
                  a->param_file);
    return -1;
  }
  if (seen[LX_OPT_WATCHDOG]) {
    cfg->watchdog_s = (sparky_real)a->watchdog_s;
  }
  if (seen[LX_OPT_TIMEOUT_ACTION]) {
    cfg->timeout_action = a->ramp ? FW_TIMEOUT_RAMP : FW_TIMEOUT_ZERO;
  }
  if (seen[LX_OPT_STOP_RAMP]) {
    cfg->stop_ramp_Nmps = (sparky_real)a->stop_ramp;
  }
  if (seen[LX_OPT_SENSOR_AGE]) {
    cfg->sensor_max_age_ticks = (uint16_t)a->sensor_age;
  }
  if (seen[LX_OPT_REPLY]) {
    cfg->reply_on_command = 1u;
  }
  if (a->have_tlm) {
    cfg->telemetry_hz = (sparky_real)a->telemetry_hz;
  }
  if (a->have_hb) {
    cfg->heartbeat_hz = (sparky_real)a->heartbeat_hz;
  }
  if (fw_config_check(cfg) != 0) {
    (void)fprintf(
        stderr,
        "sparky-fw: rates must not exceed --rate (telemetry %g Hz, heartbeat %g Hz, rate %g Hz)\n",
        (double)cfg->telemetry_hz, (double)cfg->heartbeat_hz, (double)a->rate);
    return -1;
  }
  return 0;
}

static const char *store_said(uint8_t status) {
  switch (status) {
  case FW_STORE_OK: return "saved parameters loaded";
  case FW_STORE_DEFAULTS: return "no saved parameters yet: compiled-in defaults";
  case FW_STORE_BAD_COPIES: return "no valid saved copy (CRC or values): compiled-in defaults";
  default: return "cannot read the saved parameters: compiled-in defaults";
  }
}

/* --param-file: open (or create) it and load the newest valid copy over
 * *params, *cfg.  Returns the store's table, NULL without --param-file;
 * exits 1 when the file cannot be used. */
static const fw_flash *load_saved(const lx_args *a, lx_store *st, fw_flash *t,
                                  sparky_params *params, fw_config *cfg, fw_store_info *info) {
  (void)fw_store_load(NULL, params, cfg, info);
  if (a->param_file == NULL) {
    return NULL;
  }
  char msg[4200];
  if (lx_store_open(st, a->param_file, t, msg, sizeof msg) != 0) {
    (void)fprintf(stderr, "sparky-fw: --param-file: %s\n", msg);
    exit(1);
  }
  (void)fw_store_load(t, params, cfg, info);
  char line[4400];
  (void)snprintf(line, sizeof line, "%s: %s (copy %u)", a->param_file, store_said(info->status),
                 (unsigned)info->seq);
  log_line(NULL, line);
  return t;
}

static int install_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  if (sigaction(SIGINT, &sa, NULL) != 0 || sigaction(SIGTERM, &sa, NULL) != 0) {
    (void)perror("sparky-fw: sigaction");
    return -1;
  }
  return 0;
}

/* First attempt to open the interface; -1 when the kernel has no CAN. */
static int open_link(lx_link *link, const char *iface, uint8_t node) {
  lx_link_init(link, iface, node, &lx_socketcan_ops);
  lx_link_service(link, lx_now_us()); /* first attempt, silent: reported below */
  if (link->fd < 0 && (link->last_err == EAFNOSUPPORT || link->last_err == EPROTONOSUPPORT)) {
    (void)fprintf(stderr, "sparky-fw: %s: cannot create a CAN socket: %s\n", iface,
                  lx_error_hint(link->last_err));
    return -1;
  }
  link->log = log_line;
  char msg[512];
  if (link->fd < 0) {
    (void)snprintf(msg, sizeof msg,
                   "%s: cannot open: %s; retrying with back-off (ticking meanwhile)", iface,
                   lx_error_hint(link->last_err));
  } else {
    (void)snprintf(msg, sizeof msg, "%s: up", iface);
  }
  log_line(NULL, msg);
  return 0;
}

static void say_start(const fw_config *cfg, const char *iface, int tick_sync) {
  if (!g_quiet) {
    (void)fprintf(
        stderr,
        "sparky-fw: node %u on %s at %u Hz (ids 0x%03x-0x%03x; telemetry %g Hz, heartbeat %g Hz, "
        "watchdog %g s, timeout action %s%s)\n",
        (unsigned)cfg->node_id, iface, (unsigned)cfg->tick_hz, (unsigned)cfg->node_id << 5,
        ((unsigned)cfg->node_id << 5) | 0x1Fu, (double)cfg->telemetry_hz, (double)cfg->heartbeat_hz,
        (double)cfg->watchdog_s, cfg->timeout_action == FW_TIMEOUT_RAMP ? "ramp" : "zero",
        tick_sync ? "; tick source: Sync frames (--tick sync)" : "");
  }
}

/* A tick more than a period late: the periods that passed without a tick
 * (at least one) join the report; the schedule restarts from now. */
static void count_late(fw_tick_report *rep, struct timespec *next, const struct timespec *now,
                       long period_ns) {
  double behind_ns =
      (double)(now->tv_sec - next->tv_sec) * 1e9 + (double)(now->tv_nsec - next->tv_nsec);
  double skipped = behind_ns / (double)period_ns;
  uint64_t add = skipped >= 4e9 ? 4000000000u : (uint64_t)skipped;
  uint64_t total = (uint64_t)rep->missed_ticks + (add < 1u ? 1u : add);
  rep->missed_ticks = total > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)total;
  *next = *now;
}

/* Tick at the rate until a signal or the duration; the late ticks counted. */
static int run_ticks(fw_core *core, lx_link *link, const lx_args *a, uint64_t *late_ticks) {
  long period_ns = (long)(1e9 / (double)a->rate + 0.5);
  struct timespec next;
  if (clock_gettime(CLOCK_MONOTONIC, &next) != 0) {
    (void)fprintf(stderr, "sparky-fw: clock_gettime(CLOCK_MONOTONIC): %s\n", strerror(errno));
    return -1;
  }
  uint64_t start_us = lx_now_us();
  /* The whole tick (link service + core) and the periods skipped after a
   * stall reach the bus in TickStats / Counters (fw_core_port_report). */
  fw_tick_report rep = {0u, 0u};
  while (!g_stop) {
    uint32_t c0 = core->hw.cycles(core->hw.ctx);
    uint64_t now = lx_now_us();
    if (a->duration_s >= 0 && (double)(now - start_us) >= a->duration_s * 1e6) {
      break;
    }
    lx_link_service(link, now);
    fw_core_tick(core);
    uint32_t whole = core->hw.cycles(core->hw.ctx) - c0;
    rep.tick_cycles_max = whole > rep.tick_cycles_max ? whole : rep.tick_cycles_max;
    add_ns(&next, period_ns);
    struct timespec t;
    if (clock_gettime(CLOCK_MONOTONIC, &t) != 0) {
      t = next; /* cannot fail once it worked above (EINVAL/EFAULT only): count as on time */
    }
    struct timespec late = next;
    add_ns(&late, period_ns);
    int is_late = ts_before(&late, &t);
    if (is_late) {
      (*late_ticks)++;
      count_late(&rep, &next, &t, period_ns);
    }
    fw_core_port_report(core, &rep);
    if (!is_late) {
      int r;
      do {
        r = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
      } while (r == EINTR && !g_stop);
    }
  }
  return 0;
}

/* Wait until a frame is readable on fd or CLOCK_MONOTONIC reaches until_us
 * (a signal ends the wait early); fd < 0 (the link is down): sleep. */
static void wait_frames(int fd, uint64_t until_us) {
  uint64_t now = lx_now_us();
  if (now >= until_us) {
    return;
  }
  uint64_t d = until_us - now;
  struct timespec ts = {(time_t)(d / 1000000u), (long)(d % 1000000u) * 1000L};
  struct pollfd p = {fd, POLLIN, 0};
  (void)ppoll(&p, fd >= 0 ? 1u : 0u, &ts, NULL); /* a timeout, a frame or a signal: all fine */
}

/* One tick of the core on the sync layer, and the port's report. */
static void sync_tick(fw_core *core, lx_sync *s, fw_tick_report *rep) {
  uint32_t c0 = core->hw.cycles(core->hw.ctx);
  fw_core_tick(core);
  uint32_t whole = core->hw.cycles(core->hw.ctx) - c0;
  rep->tick_cycles_max = whole > rep->tick_cycles_max ? whole : rep->tick_cycles_max;
  rep->missed_ticks = s->missed > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)s->missed;
  fw_core_port_report(core, rep);
}

/* --tick sync (lx_sync.h): a tick per accepted Sync; on the clock at the
 * rate before the first and after a loss (no Sync for the timeout). */
static int run_sync_ticks(fw_core *core, lx_link *link, lx_sync *s, const lx_args *a) {
  const uint64_t period_us = s->period_us, timeout_us = (uint64_t)a->sync_timeout_ms * 1000u;
  const uint64_t start_us = lx_now_us();
  uint64_t next_us = start_us, last_sync_us = 0;
  int synced = 0;
  fw_tick_report rep = {0u, 0u};
  while (!g_stop) {
    uint64_t now = lx_now_us();
    if (a->duration_s >= 0 && (double)(now - start_us) >= a->duration_s * 1e6) {
      break;
    }
    lx_link_service(link, now);
    if (lx_sync_pump(s)) {
      if (!synced) {
        char msg[160];
        (void)snprintf(msg, sizeof msg, "Sync: ticking on Syncs from TickCount %lu",
                       (unsigned long)s->last_count);
        log_line(NULL, msg);
      }
      synced = 1;
      last_sync_us = now;
      sync_tick(core, s, &rep);
      continue;
    }
    if (synced && now - last_sync_us < timeout_us) {
      wait_frames(link->fd, last_sync_us + timeout_us);
      continue;
    }
    if (synced) {
      synced = 0;
      s->losses++;
      char msg[200];
      (void)snprintf(msg, sizeof msg,
                     "no Sync for %ld ms (loss %lu): ticking on the clock at %u Hz until the next",
                     a->sync_timeout_ms, (unsigned long)s->losses, (unsigned)a->rate);
      log_line(NULL, msg);
      next_us = now;
    }
    if (now >= next_us) {
      lx_sync_clock_tick(s);
      sync_tick(core, s, &rep);
      next_us = now - next_us > period_us ? now + period_us : next_us + period_us;
    } else {
      wait_frames(link->fd, next_us);
    }
  }
  return 0;
}

static void say_sync(const lx_sync *s) {
  if (!g_quiet) {
    (void)fprintf(stderr,
                  "sparky-fw: sync: %llu ticks on Syncs, %llu missed (TickCount gaps), %llu Syncs "
                  "refused, %llu losses (no Sync for the timeout), %llu frames dropped (queue "
                  "full)\n",
                  (unsigned long long)s->syncs, (unsigned long long)s->missed,
                  (unsigned long long)s->refused, (unsigned long long)s->losses,
                  (unsigned long long)s->dropped);
  }
}

static void say_summary(const fw_core *core, const lx_link *link, uint64_t late_ticks) {
  if (g_quiet) {
    return;
  }
  /* Summed wide: each count may be near 2^32 (they saturate there). */
  unsigned long long rejected = 0;
  for (int r = 0; r < FW_REJ_COUNT; ++r) {
    rejected += core->rejects[r];
  }
  (void)fprintf(stderr,
                "sparky-fw: stopped after %llu ticks (%llu late, %llu frames in, %llu out, %llu "
                "rejected, %llu reopen(s))\n",
                (unsigned long long)core->ticks, (unsigned long long)late_ticks,
                (unsigned long long)link->rx_frames, (unsigned long long)link->tx_frames, rejected,
                (unsigned long long)link->reopen_count);
}

int main(int argc, char **argv) {
  static lx_args a;
  int pr = lx_parse_args(argc, argv, &a);
  if (pr == 1) {
    if (a.version) {
      (void)printf("sparky-fw %d.%d.%d (protocol %d.%d, build %06x)\n", FW_VERSION_MAJOR,
                   FW_VERSION_MINOR, FW_VERSION_PATCH, FW_PROTOCOL_MAJOR, FW_PROTOCOL_MINOR,
                   (unsigned)(FW_BUILD_ID & 0xFFFFFF));
    }
    return 0;
  }
  g_quiet = a.quiet;
  fw_config cfg = fw_config_default(1u, (uint32_t)a.rate);
  sparky_params params = SPARKY_PARAMS_DEFAULT_INIT;
  static lx_store store;
  fw_flash table;
  fw_store_info info;
  const fw_flash *st = pr == 0 ? load_saved(&a, &store, &table, &params, &cfg, &info) : NULL;
  if (pr != 0 || apply_options(&a, &cfg) != 0) {
    (void)fprintf(stderr, "sparky-fw: try 'sparky-fw --help'\n");
    return 2;
  }
  static lx_link link;
  if (install_signals() != 0 || open_link(&link, a.iface, cfg.node_id) != 0) {
    return 1;
  }
  static fw_core core;
  static lx_sync sync;
  fw_hw hw = lx_link_hw(&link);
  lx_sync_init(&sync, &hw, cfg.tick_hz);
  sync.log = log_line;
  fw_hw core_hw = a.tick_sync ? lx_sync_hw(&sync) : hw;
  fw_identity ident = {(uint32_t)(FW_BUILD_ID & 0xFFFFFF)};
  if (fw_core_init(&core, &core_hw, &cfg, &params, &ident) != 0) {
    (void)fprintf(stderr, "sparky-fw: internal error: core init failed\n");
    return 1;
  }
  fw_core_attach_store(&core, st, &info);
  say_start(&cfg, a.iface, a.tick_sync);
  uint64_t late_ticks = 0;
  int rc;
  if (a.tick_sync) {
    rc = run_sync_ticks(&core, &link, &sync, &a) == 0 ? 0 : 1;
    say_sync(&sync);
  } else {
    rc = run_ticks(&core, &link, &a, &late_ticks) == 0 ? 0 : 1;
  }
  hw.set_torque(hw.ctx, (sparky_real)0.0);
  lx_link_close(&link);
  lx_store_close(&store);
  say_summary(&core, &link, late_ticks);
  return rc;
}
