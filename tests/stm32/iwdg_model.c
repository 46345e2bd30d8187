/* iwdg_model.c - see iwdg_model.h (register semantics from RM0090 19.3, 19.4). */
#include "iwdg_model.h"

#include <string.h>

#define RESET_RLR 0xFFFu

static void publish(iwdg_model *m) {
  m->regs.KR = 0u;
  m->regs.PR = m->pr_wait != 0u ? m->pending_pr : m->pr;
  m->regs.RLR = m->rlr_wait != 0u ? m->pending_rlr : m->rlr;
  m->regs.SR = (m->pr_wait != 0u ? IWDG_SR_PVU : 0u) | (m->rlr_wait != 0u ? IWDG_SR_RVU : 0u);
  m->shadow.KR = m->regs.KR;
  m->shadow.PR = m->regs.PR;
  m->shadow.RLR = m->regs.RLR;
  m->shadow.SR = m->regs.SR;
}

void iwdg_model_init(iwdg_model *m) {
  memset(m, 0, sizeof *m);
  m->rlr = RESET_RLR;
  m->counter = RESET_RLR;
  m->update_syncs = 3u;
  publish(m);
}

static void key(iwdg_model *m, uint32_t kr) {
  m->unlocked = kr == IWDG_KEY_UNLOCK;
  if (kr == IWDG_KEY_START && !m->started) {
    m->started = 1;
    m->starts++;
    m->counter = RESET_RLR;
    m->lsi_phase = 0u;
  } else if (kr == IWDG_KEY_RELOAD) {
    m->counter = m->rlr;
    m->reloads++;
  }
}

/* A write of PR or RLR (value differs from the last sync): taken while
 * unlocked and no update of it is under way, else undone and counted. */
static void reg_write(iwdg_model *m, uint32_t value, uint32_t mask, uint32_t *pending,
                      unsigned *wait) {
  if (!m->unlocked || *wait != 0u) {
    m->violations++;
    return;
  }
  *pending = value & mask;
  *wait = m->update_syncs;
}

static void settle(uint32_t *effective, uint32_t pending, unsigned *wait, int stuck) {
  if (*wait == 0u || stuck) {
    return;
  }
  if (--*wait == 0u) {
    *effective = pending;
  }
}

void iwdg_model_sync(void *ctx) {
  iwdg_model *m = ctx;
  m->syncs++;
  uint32_t kr = m->regs.KR;
  uint32_t pr = m->regs.PR;
  uint32_t rlr = m->regs.RLR;
  settle(&m->pr, m->pending_pr, &m->pr_wait, m->stuck);
  settle(&m->rlr, m->pending_rlr, &m->rlr_wait, m->stuck);
  if (pr != m->shadow.PR) {
    reg_write(m, pr, 0x7u, &m->pending_pr, &m->pr_wait);
  }
  if (rlr != m->shadow.RLR) {
    reg_write(m, rlr, RESET_RLR, &m->pending_rlr, &m->rlr_wait);
  }
  if (kr != 0u) {
    key(m, kr & 0xFFFFu);
  }
  publish(m);
}

int iwdg_model_lsi(iwdg_model *m, uint32_t lsi_cycles) {
  if (!m->started) {
    return 0;
  }
  const uint32_t per_step = 4u << (m->pr > IWDG_PR_MAX ? IWDG_PR_MAX : m->pr);
  m->lsi_phase += lsi_cycles;
  while (m->lsi_phase >= per_step) {
    m->lsi_phase -= per_step;
    if (m->counter == 0u) {
      /* reached 0 and stepped: the reset; the part restarts with the
       * watchdog off until software starts it again */
      m->resets++;
      m->started = 0;
      m->unlocked = 0;
      m->pr = 0u;
      m->rlr = RESET_RLR;
      m->counter = RESET_RLR;
      m->lsi_phase = 0u;
      publish(m);
      return 1;
    }
    m->counter--;
  }
  return 0;
}
