/*
 * cycles.h - the DWT cycle counter (ARMv7-M ARM C1.8): CYCCNT counts core
 * clock cycles (168 per microsecond at 168 MHz) and wraps every 25.6 s.
 *
 * qemu does not model it: reads give 0 there.  Nothing may wait on it;
 * the control loop only reads it before and after each tick and reports the
 * difference (worst and last) in telemetry.
 */
#ifndef STM32F405_CYCLES_H
#define STM32F405_CYCLES_H

#include <stdint.h>

/** Enable the trace block (DEMCR.TRCENA) and start CYCCNT from 0. */
void cycles_init(void);

/** Current CYCCNT. */
static inline uint32_t cycles_now(void) { return *(volatile uint32_t *)(uintptr_t)0xE0001004u; }

/** Per-tick statistics, fed by cycles_tick_done(start). */
typedef struct cycles_stats {
  uint32_t last;  /**< cycles of the latest tick */
  uint32_t worst; /**< most cycles of any tick since cycles_init */
  uint32_t ticks; /**< ticks measured */
} cycles_stats;

/** Record one tick that began at CYCCNT value start. */
void cycles_tick_done(uint32_t start);

const cycles_stats *cycles_get(void);

#endif
