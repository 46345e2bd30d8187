/*
 * clock.h - system clock set-up of the STM32F405 (RM0090 chapter 7).
 *
 * Target: HSE crystal 8 MHz -> PLL (M 8, N 336, P 2, Q 7) -> SYSCLK 168 MHz,
 * AHB 168 MHz, APB1 42 MHz (bxCAN; timers x2 = 84 MHz), APB2 84 MHz,
 * 48 MHz for USB/SDIO; flash 5 wait states with prefetch and caches
 * (RM0090 table 10, 2.7-3.6 V); regulator scale 1.
 *
 * Every wait for the hardware is bounded.  When the HSE does not start, the
 * PLL does not lock or the switch is not confirmed (qemu's netduinoplus2 does
 * not model the RCC: its registers read 0), the clock stays on the internal
 * 16 MHz HSI with every bus at 16 MHz and the flash at 0 wait states, and the
 * result says so.  Nothing downstream assumes 168 MHz: the tick and the CAN
 * bit timing are computed from clock_info.
 */
#ifndef STM32F405_CLOCK_H
#define STM32F405_CLOCK_H

#include <stdint.h>

typedef enum clock_source {
  CLOCK_PLL_HSE = 0, /**< 168 MHz from the 8 MHz crystal */
  CLOCK_HSI = 1      /**< fallback: 16 MHz internal RC */
} clock_source;

typedef enum clock_fault {
  CLOCK_FAULT_NONE = 0,
  CLOCK_FAULT_HSE = 1,   /**< HSERDY not set in time */
  CLOCK_FAULT_PLL = 2,   /**< PLLRDY not set in time */
  CLOCK_FAULT_SWITCH = 3 /**< SWS did not report the PLL in time */
} clock_fault;

typedef struct clock_info {
  uint32_t sysclk_hz;
  uint32_t hclk_hz;
  uint32_t pclk1_hz; /**< APB1: bxCAN */
  uint32_t pclk2_hz;
  uint32_t tim_apb1_hz; /**< clock of TIM2..7 (x2 when the APB1 prescaler is not 1) */
  clock_source source;
  clock_fault fault; /**< why the fallback was taken */
} clock_info;

/** Polls of each ready bit before the fallback (at 16 MHz about 30 ms). */
#define CLOCK_WAIT_LIMIT 100000u

/** Configure the clocks as above; returns (and keeps) what was achieved. */
const clock_info *clock_setup(void);

/** The clocks as of the last clock_setup() (HSI values before it). */
const clock_info *clock_get(void);

/** English name of a fault. */
const char *clock_fault_name(clock_fault f);

#endif
