/*
 * selftest.c - the self-test image, run on qemu-system-arm -M netduinoplus2
 * (an STM32F405) with semihosting.
 *
 *   no argument:  start-up checks (FPU on, .data copied, .bss zeroed, clock
 *                 fallback), the library's reference vectors against the
 *                 host's single-precision results (refvec_expected.c), the
 *                 TIM2 tick, the bounded bxCAN waits, the motor hook, the DWT;
 *                 what qemu cannot show (the PLL path, TIM2's period, the DWT
 *                 counter) is printed as "check NOT TESTED" and counted apart;
 *                 prints "vec ..." lines, one "check ..." line per check and
 *                 "selftest: PASS" or "selftest: FAIL"; exit status 0 only on
 *                 PASS.
 *   arg=count:    (run under -icount shift=10) instruction counts per call of
 *                 each hot-path function over varied inputs, from the SysTick
 *                 counter, which qemu then advances by a fixed amount per
 *                 instruction executed; prints "icount ..." lines.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bxcan.h"
#include "clock.h"
#include "cycles.h"
#include "fw_core.h"
#include "hal.h"
#include "icount.h"
#include "motor.h"
#include "port.h"
#include "refvec.h"
#include "refvec_expected.h"
#include "regs.h"
#include "selftest_core.h"
#include "semihost.h"
#include "sparky_params_default.h"
#include "tick.h"

extern void initialise_monitor_handles(void);

static unsigned checks_passed;
static unsigned checks_failed;
static unsigned checks_untested;

/* A property this emulator cannot show (qemu 7.2's netduinoplus2 has no RCC
 * PLL, no DWT, no faithful TIM2 period): printed, counted apart, never a pass.
 * On silicon the same code path runs the real check instead. */
static void untested(const char *what, const char *why) {
  printf("check NOT TESTED: %s: %s\n", what, why);
  checks_untested++;
}

static void check(int ok, const char *what, const char *detail) {
  printf("check %s: %s%s%s\n", ok ? "ok" : "FAILED", what, detail[0] ? ": " : "", detail);
  if (ok) {
    checks_passed++;
  } else {
    checks_failed++;
  }
}

/* ---- start-up ------------------------------------------------------------ */
static volatile uint32_t data_word = 0x5EEDF00Du; /* in .data: copied at reset */
static volatile uint32_t bss_words[4];            /* in .bss: zeroed at reset */

static void check_startup(void) {
  char buf[96];
  uint32_t cpacr = SCB_CPACR;
  snprintf(buf, sizeof buf, "CPACR = 0x%08lx", (unsigned long)cpacr);
  check(((cpacr >> 20) & 0xFu) == 0xFu, "FPU enabled before main (CP10, CP11 full access)", buf);
  volatile float x = 1.5f;
  volatile float y = x * x + 0.25f;
  check(y == 2.5f, "single-precision arithmetic", "1.5 * 1.5 + 0.25 == 2.5");
  snprintf(buf, sizeof buf, "0x%08lx", (unsigned long)data_word);
  check(data_word == 0x5EEDF00Du, ".data copied from flash", buf);
  check((bss_words[0] | bss_words[1] | bss_words[2] | bss_words[3]) == 0u, ".bss zeroed", "");
  uint32_t fpscr;
  __asm volatile("vmrs %0, fpscr" : "=r"(fpscr));
  snprintf(buf, sizeof buf, "FPSCR = 0x%08lx", (unsigned long)fpscr);
  /* FZ (bit 24), DN (25), RMode (23:22) must be 0 for IEEE results. */
  check((fpscr & 0x03C00000u) == 0u, "FPU in IEEE mode (no flush-to-zero, round to nearest)", buf);
  const clock_info *ci = clock_get();
  snprintf(buf, sizeof buf, "SYSCLK %lu Hz from %s (fault: %s), APB1 %lu Hz",
           (unsigned long)ci->sysclk_hz, ci->source == CLOCK_PLL_HSE ? "PLL/HSE" : "HSI",
           clock_fault_name(ci->fault), (unsigned long)ci->pclk1_hz);
  /* qemu models no RCC: the bounded waits must have fallen back to HSI.
   * That fallback is what is checked here; the PLL path is not. */
  if (ci->source == CLOCK_PLL_HSE) {
    check(ci->fault == CLOCK_FAULT_NONE && ci->sysclk_hz == 168000000u,
          "clock set-up: PLL/HSE locked at 168 MHz", buf);
  } else {
    check(ci->fault != CLOCK_FAULT_NONE && ci->sysclk_hz == 16000000u,
          "clock set-up returned after its bounded waits, fallback to HSI 16 MHz with a fault code",
          buf);
    untested("clock set-up: HSE start, PLL lock and switch to 168 MHz",
             "qemu's netduinoplus2 models no RCC oscillators or PLL (needs the board)");
  }
}

/* ---- reference vectors --------------------------------------------------- */
typedef struct compare {
  unsigned n;
  unsigned mismatches;
  uint32_t max_ulp;
} compare;

static uint32_t ulp_distance(uint32_t a, uint32_t b) {
  /* Map the sign-magnitude bit patterns to a monotonic integer line. */
  int64_t ia = (a & 0x80000000u) ? -(int64_t)(a & 0x7FFFFFFFu) : (int64_t)a;
  int64_t ib = (b & 0x80000000u) ? -(int64_t)(b & 0x7FFFFFFFu) : (int64_t)b;
  int64_t d = ia > ib ? ia - ib : ib - ia;
  return d > 0xFFFFFFFF ? 0xFFFFFFFFu : (uint32_t)d;
}

static float as_float(uint32_t u) {
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}

static void compare_emit(void *ctx, const char *group, unsigned index, const char *field,
                         uint32_t bits, int is_float) {
  compare *c = ctx;
  uint32_t want = c->n < refvec_expected_count ? refvec_expected[c->n] : ~bits;
  uint32_t d = bits == want ? 0u : is_float ? ulp_distance(bits, want) : 0xFFFFFFFFu;
  if (is_float) {
    printf("vec %s %u %s 0x%08lx %.9g\n", group, index, field, (unsigned long)bits,
           (double)as_float(bits));
  } else {
    printf("vec %s %u %s 0x%08lx\n", group, index, field, (unsigned long)bits);
  }
  if (d > REFVEC_ULP_TOLERANCE) {
    printf("MISMATCH %s %u %s: mcu 0x%08lx host 0x%08lx (%lu ulp)\n", group, index, field,
           (unsigned long)bits, (unsigned long)want, (unsigned long)d);
    c->mismatches++;
  }
  if (d > c->max_ulp && d != 0xFFFFFFFFu) {
    c->max_ulp = d;
  }
  c->n++;
}

static void check_refvec(void) {
  compare c = {0u, 0u, 0u};
  unsigned n = refvec_run(&refvec_params, compare_emit, &c);
  char buf[160];
  snprintf(buf, sizeof buf, "%u values (host expected %u), %u outside %u ulp, max %lu ulp", n,
           refvec_expected_count, c.mismatches, (unsigned)REFVEC_ULP_TOLERANCE,
           (unsigned long)c.max_ulp);
  check(n == refvec_expected_count && c.mismatches == 0u,
        "library reference vectors identical to the host's single-precision build", buf);
}

/* ---- peripherals --------------------------------------------------------- */
static void check_tick(void) {
  char buf[192];
  check(tick_start(7u) == TICK_ERR_RATE && tick_start(20000u) == TICK_ERR_RATE &&
            tick_start(3000u) == TICK_ERR_RATE,
        "tick rejects rates outside 100..10000 Hz or not dividing 1 MHz", "7, 20000, 3000 Hz");
  /* Bounded busy wait (no WFI: if the timer never fired, WFI would hang),
   * timed by SysTick on the processor clock: qemu runs it at 168 MHz of
   * virtual time whatever the RCC says; give up after 100 wraps (~10 s).
   * qemu 7.2's TIM2 model does not honour the prescaler and period the
   * way the silicon does (its period here comes out at 0.1-0.6 s of host
   * time, varying with load), so only the arrival of interrupts is checked;
   * the period is printed for information. */
  SYST_RVR = SYST_MAX;
  SYST_CVR = 0u;
  SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_CLKSOURCE;
  tick_status st = tick_start(TICK_RATE_DEFAULT_HZ);
  uint32_t wraps = 0u, first = 0u, first_wraps = 0u, first_cvr = 0u;
  while (tick_count() < 3u && wraps < 100u) {
    if ((SYST_CSR & (1u << 16)) != 0u) { /* COUNTFLAG: wrapped since the last read */
      wraps++;
    }
    if (first == 0u && tick_count() >= 1u) {
      first = 1u;
      first_wraps = wraps;
      first_cvr = SYST_CVR;
    }
  }
  uint32_t last_cvr = SYST_CVR;
  uint32_t n = tick_count();
  tick_stop();
  SYST_CSR = 0u;
  /* SysTick counts down: elapsed = wraps * 2^24 + (first_cvr - last_cvr). */
  double span = (double)(wraps - first_wraps) * 16777216.0 + (double)first_cvr - (double)last_cvr;
  double period_ms = n > 1u ? span / (double)(n - 1u) / 168000.0 : 0.0;
  snprintf(buf, sizeof buf,
           "status %d, %lu interrupts; period %.3f ms of SysTick time (informational: qemu's "
           "TIM2 model does not keep the programmed period)",
           (int)st, (unsigned long)n, period_ms);
  check(st == TICK_OK && n >= 3u, "TIM2 update interrupts arrive (tick started at 1 kHz)", buf);
  untested("TIM2 period of 1 ms (prescaler and auto-reload as programmed)",
           "qemu 7.2's TIM2 model does not keep the programmed period (needs the board)");
  check(tick_start(10000u) == TICK_OK, "tick accepts 10 kHz", "");
  tick_stop();
}

static bxcan dev; /* with its rings, too large for the stack */

static void check_can(void) {
  /* qemu's netduinoplus2 has no bxCAN model (reads 0, writes ignored):
   * the driver must give up after its bounded wait, not hang. */
  bxcan_attach(&dev, (bxcan_regs *)(uintptr_t)CAN1_BASE);
  dev.wait_limit = 1000u;
  RCC_APB1ENR |= RCC_APB1ENR_CAN1EN;
  bxcan_config cfg = {clock_get()->pclk1_hz, 1000000u, BXCAN_RECOVERY_AUTO, 0u, 1u, 0u};
  bxcan_status st = bxcan_init(&dev, &cfg);
  char buf[128];
  snprintf(buf, sizeof buf, "bxcan_init: %s, %lu timeout(s)", bxcan_status_name(st),
           (unsigned long)dev.stats.timeouts);
  if (st == BXCAN_OK) {
    /* Real silicon: loopback mode, a frame must come back. */
    (void)bxcan_filter(&dev, 0u, 0u, 0u, 0u);
    st = bxcan_start(&dev);
    bxcan_frame f = {0x123u, 0u, 0u, 2u, {0xAB, 0xCD, 0, 0, 0, 0, 0, 0}};
    bxcan_frame g;
    bxcan_status s2 = st == BXCAN_OK ? bxcan_send(&dev, &f, NULL) : st;
    uint32_t spins = 0u;
    while (s2 == BXCAN_OK && bxcan_receive(&dev, &g) != BXCAN_OK && spins < 1000000u) {
      spins++;
    }
    check(s2 == BXCAN_OK && spins < 1000000u && g.id == 0x123u && g.data[1] == 0xCDu,
          "bxCAN loopback frame", buf);
  } else {
    check(st == BXCAN_ERR_TIMEOUT && dev.stats.timeouts == 1u,
          "bxCAN init without the peripheral ends in a bounded timeout", buf);
  }
}

/* The flash image's hardware layer on the emulated MCU: with no bxCAN it
 * must report bus-off, refuse to send, deliver nothing, and the core on top
 * of it must fault with zero torque. */
static stm32_hal hal;
static fw_core hal_core;

static void check_hal(void) {
  fw_hw hw;
  char buf[160];
  bxcan_status st = stm32_hal_init(&hal, 1u, (bxcan_regs *)(uintptr_t)CAN1_BASE, &hw);
  fw_bus_status bus;
  hw.bus_status(hw.ctx, &bus);
  fw_frame f = {0x23u, 8u, 0u, {0}};
  int sent = hw.send(hw.ctx, &f);
  int got = hw.receive(hw.ctx, &f);
  snprintf(buf, sizeof buf, "CAN %s, bus_off %u, send -> %d, receive -> %d", bxcan_status_name(st),
           (unsigned)bus.bus_off, sent, got);
  if (st == BXCAN_OK) {
    check(bus.bus_off == 0u, "HAL on a working bxCAN reports the bus on", buf);
  } else {
    check(bus.bus_off == 1u && sent != 0 && got == 0,
          "HAL without a working bxCAN reports bus-off, refuses to send, receives nothing", buf);
  }
  (void)tick_start(TICK_RATE_DEFAULT_HZ);
  uint64_t t0 = hw.now_us(hw.ctx);
  hal.time_last_us = 0xFFFFFFFFu; /* as if the 32-bit microsecond count were about to wrap */
  uint64_t t1 = hw.now_us(hw.ctx);
  snprintf(buf, sizeof buf, "%llu us, then %llu us after a simulated 32-bit wrap",
           (unsigned long long)t0, (unsigned long long)t1);
  check(t1 >= ((uint64_t)1 << 32) && t1 > t0, "HAL clock is 64-bit and monotonic across the wrap",
        buf);
  hw.set_torque(hw.ctx, 3.0f);
  check(motor_output_last() == 3.0f, "HAL set_torque reaches the motor hook", "");

  fw_config cfg = fw_config_default(1u, TICK_RATE_DEFAULT_HZ);
  const sparky_params params = SPARKY_PARAMS_DEFAULT_INIT;
  const fw_identity ident = {0u};
  int rc = fw_core_init(&hal_core, &hw, &cfg, &params, &ident);
  for (int i = 0; i < 5 && rc == 0; ++i) {
    fw_core_tick(&hal_core);
  }
  tick_stop();
  snprintf(buf, sizeof buf, "init %d, state %d, faults 0x%02x, torque %g", rc, (int)hal_core.state,
           (unsigned)hal_core.fault_bits, (double)motor_output_last());
  if (st == BXCAN_OK) {
    check(rc == 0 && hal_core.state == FW_STATE_IDLE, "core on the HAL reaches IDLE", buf);
  } else {
    check(rc == 0 && hal_core.state == FW_STATE_FAULT &&
              (hal_core.fault_bits & (1u << (FW_FAULT_BUS_OFF - 1))) != 0u &&
              motor_output_last() == 0.0f,
          "core on the HAL without CAN faults (bus-off) with zero torque", buf);
  }
  motor_output_safe();
}

static void check_motor(void) {
  uint32_t before = motor_output_rejected();
  motor_output_set(2.5f);
  int ok1 = motor_output_last() == 2.5f;
  motor_output_set(as_float(0x7FC00000u));
  int ok2 = motor_output_last() == 0.0f && motor_output_rejected() == before + 1u;
  motor_output_set(as_float(0xFF800000u));
  int ok3 = motor_output_last() == 0.0f && motor_output_rejected() == before + 2u;
  check(ok1 && ok2 && ok3, "motor hook passes finite torque, replaces NaN/inf by 0 and counts it",
        "");
  motor_output_safe();
}

static void check_cycles(void) {
  cycles_init();
  /* DWT_CTRL.NUMCOMP (bits 31:28) is 4 on a Cortex-M4 with a DWT; qemu's
   * unassigned PPB reads give 0 for the whole register. */
  uint32_t ctrl = DWT_CTRL;
  uint32_t a = cycles_now();
  volatile uint32_t sink = 0u;
  for (uint32_t i = 0; i < 100u; ++i) {
    sink = sink + i;
  }
  cycles_tick_done(a);
  char buf[128];
  snprintf(buf, sizeof buf,
           "DWT_CTRL 0x%08lx, CYCCNT delta %lu over a 100-iteration loop, %lu tick(s) recorded",
           (unsigned long)ctrl, (unsigned long)cycles_get()->last,
           (unsigned long)cycles_get()->ticks);
  if ((ctrl >> 28) != 0u) {
    /* A DWT is present: the loop takes at least 100 cycles, and the
     * statistics must hold that delta. */
    check(cycles_get()->ticks == 1u && cycles_get()->last >= 100u &&
              cycles_get()->worst == cycles_get()->last,
          "DWT cycle counter measures a tick", buf);
  } else {
    printf("info: %s\n", buf);
    untested("DWT cycle counter measures a tick",
             "qemu models no DWT (DWT_CTRL and CYCCNT read 0); the flash image's smoke run only "
             "shows the reads do not fault");
  }
}

/* ---- entry --------------------------------------------------------------- */
static int run_checks(void) {
  printf("selftest: sparky %s on STM32F405 (Cortex-M4F, hard float)\n", SPARKY_VERSION_STRING);
  check_startup();
  check_refvec();
  selftest_core(check);
  check_tick();
  check_can();
  check_hal();
  check_motor();
  check_cycles();
  printf("%u not tested under this emulator (listed as NOT TESTED above; not counted as passes)\n",
         checks_untested);
  printf("%u passed, %u failed\n", checks_passed, checks_failed);
  printf("selftest: %s\n", checks_failed == 0u && checks_passed > 0u ? "PASS" : "FAIL");
  return checks_failed == 0u && checks_passed > 0u ? 0 : 1;
}

int main(void) {
  initialise_monitor_handles();
  char cmd[64];
  (void)semihost_cmdline(cmd, sizeof cmd);
  if (strstr(cmd, "count") != NULL) {
    return icount_run(&refvec_params);
  }
  return run_checks();
}

void port_main_returned(int status) { exit(status); }

void port_fatal(uint32_t exception, uint32_t cfsr, uint32_t hfsr, uint32_t bfar) {
  printf("selftest: FAULT exception %lu CFSR 0x%08lx HFSR 0x%08lx BFAR 0x%08lx\n",
         (unsigned long)exception, (unsigned long)cfsr, (unsigned long)hfsr, (unsigned long)bfar);
  printf("selftest: FAIL\n");
  exit(3);
}
