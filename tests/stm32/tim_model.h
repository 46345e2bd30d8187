/*
 * tim_model.h - a behavioural model of the STM32F4 timer registers the tick
 * uses (RM0090 18.4, 20.4: an up-counter with auto-reload) for host tests of
 * firmware/port/stm32f405/tick_time.h.
 *   - tim_model_count(): the counter advances one step per microsecond (the
 *     tick's 1 MHz) and at ARR wraps to 0 and sets SR.UIF (a second wrap
 *     before UIF is cleared leaves it set, as the hardware does);
 *   - SR is rc_w0: tim_model_sync() applies what software wrote (bits
 *     written 0 are cleared, bits written 1 keep their value).
 * The test calls tim_model_sync() after code that writes SR, as the
 * hardware would act on the write.
 */
#ifndef TIM_MODEL_H
#define TIM_MODEL_H

#include <stdint.h>

#include "regs.h"

typedef struct tim_model {
  stm32_tim regs;
  uint32_t hw_sr; /* the flags as the hardware holds them */
  unsigned wraps; /* updates since init */
} tim_model;

/** Counter 0, ARR = period_us - 1, no flag set. */
void tim_model_init(tim_model *m, uint32_t period_us);

/** Apply a software write of SR (rc_w0) and republish the registers. */
void tim_model_sync(tim_model *m);

/** us microseconds pass. */
void tim_model_count(tim_model *m, uint32_t us);

#endif
