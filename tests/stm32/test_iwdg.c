/*
 * test_iwdg.c - Check tests of the independent watchdog driver
 * (firmware/port/stm32f405/iwdg.c) against the register model
 * (iwdg_model.c): the settings for a timeout, the start sequence, the bound
 * on the wait, and the port's use of it: refreshed at each completed control
 * tick it never resets the part, at the slowest tick rate and the fastest
 * LSI; a tick that stalls resets it within the timeout.
 */
#include <check.h>
#include <stdlib.h>

#include "iwdg.h"
#include "iwdg_model.h"
#include "tick.h"

static iwdg_model model;
static iwdg dev;

static void setup(void) {
  iwdg_model_init(&model);
  iwdg_attach(&dev, &model.regs);
  dev.sync = iwdg_model_sync;
  dev.sync_ctx = &model;
  dev.wait_limit = 50u;
}

/* The port's start: its timeout at the typical LSI. */
static void start_port(void) {
  uint8_t pr = 0u;
  uint16_t rlr = 0u;
  ck_assert_int_eq(iwdg_settings(IWDG_TICK_TIMEOUT_MS, IWDG_LSI_TYP_HZ, &pr, &rlr), IWDG_OK);
  ck_assert_int_eq(iwdg_start(&dev, pr, rlr), IWDG_OK);
}

/* ---- settings ------------------------------------------------------------ */
START_TEST(settings_for_timeouts) {
  uint8_t pr = 9u;
  uint16_t rlr = 0u;
  ck_assert_int_eq(iwdg_settings(50u, 32000u, &pr, &rlr), IWDG_OK);
  ck_assert_uint_eq(pr, 0u); /* LSI / 4: 8 kHz, 400 steps */
  ck_assert_uint_eq(rlr, 399u);
  ck_assert_uint_eq(iwdg_timeout_us(pr, rlr, 32000u), 50000u);
  ck_assert_int_eq(iwdg_settings(1000u, 32000u, &pr, &rlr), IWDG_OK);
  ck_assert_uint_eq(pr, 1u); /* 8000 steps at /4 do not fit 4096: /8 */
  ck_assert_uint_eq(rlr, 3999u);
  ck_assert_uint_eq(iwdg_timeout_us(pr, rlr, 32000u), 1000000u);
  ck_assert_int_eq(iwdg_settings(32768u, 32000u, &pr, &rlr), IWDG_OK);
  ck_assert_uint_eq(pr, 6u);
  ck_assert_uint_eq(rlr, 0xFFFu);
}
END_TEST

START_TEST(settings_refused) {
  uint8_t pr = 0u;
  uint16_t rlr = 0u;
  ck_assert_int_eq(iwdg_settings(0u, 32000u, &pr, &rlr), IWDG_ERR_ARG);
  ck_assert_int_eq(iwdg_settings(33000u, 32000u, &pr, &rlr), IWDG_ERR_ARG);
  ck_assert_int_eq(iwdg_settings(50u, 0u, &pr, &rlr), IWDG_ERR_ARG);
  ck_assert_int_eq(iwdg_settings(1u, 1000u, &pr, &rlr), IWDG_ERR_ARG); /* under one step */
  ck_assert_int_eq(iwdg_settings(50u, 32000u, NULL, &rlr), IWDG_ERR_ARG);
  ck_assert_uint_eq(iwdg_timeout_us(0u, 0u, 0u), 0u);
}
END_TEST

/* ---- start ------------------------------------------------------------------ */
START_TEST(start_programs_and_reloads) {
  ck_assert_int_eq(iwdg_start(&dev, 2u, 1234u), IWDG_OK);
  ck_assert_int_eq(model.started, 1);
  ck_assert_uint_eq(model.starts, 1u);
  ck_assert_uint_eq(model.pr, 2u);
  ck_assert_uint_eq(model.rlr, 1234u);
  ck_assert_uint_eq(model.counter, 1234u); /* the final reload used the new value */
  ck_assert_uint_eq(model.violations, 0u);
  ck_assert_int_eq(model.unlocked, 0); /* the reload key locked PR and RLR again */
  ck_assert_uint_eq(dev.prescaler, 2u);
  ck_assert_uint_eq(dev.reload, 1234u);
}
END_TEST

START_TEST(start_bad_values_write_nothing) {
  ck_assert_int_eq(iwdg_start(&dev, 7u, 100u), IWDG_ERR_ARG);
  ck_assert_int_eq(iwdg_start(&dev, 0u, 0x1000u), IWDG_ERR_ARG);
  ck_assert_int_eq(iwdg_start(NULL, 0u, 1u), IWDG_ERR_ARG);
  ck_assert_uint_eq(model.syncs, 0u);
  ck_assert_int_eq(model.started, 0);
}
END_TEST

START_TEST(start_wait_is_bounded) {
  model.stuck = 1;
  ck_assert_int_eq(iwdg_start(&dev, 0u, 399u), IWDG_ERR_TIMEOUT);
  ck_assert_int_eq(model.started, 1); /* running, on the reset values */
  ck_assert_uint_le(model.syncs, dev.wait_limit + 8u);
}
END_TEST

START_TEST(model_ignores_locked_writes) {
  start_port();
  model.regs.PR = 6u; /* not unlocked: the hardware ignores it */
  iwdg_model_sync(&model);
  ck_assert_uint_eq(model.violations, 1u);
  ck_assert_uint_eq(model.pr, 0u);
  ck_assert_uint_eq(model.regs.PR, 0u);
}
END_TEST

/* ---- the port's use: refreshed at each completed tick ----------------------- */
/* Ticks at rate_hz with the LSI at lsi_hz, refreshing after each: returns the
 * resets asserted over n ticks. */
static unsigned run_ticks(uint32_t rate_hz, uint32_t lsi_hz, unsigned n) {
  unsigned resets = 0u;
  for (unsigned i = 0u; i < n; ++i) {
    resets += (unsigned)iwdg_model_lsi(&model, lsi_hz / rate_hz);
    iwdg_refresh(&dev);
  }
  return resets;
}

START_TEST(completed_ticks_keep_it_quiet) {
  start_port();
  /* the slowest tick and the fastest LSI: the shortest timeout between the
   * longest gaps, 10 s of them */
  ck_assert_uint_eq(run_ticks(TICK_RATE_MIN_HZ, IWDG_LSI_MAX_HZ, 1000u), 0u);
  ck_assert_uint_eq(run_ticks(TICK_RATE_DEFAULT_HZ, IWDG_LSI_TYP_HZ, 10000u), 0u);
  ck_assert_uint_eq(model.resets, 0u);
  ck_assert_uint_eq(model.reloads, 11001u);
  /* the gap it tolerates even at the fastest LSI is several slow ticks */
  ck_assert_uint_ge(iwdg_timeout_us(dev.prescaler, dev.reload, IWDG_LSI_MAX_HZ),
                    3u * 1000000u / TICK_RATE_MIN_HZ);
}
END_TEST

START_TEST(stalled_tick_resets) {
  start_port();
  ck_assert_uint_eq(run_ticks(TICK_RATE_DEFAULT_HZ, IWDG_LSI_TYP_HZ, 100u), 0u);
  /* the tick stalls: no refresh.  At the typical LSI the reset comes exactly
   * one timeout (reload + 1 steps of 4 << prescaler cycles) after the last
   * completed tick, not a step earlier. */
  const uint32_t step = 4u << dev.prescaler;
  const uint32_t timeout_cycles = step * ((uint32_t)dev.reload + 1u);
  ck_assert_int_eq(iwdg_model_lsi(&model, timeout_cycles - 1u), 0);
  ck_assert_uint_eq(model.counter, 0u);
  ck_assert_int_eq(iwdg_model_lsi(&model, 1u), 1);
  ck_assert_uint_eq(model.resets, 1u);
  ck_assert_int_eq(model.started, 0);
  /* in time: within IWDG_TICK_TIMEOUT_MS at the typical LSI, and within the
   * slowest LSI's timeout in any case */
  ck_assert_uint_eq(iwdg_timeout_us(dev.prescaler, dev.reload, IWDG_LSI_TYP_HZ),
                    IWDG_TICK_TIMEOUT_MS * 1000u);
  ck_assert_uint_le(iwdg_timeout_us(dev.prescaler, dev.reload, IWDG_LSI_MIN_HZ),
                    IWDG_TICK_TIMEOUT_MS * 1000u * IWDG_LSI_TYP_HZ / IWDG_LSI_MIN_HZ + 1u);
}
END_TEST

START_TEST(late_tick_resets) {
  start_port();
  /* ticks that complete but each later than the timeout at the slow LSI:
   * the first such gap resets the part */
  const uint32_t gap_cycles = 2u * IWDG_TICK_TIMEOUT_MS * IWDG_LSI_MIN_HZ / 1000u;
  ck_assert_int_eq(iwdg_model_lsi(&model, gap_cycles), 1);
}
END_TEST

static Suite *iwdg_suite(void) {
  Suite *s = suite_create("iwdg");
  TCase *t = tcase_create("settings");
  tcase_add_test(t, settings_for_timeouts);
  tcase_add_test(t, settings_refused);
  suite_add_tcase(s, t);
  t = tcase_create("start");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, start_programs_and_reloads);
  tcase_add_test(t, start_bad_values_write_nothing);
  tcase_add_test(t, start_wait_is_bounded);
  tcase_add_test(t, model_ignores_locked_writes);
  suite_add_tcase(s, t);
  t = tcase_create("tick");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, completed_ticks_keep_it_quiet);
  tcase_add_test(t, stalled_tick_resets);
  tcase_add_test(t, late_tick_resets);
  suite_add_tcase(s, t);
  return s;
}

int main(void) {
  SRunner *sr = srunner_create(iwdg_suite());
  srunner_run_all(sr, CK_NORMAL);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
