/* cycles.c - see cycles.h. */
#include "cycles.h"

#include "regs.h"

static cycles_stats stats;

void cycles_init(void) {
  DEMCR |= DEMCR_TRCENA;
  DWT_CYCCNT = 0u;
  DWT_CTRL |= DWT_CTRL_CYCCNTENA;
  cycles_stats zero = {0u, 0u, 0u};
  stats = zero;
}

void cycles_tick_done(uint32_t start) {
  uint32_t d = cycles_now() - start; /* modular: correct across one wrap */
  stats.last = d;
  stats.worst = d > stats.worst ? d : stats.worst;
  stats.ticks++;
}

const cycles_stats *cycles_get(void) { return &stats; }
