/*
 * tick_time.h - the tick's time base, shared by the tick (tick.c), the
 * hardware layer (hal.c) and the host tests (tests/stm32/test_tick_time.c),
 * which run it against a model of the timer's registers.
 *
 * Time is the count of serviced updates times the period plus the timer's
 * counter.  The counter wraps to 0 and raises SR.UIF at each update; the
 * interrupt then clears UIF and counts.  Between the two the update is
 * pending: the counter has restarted but the count is not yet one more.
 * tick_time_read() sees that moment through UIF and adds the period, so
 * the time never goes back.
 */
#ifndef STM32F405_TICK_TIME_H
#define STM32F405_TICK_TIME_H

#include <stdint.h>

#include "regs.h"

/** The update interrupt's work: if an update is pending, clear UIF (rc_w0:
 *  write 0 to UIF only) and count it. */
static inline void tick_time_service(stm32_tim *tim, volatile uint32_t *serviced) {
  if ((tim->SR & TIM_SR_UIF) != 0u) {
    tim->SR = ~TIM_SR_UIF;
    *serviced = *serviced + 1u;
  }
}

/** Microseconds: *serviced * period_us + the counter, plus one period while
 *  an update is pending (UIF set, not yet serviced); wraps at 2^32.  Safe
 *  against the interrupt at any point (the count is read around the
 *  registers and the read repeated if it moved).  The counter is read
 *  before UIF and again after UIF was seen: a UIF seen set means the wrap
 *  came before that read, so the second counter value is after it; a UIF
 *  seen clear means the wrap had not come when the first was taken. */
static inline uint32_t tick_time_read(const stm32_tim *tim, const volatile uint32_t *serviced,
                                      uint32_t period_us) {
  uint32_t n0, n1, cnt, pending;
  do {
    n0 = *serviced;
    cnt = tim->CNT;
    pending = tim->SR & TIM_SR_UIF;
    if (pending != 0u) {
      cnt = tim->CNT;
    }
    n1 = *serviced;
  } while (n0 != n1);
  return (n0 + (pending != 0u ? 1u : 0u)) * period_us + cnt;
}

/** The 64-bit extension of 32-bit microseconds read at least once per
 *  2^32 us: *high_us gains 2^32 when now_us is below *last_us (a wrap). */
static inline uint64_t tick_time_extend(uint32_t now_us, uint32_t *last_us, uint64_t *high_us) {
  if (now_us < *last_us) {
    *high_us += (uint64_t)1 << 32;
  }
  *last_us = now_us;
  return *high_us | now_us;
}

#endif
