/* bxcan_model.c - see bxcan_model.h (register semantics from RM0090 32.9). */
#include "bxcan_model.h"

#include <string.h>

#define TSR_MB_BITS(n)                                                                             \
  (BXCAN_TSR_RQCP(n) | BXCAN_TSR_TXOK(n) | BXCAN_TSR_ALST(n) | BXCAN_TSR_TERR(n))
#define RESET_MCR 0x00010002u
#define RESET_MSR 0x00000C02u
#define RESET_TSR 0x1C000000u
#define RESET_BTR 0x01230000u
#define RESET_FMR 0x2A1C0E01u

static void copy_regs(bxcan_regs *dst, const bxcan_regs *src) {
  const volatile uint32_t *s = (const volatile uint32_t *)src;
  volatile uint32_t *d = (volatile uint32_t *)dst;
  for (size_t i = 0; i < sizeof(bxcan_regs) / 4u; ++i) {
    d[i] = s[i];
  }
}

static void publish(bxcan_model *m) {
  bxcan_regs *r = &m->regs;
  uint32_t tsr = m->hw_tsr & ~(3u << BXCAN_TSR_CODE_SHIFT);
  unsigned code = 0u;
  for (unsigned n = 3u; n-- > 0u;) {
    if ((tsr & BXCAN_TSR_TME(n)) &&
        !(m->prefer_highest && (tsr & BXCAN_TSR_TME(code)) && code > n)) {
      code = n; /* lowest-numbered empty mailbox, or the highest with prefer_highest */
    }
  }
  m->hw_tsr = tsr | ((uint32_t)code << BXCAN_TSR_CODE_SHIFT);
  r->TSR = m->hw_tsr;
  m->hw_rf0r = (m->hw_rf0r & ~(BXCAN_RFR_FMP_MASK | BXCAN_RFR_FULL | BXCAN_RFR_RFOM)) |
               (uint32_t)m->fifo_n | (m->fifo_n == MODEL_FIFO_DEPTH ? BXCAN_RFR_FULL : 0u);
  r->RF0R = m->hw_rf0r;
  r->ESR = m->hw_esr;
  r->MSR = m->hw_msr;
  if (m->fifo_n > 0u) {
    r->rx[0].RIR = m->fifo[0].rir;
    r->rx[0].RDTR = m->fifo[0].rdtr;
    r->rx[0].RDLR = m->fifo[0].rdlr;
    r->rx[0].RDHR = m->fifo[0].rdhr;
  } else {
    r->rx[0].RIR = r->rx[0].RDTR = r->rx[0].RDLR = r->rx[0].RDHR = 0u;
  }
  copy_regs(&m->shadow, r);
  m->prev_fmr = r->FMR;
}

static void reset_controller(bxcan_model *m) {
  bxcan_regs *r = &m->regs;
  r->MCR = RESET_MCR;
  r->IER = 0u;
  r->BTR = RESET_BTR;
  r->RF1R = 0u;
  for (unsigned n = 0; n < 3u; ++n) {
    r->tx[n].TIR = r->tx[n].TDTR = r->tx[n].TDLR = r->tx[n].TDHR = 0u;
  }
  m->hw_msr = RESET_MSR;
  m->hw_tsr = RESET_TSR;
  m->hw_rf0r = 0u;
  m->hw_esr = 0u;
  m->fifo_n = 0u;
  m->recovery_armed = m->recovery_ready = 0;
}

void bxcan_model_init(bxcan_model *m) {
  memset(m, 0, sizeof *m);
  reset_controller(m);
  m->regs.FMR = RESET_FMR;
  publish(m);
}

static void pop_fifo(bxcan_model *m) {
  if (m->fifo_n == 0u) {
    return;
  }
  for (unsigned i = 1; i < m->fifo_n; ++i) {
    m->fifo[i - 1u] = m->fifo[i];
  }
  m->fifo_n--;
}

static int filter_regs_changed(const bxcan_model *m) {
  const bxcan_regs *r = &m->regs;
  const bxcan_regs *s = &m->shadow;
  if (r->FM1R != s->FM1R || r->FS1R != s->FS1R || r->FFA1R != s->FFA1R) {
    return 1;
  }
  for (unsigned b = 0; b < 28u; ++b) {
    if (r->filter[b].FR1 != s->filter[b].FR1 || r->filter[b].FR2 != s->filter[b].FR2) {
      return 1;
    }
  }
  return 0;
}

void bxcan_model_sync(void *ctx) {
  bxcan_model *m = ctx;
  bxcan_regs *r = &m->regs;
  m->syncs++;

  if (r->MCR & BXCAN_MCR_RESET) {
    m->resets++;
    reset_controller(m);
    publish(m);
    return;
  }

  uint32_t was_init = m->hw_msr & BXCAN_MSR_INAK;
  if (!m->dead) {
    if (r->MCR & BXCAN_MCR_INRQ) {
      m->hw_msr = (m->hw_msr | BXCAN_MSR_INAK) & ~BXCAN_MSR_SLAK;
    } else if (r->MCR & BXCAN_MCR_SLEEP) {
      m->hw_msr = (m->hw_msr | BXCAN_MSR_SLAK) & ~BXCAN_MSR_INAK;
    } else {
      m->hw_msr &= ~(BXCAN_MSR_INAK | BXCAN_MSR_SLAK);
    }
  }
  uint32_t now_init = m->hw_msr & BXCAN_MSR_INAK;
  if (!was_init && now_init) {
    m->init_entries++;
    if ((m->hw_esr & BXCAN_ESR_BOFF) && !(r->MCR & BXCAN_MCR_ABOM)) {
      m->recovery_armed = 1;
    }
  }
  if (was_init && !now_init) {
    m->init_exits++;
    if (m->recovery_armed) {
      m->recovery_ready = 1;
    }
  }

  /* Bit timing may only change in initialisation mode. */
  if (r->BTR != m->shadow.BTR && !was_init) {
    m->violations++;
  }
  /* Filters may only change with FINIT set (since the previous sync). */
  if (filter_regs_changed(m) && !(m->prev_fmr & BXCAN_FMR_FINIT)) {
    m->violations++;
  }

  /* TSR: rc_w1 status and abort requests. */
  if (r->TSR != m->hw_tsr) {
    uint32_t w = r->TSR;
    for (unsigned n = 0; n < 3u; ++n) {
      if (w & BXCAN_TSR_RQCP(n)) {
        m->hw_tsr &= ~TSR_MB_BITS(n);
      }
      if ((w & BXCAN_TSR_ABRQ(n)) && !(m->hw_tsr & BXCAN_TSR_TME(n))) {
        m->aborted++;
        m->hw_tsr |= BXCAN_TSR_RQCP(n) | BXCAN_TSR_TME(n);
        r->tx[n].TIR &= ~BXCAN_IR_TXRQ;
      }
    }
  }

  /* Transmit requests; writes into a pending mailbox are violations. */
  for (unsigned n = 0; n < 3u; ++n) {
    bxcan_tx_mailbox *mb = &r->tx[n];
    const bxcan_tx_mailbox *old = &m->shadow.tx[n];
    int pending = !(m->hw_tsr & BXCAN_TSR_TME(n));
    if (pending && (mb->TIR != old->TIR || mb->TDTR != old->TDTR || mb->TDLR != old->TDLR ||
                    mb->TDHR != old->TDHR)) {
      m->violations++;
    }
    if (!pending && (mb->TIR & BXCAN_IR_TXRQ)) {
      if (m->hw_esr & BXCAN_ESR_BOFF) {
        continue; /* bus-off: nothing leaves; the request stays */
      }
      m->hw_tsr &= ~BXCAN_TSR_TME(n);
      if (m->tx_n < MODEL_TX_LOG) {
        m->tx_log[m->tx_n][0] = mb->TIR;
        m->tx_log[m->tx_n][1] = mb->TDTR;
        m->tx_log[m->tx_n][2] = mb->TDLR;
        m->tx_log[m->tx_n][3] = mb->TDHR;
        m->tx_log_mailbox[m->tx_n] = n;
      }
      m->tx_n++;
    }
  }

  /* RF0R: FULL and FOVR are rc_w1; RFOM releases the output mailbox. */
  if (r->RF0R != m->hw_rf0r) {
    uint32_t w = r->RF0R;
    if (w & BXCAN_RFR_FOVR) {
      m->hw_rf0r &= ~BXCAN_RFR_FOVR;
    }
    if (w & BXCAN_RFR_RFOM) {
      pop_fifo(m);
    }
  }

  /* ESR: only LEC is writable. */
  if (r->ESR != m->hw_esr) {
    m->hw_esr = (m->hw_esr & ~BXCAN_ESR_LEC_MASK) | (r->ESR & BXCAN_ESR_LEC_MASK);
  }
  publish(m);
}

static int filter_match(const bxcan_model *m, uint32_t idreg, unsigned *fifo, unsigned *fmi) {
  const bxcan_regs *r = &m->regs;
  if (r->FMR & BXCAN_FMR_FINIT) {
    return 0; /* filter initialisation mode: reception stopped */
  }
  unsigned number = 0u;
  unsigned can2sb = (r->FMR >> 8) & 0x3Fu;
  for (unsigned b = 0; b < can2sb && b < 28u; ++b) {
    uint32_t bit = 1u << b;
    int list = (r->FM1R & bit) != 0u;
    int wide = (r->FS1R & bit) != 0u;
    unsigned per_bank = wide ? (list ? 2u : 1u) : (list ? 4u : 2u);
    if ((r->FA1R & bit) && wide) {
      uint32_t fr1 = r->filter[b].FR1, fr2 = r->filter[b].FR2;
      int hit = list ? (idreg == fr1 || idreg == fr2) : (((idreg ^ fr1) & fr2) == 0u);
      if (hit) {
        *fifo = (r->FFA1R & bit) ? 1u : 0u;
        *fmi = number + (list && idreg != fr1 ? 1u : 0u);
        return 1;
      }
    }
    number += per_bank; /* 16-bit banks are not modelled: they never match */
  }
  return 0;
}

int bxcan_model_deliver(bxcan_model *m, uint32_t id, int extended, int rtr, uint8_t dlc,
                        const uint8_t *data) {
  uint32_t idreg =
      extended ? ((id << BXCAN_IR_EXID_SHIFT) | BXCAN_IR_IDE) : (id << BXCAN_IR_STID_SHIFT);
  idreg |= rtr ? BXCAN_IR_RTR : 0u;
  unsigned fifo = 0u, fmi = 0u;
  if (!filter_match(m, idreg, &fifo, &fmi) || fifo != 0u) {
    return 0;
  }
  model_frame f;
  f.rir = idreg;
  f.rdtr = ((uint32_t)fmi << 8) | (dlc & 0xFu);
  uint8_t b[8] = {0};
  memcpy(b, data, dlc > 8u ? 8u : dlc);
  f.rdlr = (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
  f.rdhr = (uint32_t)b[4] | ((uint32_t)b[5] << 8) | ((uint32_t)b[6] << 16) | ((uint32_t)b[7] << 24);
  if (m->fifo_n == MODEL_FIFO_DEPTH) {
    m->hw_rf0r |= BXCAN_RFR_FOVR;
    if (!(m->regs.MCR & BXCAN_MCR_RFLM)) {
      m->fifo[MODEL_FIFO_DEPTH - 1u] = f; /* not locked: the newest overwrites the last */
    }
    publish(m);
    return 0;
  }
  m->fifo[m->fifo_n++] = f;
  publish(m);
  return 1;
}

void bxcan_model_complete(bxcan_model *m, unsigned n, int ok) {
  if (n > 2u || (m->hw_tsr & BXCAN_TSR_TME(n))) {
    return;
  }
  m->hw_tsr |= BXCAN_TSR_RQCP(n) | BXCAN_TSR_TME(n) | (ok ? BXCAN_TSR_TXOK(n) : BXCAN_TSR_TERR(n));
  m->regs.tx[n].TIR &= ~BXCAN_IR_TXRQ;
  publish(m);
}

void bxcan_model_set_errors(bxcan_model *m, uint8_t tec, uint8_t rec, uint8_t lec) {
  uint32_t esr = ((uint32_t)tec << BXCAN_ESR_TEC_SHIFT) | ((uint32_t)rec << BXCAN_ESR_REC_SHIFT) |
                 ((uint32_t)(lec & 7u) << BXCAN_ESR_LEC_SHIFT);
  if (tec >= 96u || rec >= 96u) {
    esr |= BXCAN_ESR_EWGF;
  }
  if (tec > 127u || rec > 127u) {
    esr |= BXCAN_ESR_EPVF;
  }
  m->hw_esr = (m->hw_esr & BXCAN_ESR_BOFF) | esr;
  publish(m);
}

void bxcan_model_bus_off(bxcan_model *m) {
  m->hw_esr = (0xFFu << BXCAN_ESR_TEC_SHIFT) | BXCAN_ESR_BOFF | BXCAN_ESR_EPVF | BXCAN_ESR_EWGF |
              (m->hw_esr & BXCAN_ESR_LEC_MASK);
  m->recovery_armed = m->recovery_ready = 0;
  publish(m);
}

void bxcan_model_bus_idle(bxcan_model *m) {
  if (!(m->hw_esr & BXCAN_ESR_BOFF)) {
    return;
  }
  if ((m->regs.MCR & BXCAN_MCR_ABOM) || m->recovery_ready) {
    m->hw_esr &= BXCAN_ESR_LEC_MASK; /* counters back to 0, error-active */
    m->recovery_armed = m->recovery_ready = 0;
    publish(m);
  }
}
