/*
 * selftest_core.c - the firmware core's scripted run (corevec.c) on the
 * emulated MCU, compared value by value with the host's run
 * (corevec_expected[]): sent frames must be bit-identical, torques within
 * REFVEC_ULP_TOLERANCE ulps (0).  Under -icount: instructions per
 * fw_core_tick() over the whole script.
 */
#include "selftest_core.h"

#include <stdio.h>
#include <string.h>

#include "corevec.h"
#include "fw_core.h"
#include "icount.h"
#include "refvec_expected.h"

typedef struct cmp {
  unsigned n, mismatches;
  unsigned printed;
} cmp;

static void core_emit(void *ctx, const char *group, unsigned index, const char *field,
                      uint32_t bits, int is_float) {
  cmp *c = ctx;
  uint32_t want = c->n < corevec_expected_count ? corevec_expected[c->n] : ~bits;
  (void)is_float; /* torques too must match exactly: REFVEC_ULP_TOLERANCE is 0 */
  printf("vec %s %u %s 0x%08lx\n", group, index, field, (unsigned long)bits);
  if (bits != want) {
    if (c->printed < 20u) {
      printf("MISMATCH %s %u %s: mcu 0x%08lx host 0x%08lx\n", group, index, field,
             (unsigned long)bits, (unsigned long)want);
      c->printed++;
    }
    c->mismatches++;
  }
  c->n++;
}

void selftest_core(selftest_check_fn check) {
  cmp c = {0u, 0u, 0u};
  unsigned n = corevec_run(core_emit, &c, NULL, NULL);
  char buf[128];
  snprintf(buf, sizeof buf, "%u ticks, %u values (host expected %u), %u differ", COREVEC_TICKS, n,
           corevec_expected_count, c.mismatches);
  check(n == corevec_expected_count && c.mismatches == 0u && n > COREVEC_TICKS,
        "firmware core's tick over the scripted frames identical to the host's", buf);
}

typedef struct tick_meas {
  fw_core *core;
  uint32_t count[COREVEC_TICKS];
  uint32_t rx[COREVEC_TICKS];  /* frames taken in the tick (handled + drained as overrun) */
  uint32_t tx[COREVEC_TICKS];  /* frames sent in the tick */
  uint32_t ev[COREVEC_TICKS];  /* setpoint evaluations in the tick */
  uint32_t lin[COREVEC_TICKS]; /* those that linearised (a new configuration or model) */
  uint8_t push[COREVEC_TICKS]; /* the push supervisor ran (ctrl_scenario push, closed loop) */
} tick_meas;

static void tick_body(void *ctx) { fw_core_tick(((tick_meas *)ctx)->core); }

static uint32_t taken(const fw_core *core) {
  return core->frames_handled + core->rejects[FW_REJ_OVERRUN];
}

static void measuring_tick(void *ctx, fw_core *core, unsigned tick) {
  tick_meas *m = ctx;
  m->core = core;
  uint32_t before = taken(core);
  uint32_t ev = core->evaluations, lin = core->linearizations;
  m->count[tick] = icount_instructions(tick_body, m);
  m->push[tick] = (uint8_t)(core->cfg.ctrl_scenario == FW_SCENARIO_PUSH &&
                            core->state == FW_STATE_ACTIVE && core->cmd.mode == FW_MODE_VELOCITY);
  m->ev[tick] = core->evaluations - ev;
  m->lin[tick] = core->linearizations - lin;
  m->rx[tick] = taken(core) - before;
  m->tx[tick] = core->tx_this_tick;
}

/* Ticks by what they had to do: nothing but the control work; periodic
 * frames out (telemetry, heartbeat group, fault events) and nothing in;
 * frames received (up to FW_RX_HANDLE_MAX); a burst beyond it; and the
 * first tick, once after reset (parameter check, first evaluation, Version
 * and the first heartbeat group), apart from the periodic sending. */
#define CLASS_COUNT 6u
static const char *const class_name[CLASS_COUNT] = {"quiet", "sending-only", "receiving",
                                                    "burst", "boot",         "push"};

/* The push scenario's ticks (the supervisor every tick, whatever the
 * frames) are a class of their own: docs/mcu-costs.md gives its rate
 * beside the others'. */
static unsigned tick_class(const tick_meas *m, unsigned t) {
  if (t == 0u) {
    return 4u;
  }
  if (m->push[t]) {
    return 5u;
  }
  return m->rx[t] > FW_RX_HANDLE_MAX ? 3u : m->rx[t] > 0u ? 2u : m->tx[t] > 0u ? 1u : 0u;
}

static void print_classes(const tick_meas *m) {
  uint32_t lo[CLASS_COUNT], hi[CLASS_COUNT];
  unsigned n[CLASS_COUNT];
  for (unsigned k = 0; k < CLASS_COUNT; ++k) {
    lo[k] = UINT32_MAX;
    hi[k] = 0u;
    n[k] = 0u;
  }
  for (unsigned t = 0; t < COREVEC_TICKS; ++t) {
    unsigned k = tick_class(m, t);
    n[k]++;
    lo[k] = m->count[t] < lo[k] ? m->count[t] : lo[k];
    hi[k] = m->count[t] > hi[k] ? m->count[t] : hi[k];
  }
  for (unsigned k = 0; k < CLASS_COUNT; ++k) {
    if (n[k] > 0u) {
      printf("icount-core-class %s %u ticks %lu..%lu instructions\n", class_name[k], n[k],
             (unsigned long)lo[k], (unsigned long)hi[k]);
    }
  }
}

static void null_emit(void *ctx, const char *group, unsigned index, const char *field,
                      uint32_t bits, int is_float) {
  (void)ctx, (void)group, (void)index, (void)field, (void)bits, (void)is_float;
}

static tick_meas meas;

int selftest_core_icount(void) {
  (void)corevec_run(null_emit, NULL, measuring_tick, &meas);
  uint32_t lo = UINT32_MAX, hi = 0u;
  unsigned hi_tick = 0u;
  uint64_t sum = 0u;
  for (unsigned t = 0; t < COREVEC_TICKS; ++t) {
    uint32_t n = meas.count[t];
    /* the class and the frames taken and sent too: the report's cycle model
     * (cyclemodel.py) brackets each tick from the instruction trace, groups
     * them by class and builds the sustained load from them */
    printf("icount fw_core_tick tick-%u %lu %s rx=%lu tx=%lu ev=%lu lin=%lu\n", t, (unsigned long)n,
           class_name[tick_class(&meas, t)], (unsigned long)meas.rx[t], (unsigned long)meas.tx[t],
           (unsigned long)meas.ev[t], (unsigned long)meas.lin[t]);
    sum += n;
    if (n < lo) {
      lo = n;
    }
    if (n > hi) {
      hi = n;
      hi_tick = t;
    }
  }
  printf("icount-summary fw_core_tick %lu %s %lu %lu %u\n", (unsigned long)hi,
         lo == hi ? "same" : "varies-with-frames", (unsigned long)lo, (unsigned long)hi,
         COREVEC_TICKS);
  printf("icount-core: min %lu, mean %lu, max %lu instructions (max at scripted tick %u)\n",
         (unsigned long)lo, (unsigned long)(sum / COREVEC_TICKS), (unsigned long)hi, hi_tick);
  print_classes(&meas);
  return 0; /* the core's work depends on the frames received; the budget is judged by the report */
}
