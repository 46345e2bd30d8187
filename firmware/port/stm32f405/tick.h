/*
 * tick.h - the control tick from an APB1 timer (RM0090 chapters 18 and 20),
 * an update interrupt at TICK_RATE_MIN_HZ..TICK_RATE_MAX_HZ (1 kHz by
 * default).  The timer is board configuration (FW_TICK_TIMER in
 * firmware/stm32.mk: TIM2, TIM3, TIM4, TIM5 or TIM7; TIM7 by default, which
 * ODrive v3.6 leaves free; the images run under qemu use TIM2, which qemu
 * models).
 *
 * The timer counts at 1 MHz (prescaler from clock_info.tim_apb1_hz, 84 MHz at
 * 168 MHz SYSCLK), so the period is exact for rates that divide 1 MHz.
 * The interrupt only counts; the control loop waits for the count to change
 * (tick_wait) and runs the tick in thread mode, so a tick that runs long
 * shows up as missed ticks (tick_missed), never as nested work.
 */
#ifndef STM32F405_TICK_H
#define STM32F405_TICK_H

#include <stdint.h>

#define TICK_RATE_DEFAULT_HZ 1000u
#define TICK_RATE_MIN_HZ 100u
#define TICK_RATE_MAX_HZ 10000u
#define TICK_TIMER_HZ 1000000u

typedef enum tick_status {
  TICK_OK = 0,
  TICK_ERR_RATE = 1, /**< rate outside [MIN, MAX] or not a divisor of 1 MHz */
  TICK_ERR_CLOCK = 2 /**< timer clock is not a multiple of 1 MHz */
} tick_status;

/** Start the tick timer at rate_hz and enable its interrupt. */
tick_status tick_start(uint32_t rate_hz);

/** Stop the tick timer and its interrupt. */
void tick_stop(void);

/** Interrupts counted since tick_start (wraps at 2^32). */
uint32_t tick_count(void);

/** Microseconds since tick_start, monotonic between ticks too, and while an
 *  update is pending before its interrupt runs (tick_time.h); wraps at 2^32. */
uint32_t tick_time_us(void);

/** Wait (WFI) until tick_count() differs from last; returns the new count.
 *  Ticks that passed unseen (count advanced by more than 1) are added to
 *  tick_missed(). */
uint32_t tick_wait(uint32_t last);

/** Ticks that passed while the loop was still busy with an earlier one. */
uint32_t tick_missed(void);

/** The configured rate (0 before tick_start). */
uint32_t tick_rate_hz(void);

#endif
