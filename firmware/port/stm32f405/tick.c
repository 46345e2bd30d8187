/* tick.c - see tick.h. */
#include "tick.h"

#include "clock.h"
#include "regs.h"

static volatile uint32_t ticks;
static uint32_t missed;
static uint32_t rate;
static uint32_t period_us;

void TIM2_IRQHandler(void);
void TIM2_IRQHandler(void) {
  if ((TIM2_SR & TIM_SR_UIF) != 0u) {
    TIM2_SR = ~TIM_SR_UIF; /* rc_w0: write 0 to clear UIF only */
    ticks = ticks + 1u;
  }
}

tick_status tick_start(uint32_t rate_hz) {
  if (rate_hz < TICK_RATE_MIN_HZ || rate_hz > TICK_RATE_MAX_HZ || TICK_TIMER_HZ % rate_hz != 0u) {
    return TICK_ERR_RATE;
  }
  uint32_t timclk = clock_get()->tim_apb1_hz;
  if (timclk % TICK_TIMER_HZ != 0u || timclk == 0u) {
    return TICK_ERR_CLOCK;
  }
  RCC_APB1ENR |= RCC_APB1ENR_TIM2EN;
  (void)RCC_APB1ENR;
  TIM2_CR1 = 0u;
  TIM2_PSC = timclk / TICK_TIMER_HZ - 1u;
  period_us = TICK_TIMER_HZ / rate_hz;
  TIM2_ARR = period_us - 1u;
  TIM2_CNT = 0u;
  TIM2_CR1 = TIM_CR1_URS; /* only overflow raises UIF, not the UG below */
  TIM2_EGR = TIM_EGR_UG;  /* load PSC and ARR now */
  TIM2_SR = 0u;
  ticks = 0u;
  missed = 0u;
  rate = rate_hz;
  TIM2_DIER = TIM_DIER_UIE;
  nvic_enable(IRQ_TIM2, 2u);
  TIM2_CR1 = TIM_CR1_URS | TIM_CR1_CEN;
  return TICK_OK;
}

void tick_stop(void) {
  TIM2_CR1 = 0u;
  TIM2_DIER = 0u;
  nvic_disable(IRQ_TIM2);
  rate = 0u;
}

uint32_t tick_count(void) { return ticks; }

uint32_t tick_time_us(void) {
  /* Read the count around the counter so an update in between is seen. */
  uint32_t t0, cnt, t1;
  do {
    t0 = ticks;
    cnt = TIM2_CNT;
    t1 = ticks;
  } while (t0 != t1);
  return t0 * period_us + cnt;
}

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
