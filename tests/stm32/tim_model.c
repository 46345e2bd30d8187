/* tim_model.c - see tim_model.h. */
#include "tim_model.h"

#include <string.h>

void tim_model_init(tim_model *m, uint32_t period_us) {
  memset(m, 0, sizeof *m);
  m->regs.ARR = period_us - 1u;
}

void tim_model_sync(tim_model *m) {
  m->hw_sr &= m->regs.SR; /* rc_w0; an unwritten SR reads back hw_sr, a no-op */
  m->regs.SR = m->hw_sr;
}

void tim_model_count(tim_model *m, uint32_t us) {
  tim_model_sync(m);
  for (uint32_t i = 0u; i < us; ++i) {
    if (m->regs.CNT >= m->regs.ARR) {
      m->regs.CNT = 0u;
      m->hw_sr |= TIM_SR_UIF;
      m->wraps++;
    } else {
      m->regs.CNT++;
    }
  }
  m->regs.SR = m->hw_sr;
}
