/*
 * test_tick_time.c - Check tests of the tick's time base
 * (firmware/port/stm32f405/tick_time.h) against the timer model
 * (tim_model.c): the moment an update is pending and not yet serviced,
 * every interrupt latency within a period, and the 64-bit time the hardware
 * layer builds on it, which must not jump by 2^32 us at that moment.
 */
#include <check.h>
#include <stdlib.h>

#include "tick_time.h"
#include "tim_model.h"

#define PERIOD_US 1000u

static tim_model tim;
static volatile uint32_t serviced;

static void setup(void) {
  tim_model_init(&tim, PERIOD_US);
  serviced = 0u;
}

/* The update interrupt runs. */
static void service(void) {
  tick_time_service(&tim.regs, &serviced);
  tim_model_sync(&tim);
}

static uint32_t now_us(void) { return tick_time_read(&tim.regs, &serviced, PERIOD_US); }

START_TEST(pending_update_is_counted) {
  serviced = 5u;
  tim_model_count(&tim, PERIOD_US - 1u); /* the last microsecond of the period */
  const uint32_t before = now_us();
  ck_assert_uint_eq(before, 5u * PERIOD_US + PERIOD_US - 1u);
  /* The moment: the counter has wrapped, UIF is set, the interrupt has not
   * run.  Time must be one microsecond later, not one period earlier. */
  tim_model_count(&tim, 1u);
  ck_assert_uint_eq(tim.regs.CNT, 0u);
  ck_assert_uint_ne(tim.regs.SR & TIM_SR_UIF, 0u);
  ck_assert_uint_eq(serviced, 5u);
  ck_assert_uint_eq(now_us(), before + 1u);
  tim_model_count(&tim, 3u); /* still pending, later in the new period */
  ck_assert_uint_eq(now_us(), before + 4u);
  service();
  ck_assert_uint_eq(serviced, 6u);
  ck_assert_uint_eq(tim.regs.SR & TIM_SR_UIF, 0u);
  ck_assert_uint_eq(now_us(), before + 4u);
}
END_TEST

START_TEST(service_clears_only_uif) {
  tim.hw_sr = 1u << 1; /* another flag (CC1IF), not the tick's */
  tim.regs.SR = tim.hw_sr;
  tim_model_count(&tim, PERIOD_US);
  ck_assert_uint_eq(tim.regs.SR, TIM_SR_UIF | (1u << 1));
  service();
  ck_assert_uint_eq(tim.regs.SR, 1u << 1);
  ck_assert_uint_eq(serviced, 1u);
  service(); /* nothing pending: nothing counted */
  ck_assert_uint_eq(serviced, 1u);
}
END_TEST

/* Three periods microsecond by microsecond, the interrupt servicing each
 * update latency_us after it: each read is the elapsed time exactly. */
static void run_with_latency(uint32_t latency_us) {
  setup();
  uint32_t elapsed = 0u;
  uint32_t due = 0u; /* microseconds until the pending update is serviced */
  int pending = 0;
  for (uint32_t us = 0u; us < 3u * PERIOD_US; ++us) {
    tim_model_count(&tim, 1u);
    elapsed++;
    if (tim.regs.CNT == 0u) {
      pending = 1;
      due = latency_us;
    }
    if (pending && due == 0u) {
      service();
      pending = 0;
    } else if (pending) {
      due--;
    }
    ck_assert_msg(now_us() == elapsed, "latency %u us: read %u at %u us", (unsigned)latency_us,
                  (unsigned)now_us(), (unsigned)elapsed);
  }
}

START_TEST(every_latency_reads_the_elapsed_time) {
  const uint32_t latencies[] = {0u, 1u, 2u, 17u, PERIOD_US / 2u, PERIOD_US - 2u};
  for (unsigned i = 0u; i < sizeof latencies / sizeof latencies[0]; ++i) {
    run_with_latency(latencies[i]);
  }
}
END_TEST

START_TEST(extended_time_does_not_jump_at_a_pending_update) {
  uint32_t last = 0u;
  uint64_t high = 0u;
  serviced = 7u;
  tim_model_count(&tim, PERIOD_US - 1u);
  const uint64_t before = tick_time_extend(now_us(), &last, &high);
  tim_model_count(&tim, 1u); /* pending, not serviced */
  ck_assert_uint_eq(tick_time_extend(now_us(), &last, &high), before + 1u);
  service();
  ck_assert_uint_eq(tick_time_extend(now_us(), &last, &high), before + 1u);
  ck_assert_uint_eq(high, 0u);
}
END_TEST

START_TEST(extended_time_crosses_the_32_bit_wrap_once) {
  uint32_t last = 0u;
  uint64_t high = 0u;
  /* the period in which serviced * period + counter passes 2^32 */
  serviced = (uint32_t)((((uint64_t)1 << 32) / PERIOD_US));
  const uint64_t start = (uint64_t)serviced * PERIOD_US;
  uint64_t prev = tick_time_extend(now_us(), &last, &high);
  ck_assert_uint_eq(prev, start);
  for (uint32_t us = 1u; us <= 2u * PERIOD_US; ++us) {
    tim_model_count(&tim, 1u);
    if (tim.regs.CNT == 5u) {
      service(); /* five microseconds late */
    }
    uint64_t t = tick_time_extend(now_us(), &last, &high);
    ck_assert_uint_eq(t, start + us);
    prev = t;
  }
  ck_assert_uint_eq(high, (uint64_t)1 << 32);
  ck_assert_uint_gt(prev, (uint64_t)1 << 32);
}
END_TEST

static Suite *tick_time_suite(void) {
  Suite *s = suite_create("tick_time");
  TCase *t = tcase_create("tick_time");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, pending_update_is_counted);
  tcase_add_test(t, service_clears_only_uif);
  tcase_add_test(t, every_latency_reads_the_elapsed_time);
  tcase_add_test(t, extended_time_does_not_jump_at_a_pending_update);
  tcase_add_test(t, extended_time_crosses_the_32_bit_wrap_once);
  suite_add_tcase(s, t);
  return s;
}

int main(void) {
  SRunner *sr = srunner_create(tick_time_suite());
  srunner_run_all(sr, CK_NORMAL);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
