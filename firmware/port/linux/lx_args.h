/*
 * lx_args.h - sparky-fw's command line (firmware/port/linux/main.c).
 *
 * Options as sparky-dyn takes them: "--name VALUE" or "--name=VALUE", names
 * in full, each at most once; numbers decimal, --node and --rate digits
 * only.  Every refusal is said on stderr in one line.
 */
#ifndef SPARKY_LX_ARGS_H
#define SPARKY_LX_ARGS_H

#include <stdio.h>

enum {
  LX_OPT_HELP,
  LX_OPT_H,
  LX_OPT_VERSION,
  LX_OPT_REPLY,
  LX_OPT_QUIET, /* flags: no value */
  LX_OPT_IFACE,
  LX_OPT_NODE,
  LX_OPT_RATE,
  LX_OPT_TELEMETRY,
  LX_OPT_HEARTBEAT,
  LX_OPT_WATCHDOG,
  LX_OPT_STOP_RAMP,
  LX_OPT_DURATION,
  LX_OPT_TIMEOUT_ACTION,
  LX_OPT_PARAM_FILE,
  LX_OPT_TICK,
  LX_OPT_SYNC_TIMEOUT,
  LX_OPT_SENSOR_AGE,
  LX_OPT_COUNT
};

typedef struct lx_args {
  const char *iface;
  const char *param_file; /**< NULL: no saved parameters */
  long node;              /**< -1 when not given */
  long rate;
  double telemetry_hz, heartbeat_hz, watchdog_s, stop_ramp, duration_s;
  int ramp, reply, have_tlm, have_hb, quiet, version;
  int tick_sync;        /**< --tick sync: one tick per Sync (lx_sync.h); 0: the clock */
  long sync_timeout_ms; /**< --sync-timeout-ms: no Sync this long is a loss (default 1000) */
  long sensor_age;      /**< --sensor-max-age-ticks (fw_config.sensor_max_age_ticks) */
  unsigned char seen[LX_OPT_COUNT]; /**< each option given (1) or not (0) */
} lx_args;

/** Parse argv into *a: 0 to run, 1 when --help was printed or --version
 *  asked for (a->version), -1 on a usage error (said on stderr). */
int lx_parse_args(int argc, char **argv, lx_args *a);

/** The --help text. */
void lx_usage(FILE *f);

#endif
