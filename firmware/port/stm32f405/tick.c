/* tick.c - see tick.h. */
#include "tick.h"

#include "clock.h"
#include "regs.h"
#include "tick_time.h"

/* The timer, board configuration (FW_TICK_TIMER, firmware/stm32.mk): TIM7 by
 * default, a basic timer with no pins that ODrive v3.6 leaves free (it uses
 * TIM1 and TIM8 for the gate drivers, TIM2 for the brake resistor, TIM3 and
 * TIM4 for the encoders, TIM5 for PWM input, TIM13 and TIM14 for timing). */
#ifndef FW_TICK_TIMER
#define FW_TICK_TIMER 7
#endif
#if FW_TICK_TIMER == 2
#define TICK_TIM_BASE TIM2_BASE
#define TICK_IRQ IRQ_TIM2
#define TICK_RCC_EN RCC_APB1ENR_TIM2EN
#define TICK_IRQHandler TIM2_IRQHandler
#elif FW_TICK_TIMER == 3
#define TICK_TIM_BASE TIM3_BASE
#define TICK_IRQ IRQ_TIM3
#define TICK_RCC_EN RCC_APB1ENR_TIM3EN
#define TICK_IRQHandler TIM3_IRQHandler
#elif FW_TICK_TIMER == 4
#define TICK_TIM_BASE TIM4_BASE
#define TICK_IRQ IRQ_TIM4
#define TICK_RCC_EN RCC_APB1ENR_TIM4EN
#define TICK_IRQHandler TIM4_IRQHandler
#elif FW_TICK_TIMER == 5
#define TICK_TIM_BASE TIM5_BASE
#define TICK_IRQ IRQ_TIM5
#define TICK_RCC_EN RCC_APB1ENR_TIM5EN
#define TICK_IRQHandler TIM5_IRQHandler
#elif FW_TICK_TIMER == 7
#define TICK_TIM_BASE TIM7_BASE
#define TICK_IRQ IRQ_TIM7
#define TICK_RCC_EN RCC_APB1ENR_TIM7EN
#define TICK_IRQHandler TIM7_IRQHandler
#else
#error "FW_TICK_TIMER: 2, 3, 4, 5 or 7 (an APB1 timer with its own interrupt)"
#endif
#define TIM ((stm32_tim *)(uintptr_t)TICK_TIM_BASE)

static volatile uint32_t ticks;
static uint32_t missed;
static uint32_t rate;
static uint32_t period_us;

void TICK_IRQHandler(void);
void TICK_IRQHandler(void) { tick_time_service(TIM, &ticks); }

tick_status tick_start(uint32_t rate_hz) {
  if (rate_hz < TICK_RATE_MIN_HZ || rate_hz > TICK_RATE_MAX_HZ || TICK_TIMER_HZ % rate_hz != 0u) {
    return TICK_ERR_RATE;
  }
  uint32_t timclk = clock_get()->tim_apb1_hz;
  if (timclk % TICK_TIMER_HZ != 0u || timclk == 0u) {
    return TICK_ERR_CLOCK;
  }
  RCC_APB1ENR |= TICK_RCC_EN;
  (void)RCC_APB1ENR;
  TIM->CR1 = 0u;
  TIM->PSC = timclk / TICK_TIMER_HZ - 1u;
  period_us = TICK_TIMER_HZ / rate_hz;
  TIM->ARR = period_us - 1u;
  TIM->CNT = 0u;
  TIM->CR1 = TIM_CR1_URS; /* only overflow raises UIF, not the UG below */
  TIM->EGR = TIM_EGR_UG;  /* load PSC and ARR now */
  TIM->SR = 0u;
  ticks = 0u;
  missed = 0u;
  rate = rate_hz;
  TIM->DIER = TIM_DIER_UIE;
  nvic_enable(TICK_IRQ, 2u);
  TIM->CR1 = TIM_CR1_URS | TIM_CR1_CEN;
  return TICK_OK;
}

void tick_stop(void) {
  TIM->CR1 = 0u;
  TIM->DIER = 0u;
  nvic_disable(TICK_IRQ);
  rate = 0u;
}

uint32_t tick_count(void) { return ticks; }

uint32_t tick_time_us(void) { return tick_time_read(TIM, &ticks, period_us); }

uint32_t tick_wait(uint32_t last) {
  uint32_t now;
  while ((now = ticks) == last) {
    __asm volatile("wfi" ::: "memory");
  }
  if (now - last > 1u) {
    missed += now - last - 1u;
  }
  return now;
}

uint32_t tick_missed(void) { return missed; }

uint32_t tick_rate_hz(void) { return rate; }
