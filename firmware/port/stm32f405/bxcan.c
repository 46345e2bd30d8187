/*
 * bxcan.c - bxCAN driver (see bxcan.h; register semantics from RM0090 32.9).
 *
 * Notes on the hardware that shaped the code:
 *   - TSR, RF0R and MSR hold "rc_w1" bits (cleared by writing 1), so status is
 *     acknowledged by writing only the bits meant, never by read-modify-write.
 *   - Filters may only be changed with FMR.FINIT = 1 and a bank's FA1R bit
 *     clear; FINIT stops reception on the whole filter block meanwhile.
 *   - LEC is software-writable: after reading it the driver writes 7 ("set by
 *     software") so that the next poll sees only errors that happened since.
 */
#include "bxcan.h"

#include <string.h>

_Static_assert(offsetof(bxcan_regs, BTR) == 0x01Cu, "BTR offset");
_Static_assert(offsetof(bxcan_regs, tx) == 0x180u, "TX mailbox offset");
_Static_assert(offsetof(bxcan_regs, rx) == 0x1B0u, "RX mailbox offset");
_Static_assert(offsetof(bxcan_regs, FMR) == 0x200u, "FMR offset");
_Static_assert(offsetof(bxcan_regs, FS1R) == 0x20Cu, "FS1R offset");
_Static_assert(offsetof(bxcan_regs, FFA1R) == 0x214u, "FFA1R offset");
_Static_assert(offsetof(bxcan_regs, FA1R) == 0x21Cu, "FA1R offset");
_Static_assert(offsetof(bxcan_regs, filter) == 0x240u, "filter bank offset");
_Static_assert(sizeof(bxcan_regs) == 0x320u, "register block size");

/* Keeps the compiler from moving ring accesses across an index update (the
 * Cortex-M4 is in order and single core: no hardware barrier is needed). */
#define RING_BARRIER() __asm__ __volatile__("" ::: "memory")

#define STD_ID_MAX 0x7FFu
#define EXT_ID_MAX 0x1FFFFFFFu
#define LEC_NONE 7u

const char *bxcan_status_name(bxcan_status s) {
  switch (s) {
  case BXCAN_OK: return "ok";
  case BXCAN_ERR_TIMEOUT: return "hardware did not respond";
  case BXCAN_ERR_TIMING: return "no exact bit timing for this clock";
  case BXCAN_ERR_ARG: return "argument out of range";
  case BXCAN_ERR_BUSY: return "all transmit mailboxes pending";
  case BXCAN_ERR_BUS_OFF: return "bus-off";
  case BXCAN_ERR_EMPTY: return "no frame received";
  }
  return "unknown status";
}

/* The loss counters stop at the top: a total derived from them must never
 * go down (bxcan_rx_lost). */
static void count_saturating(uint32_t *n) {
  if (*n != 0xFFFFFFFFu) {
    ++*n;
  }
}

static void sync(bxcan *dev) {
  if (dev->sync != NULL) {
    dev->sync(dev->sync_ctx);
  }
}

/* Poll MSR until (MSR & mask) == want, at most wait_limit times. */
static bxcan_status wait_msr(bxcan *dev, uint32_t mask, uint32_t want) {
  for (uint32_t i = 0; i < dev->wait_limit; ++i) {
    if ((dev->regs->MSR & mask) == want) {
      return BXCAN_OK;
    }
    sync(dev);
  }
  if ((dev->regs->MSR & mask) == want) {
    return BXCAN_OK;
  }
  dev->stats.timeouts++;
  return BXCAN_ERR_TIMEOUT;
}

static bxcan_status enter_init(bxcan *dev) {
  bxcan_regs *r = dev->regs;
  r->MCR = (r->MCR & ~BXCAN_MCR_SLEEP) | BXCAN_MCR_INRQ;
  sync(dev);
  return wait_msr(dev, BXCAN_MSR_INAK | BXCAN_MSR_SLAK, BXCAN_MSR_INAK);
}

static bxcan_status leave_init(bxcan *dev) {
  bxcan_regs *r = dev->regs;
  r->MCR &= ~(BXCAN_MCR_INRQ | BXCAN_MCR_SLEEP);
  sync(dev);
  return wait_msr(dev, BXCAN_MSR_INAK | BXCAN_MSR_SLAK, 0u);
}

bxcan_status bxcan_compute_timing(uint32_t pclk_hz, uint32_t bitrate, bxcan_timing *t) {
  if (t == NULL || bitrate == 0u || pclk_hz == 0u) {
    return BXCAN_ERR_ARG;
  }
  uint32_t best_err = UINT32_MAX; /* |sample point - 87.5 %| in 1/1000 */
  bxcan_timing best = {0u, 0u, 0u, 0u};
  for (uint32_t n = 25u; n >= 8u; --n) {
    uint64_t per_bit = (uint64_t)bitrate * n;
    if (pclk_hz % per_bit != 0u) {
      continue;
    }
    uint32_t pre = (uint32_t)(pclk_hz / per_bit);
    if (pre < 1u || pre > 1024u) {
      continue;
    }
    /* 1 + ts1 = round(0.875 n), within the segment limits. */
    uint32_t before = (875u * n + 500u) / 1000u;
    uint32_t ts1 = before - 1u;
    ts1 = ts1 > 16u ? 16u : ts1;
    uint32_t ts2 = n - 1u - ts1;
    if (ts2 > 8u) {
      ts2 = 8u;
      ts1 = n - 1u - ts2;
    }
    if (ts1 < 1u || ts1 > 16u || ts2 < 1u) {
      continue;
    }
    uint32_t sp = (1000u * (1u + ts1)) / n;
    uint32_t err = sp > 875u ? sp - 875u : 875u - sp;
    if (err < best_err) {
      best_err = err;
      best.prescaler = pre;
      best.ts1 = ts1;
      best.ts2 = ts2;
      best.sjw = ts2 < 4u ? ts2 : 4u;
    }
  }
  if (best_err == UINT32_MAX) {
    return BXCAN_ERR_TIMING;
  }
  *t = best;
  return BXCAN_OK;
}

uint32_t bxcan_btr(const bxcan_timing *t) {
  return ((t->sjw - 1u) << 24) | ((t->ts2 - 1u) << 20) | ((t->ts1 - 1u) << 16) |
         (t->prescaler - 1u);
}

void bxcan_attach(bxcan *dev, bxcan_regs *regs) {
  memset(dev, 0, sizeof *dev);
  dev->regs = regs;
  dev->wait_limit = 100000u;
  dev->err.lec = LEC_NONE;
}

bxcan_status bxcan_init(bxcan *dev, const bxcan_config *cfg) {
  if (dev == NULL || dev->regs == NULL || cfg == NULL || dev->wait_limit == 0u ||
      (cfg->recovery != BXCAN_RECOVERY_AUTO && cfg->recovery != BXCAN_RECOVERY_SOFTWARE) ||
      (cfg->recovery == BXCAN_RECOVERY_SOFTWARE && cfg->recovery_holdoff == 0u)) {
    return BXCAN_ERR_ARG;
  }
  bxcan_timing t;
  bxcan_status st = bxcan_compute_timing(cfg->pclk_hz, cfg->bitrate, &t);
  if (st != BXCAN_OK) {
    return st;
  }
  bxcan_regs *r = dev->regs;
  dev->running = 0u;
  dev->config = *cfg;
  dev->off_polls = 0u;

  /* A master reset puts every register at its reset value and the
   * controller into sleep mode; RESET reads back 0 when done. */
  r->MCR = BXCAN_MCR_RESET;
  sync(dev);
  st = enter_init(dev);
  if (st != BXCAN_OK) {
    return st;
  }
  uint32_t mcr = BXCAN_MCR_INRQ | BXCAN_MCR_TXFP;
  if (cfg->recovery == BXCAN_RECOVERY_AUTO) {
    mcr |= BXCAN_MCR_ABOM;
  }
  r->MCR = mcr; /* no TTCM, no AWUM, no NART (retransmit), no RFLM (newest wins), DBF off */
  sync(dev);
  uint32_t btr = bxcan_btr(&t);
  btr |= cfg->loopback ? BXCAN_BTR_LBKM : 0u;
  btr |= cfg->silent ? BXCAN_BTR_SILM : 0u;
  r->BTR = btr;
  r->IER = 0u; /* polled until bxcan_irq_enable() */
  dev->irq_mode = 0u;

  /* Accept nothing until filters are added. */
  r->FMR |= BXCAN_FMR_FINIT;
  sync(dev);
  r->FA1R &= ~((1u << BXCAN_FILTER_BANKS) - 1u);
  r->FMR &= ~BXCAN_FMR_FINIT;
  sync(dev);

  /* Clear stale status: ESR's LEC to "none", completed requests, overrun. */
  r->ESR = LEC_NONE << BXCAN_ESR_LEC_SHIFT;
  r->TSR = BXCAN_TSR_RQCP(0) | BXCAN_TSR_RQCP(1) | BXCAN_TSR_RQCP(2);
  r->RF0R = BXCAN_RFR_FOVR | BXCAN_RFR_FULL;
  sync(dev);
  dev->err.lec = LEC_NONE;
  return BXCAN_OK;
}

bxcan_status bxcan_filter(bxcan *dev, uint32_t bank, uint32_t id, uint32_t mask, uint8_t extended) {
  if (dev == NULL || bank >= BXCAN_FILTER_BANKS || (extended != 0u && extended != 1u)) {
    return BXCAN_ERR_ARG;
  }
  uint32_t max = extended ? EXT_ID_MAX : STD_ID_MAX;
  if (id > max || mask > max) {
    return BXCAN_ERR_ARG;
  }
  bxcan_regs *r = dev->regs;
  uint32_t bit = 1u << bank;
  uint32_t fr1, fr2;
  if (extended) {
    fr1 = (id << BXCAN_IR_EXID_SHIFT) | BXCAN_IR_IDE;
    fr2 = (mask << BXCAN_IR_EXID_SHIFT);
  } else {
    fr1 = id << BXCAN_IR_STID_SHIFT;
    fr2 = mask << BXCAN_IR_STID_SHIFT;
  }
  fr2 |= BXCAN_IR_IDE | BXCAN_IR_RTR; /* IDE must match; RTR must be 0 (data frames only) */

  r->FMR |= BXCAN_FMR_FINIT;
  sync(dev);
  r->FA1R &= ~bit;
  r->FM1R &= ~bit;  /* identifier/mask mode */
  r->FS1R |= bit;   /* 32-bit scale */
  r->FFA1R &= ~bit; /* FIFO0 */
  r->filter[bank].FR1 = fr1;
  r->filter[bank].FR2 = fr2;
  r->FA1R |= bit;
  r->FMR &= ~BXCAN_FMR_FINIT;
  sync(dev);
  return BXCAN_OK;
}

bxcan_status bxcan_filter_off(bxcan *dev, uint32_t bank) {
  if (dev == NULL || bank >= BXCAN_FILTER_BANKS) {
    return BXCAN_ERR_ARG;
  }
  bxcan_regs *r = dev->regs;
  r->FMR |= BXCAN_FMR_FINIT;
  sync(dev);
  r->FA1R &= ~(1u << bank);
  r->FMR &= ~BXCAN_FMR_FINIT;
  sync(dev);
  return BXCAN_OK;
}

bxcan_status bxcan_start(bxcan *dev) {
  if (dev == NULL || dev->regs == NULL) {
    return BXCAN_ERR_ARG;
  }
  bxcan_status st = leave_init(dev);
  dev->running = (uint8_t)(st == BXCAN_OK);
  return st;
}

static uint32_t pack_bytes(const uint8_t *b) {
  return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

static void unpack_bytes(uint32_t w, uint8_t *b) {
  b[0] = (uint8_t)(w & 0xFFu);
  b[1] = (uint8_t)((w >> 8) & 0xFFu);
  b[2] = (uint8_t)((w >> 16) & 0xFFu);
  b[3] = (uint8_t)((w >> 24) & 0xFFu);
}

static int frame_ok(const bxcan_frame *f) {
  return f != NULL && f->dlc <= 8u && f->extended <= 1u && f->rtr <= 1u &&
         f->id <= (f->extended ? EXT_ID_MAX : STD_ID_MAX);
}

bxcan_status bxcan_send(bxcan *dev, const bxcan_frame *f, uint32_t *mailbox) {
  if (dev == NULL || !frame_ok(f)) {
    return BXCAN_ERR_ARG;
  }
  bxcan_regs *r = dev->regs;
  if ((r->ESR & BXCAN_ESR_BOFF) != 0u) {
    return BXCAN_ERR_BUS_OFF;
  }
  uint32_t tsr = r->TSR;
  if ((tsr & BXCAN_TSR_TME_ALL) == 0u) {
    dev->stats.tx_busy++;
    return BXCAN_ERR_BUSY;
  }
  /* CODE names the next empty mailbox when at least one is empty. */
  uint32_t n = (tsr >> BXCAN_TSR_CODE_SHIFT) & 3u;
  if (n > 2u || (tsr & BXCAN_TSR_TME(n)) == 0u) {
    /* Defensive: CODE inconsistent with TME; take the lowest empty one. */
    n = (tsr & BXCAN_TSR_TME(0)) ? 0u : (tsr & BXCAN_TSR_TME(1)) ? 1u : 2u;
  }
  bxcan_tx_mailbox *mb = &r->tx[n];
  uint32_t tir = f->extended ? ((f->id << BXCAN_IR_EXID_SHIFT) | BXCAN_IR_IDE)
                             : (f->id << BXCAN_IR_STID_SHIFT);
  tir |= f->rtr ? BXCAN_IR_RTR : 0u;
  mb->TIR = tir; /* TXRQ clear while the mailbox is filled */
  mb->TDTR = f->dlc;
  mb->TDLR = pack_bytes(&f->data[0]);
  mb->TDHR = pack_bytes(&f->data[4]);
  mb->TIR = tir | BXCAN_IR_TXRQ;
  sync(dev);
  dev->stats.tx_queued++;
  if (mailbox != NULL) {
    *mailbox = n;
  }
  return BXCAN_OK;
}

bxcan_status bxcan_receive(bxcan *dev, bxcan_frame *f) {
  if (dev == NULL || f == NULL) {
    return BXCAN_ERR_ARG;
  }
  bxcan_regs *r = dev->regs;
  uint32_t rf = r->RF0R;
  if ((rf & BXCAN_RFR_FOVR) != 0u) {
    count_saturating(&dev->stats.rx_overrun);
    r->RF0R = BXCAN_RFR_FOVR;
    sync(dev);
  }
  if ((rf & BXCAN_RFR_FMP_MASK) == 0u) {
    return BXCAN_ERR_EMPTY;
  }
  const bxcan_rx_mailbox *mb = &r->rx[0];
  uint32_t rir = mb->RIR;
  uint32_t rdtr = mb->RDTR;
  f->extended = (uint8_t)((rir & BXCAN_IR_IDE) != 0u);
  f->rtr = (uint8_t)((rir & BXCAN_IR_RTR) != 0u);
  f->id = f->extended ? (rir >> BXCAN_IR_EXID_SHIFT) & EXT_ID_MAX : (rir >> BXCAN_IR_STID_SHIFT);
  uint32_t dlc = rdtr & 0xFu;
  /* DLC codes 9..15 mean 8 bytes in classic CAN. */
  f->dlc = (uint8_t)(dlc > 8u ? 8u : dlc);
  unpack_bytes(mb->RDLR, &f->data[0]);
  unpack_bytes(mb->RDHR, &f->data[4]);
  r->RF0R = BXCAN_RFR_RFOM; /* release: the next frame (if any) moves to the output mailbox */
  sync(dev);
  dev->stats.rx_frames++;
  return BXCAN_OK;
}

static void account_tx(bxcan *dev) {
  bxcan_regs *r = dev->regs;
  uint32_t tsr = r->TSR;
  uint32_t ack = 0u;
  for (uint32_t n = 0; n < 3u; ++n) {
    if ((tsr & BXCAN_TSR_RQCP(n)) != 0u) {
      if ((tsr & BXCAN_TSR_TXOK(n)) != 0u) {
        dev->stats.tx_ok++;
      } else {
        dev->stats.tx_failed++;
      }
      ack |= BXCAN_TSR_RQCP(n); /* clears TXOK, ALST and TERR of that mailbox too */
    }
  }
  if (ack != 0u) {
    r->TSR = ack;
    sync(dev);
  }
}

static void sample_errors(bxcan *dev) {
  bxcan_regs *r = dev->regs;
  uint32_t esr = r->ESR;
  uint8_t was_off = dev->err.bus_off;
  dev->err.tec = (uint8_t)((esr >> BXCAN_ESR_TEC_SHIFT) & 0xFFu);
  dev->err.rec = (uint8_t)((esr >> BXCAN_ESR_REC_SHIFT) & 0xFFu);
  dev->err.lec = (uint8_t)((esr & BXCAN_ESR_LEC_MASK) >> BXCAN_ESR_LEC_SHIFT);
  dev->err.warning = (uint8_t)((esr & BXCAN_ESR_EWGF) != 0u);
  dev->err.passive = (uint8_t)((esr & BXCAN_ESR_EPVF) != 0u);
  dev->err.bus_off = (uint8_t)((esr & BXCAN_ESR_BOFF) != 0u);
  if (dev->err.lec != 0u && dev->err.lec != LEC_NONE) {
    dev->stats.bus_errors++;
    r->ESR = LEC_NONE << BXCAN_ESR_LEC_SHIFT; /* only LEC is writable */
    sync(dev);
  }
  if (dev->err.bus_off && !was_off) {
    dev->stats.bus_off++;
  }
}

bxcan_status bxcan_poll(bxcan *dev) {
  if (dev == NULL || dev->regs == NULL) {
    return BXCAN_ERR_ARG;
  }
  if (!dev->irq_mode) {
    account_tx(dev);
  }
  sample_errors(dev);
  if (!dev->err.bus_off) {
    dev->off_polls = 0u;
    return BXCAN_OK;
  }
  if (dev->config.recovery == BXCAN_RECOVERY_SOFTWARE) {
    dev->off_polls++;
    if (dev->off_polls >= dev->config.recovery_holdoff) {
      /* RM0090 32.7.6: with ABOM = 0, entering and leaving initialisation
       * mode starts the recovery (128 x 11 recessive bits). */
      dev->off_polls = 0u;
      dev->stats.recoveries++;
      bxcan_status st = enter_init(dev);
      if (st == BXCAN_OK) {
        st = leave_init(dev);
      }
      dev->running = (uint8_t)(st == BXCAN_OK);
    }
  }
  return BXCAN_ERR_BUS_OFF;
}

uint32_t bxcan_tx_free(const bxcan *dev) {
  uint32_t tsr = dev->regs->TSR;
  return ((tsr >> 26) & 1u) + ((tsr >> 27) & 1u) + ((tsr >> 28) & 1u);
}

void bxcan_irq_enable(bxcan *dev) {
  dev->rxq.head = dev->rxq.tail = 0u;
  dev->txq.head = dev->txq.tail = 0u;
  dev->irq_mode = 1u;
  RING_BARRIER();
  dev->regs->IER = BXCAN_IER_TMEIE | BXCAN_IER_FMPIE0;
}

bxcan_status bxcan_enqueue(bxcan *dev, const bxcan_frame *f) {
  if (dev == NULL || !frame_ok(f)) {
    return BXCAN_ERR_ARG;
  }
  if ((dev->regs->ESR & BXCAN_ESR_BOFF) != 0u) {
    return BXCAN_ERR_BUS_OFF;
  }
  uint32_t head = dev->txq.head;
  if (head - dev->txq.tail >= BXCAN_RING_LEN) {
    dev->stats.tx_dropped++;
    return BXCAN_ERR_BUSY;
  }
  dev->txq.f[head % BXCAN_RING_LEN] = *f;
  RING_BARRIER();
  dev->txq.head = head + 1u;
  return BXCAN_OK;
}

bxcan_status bxcan_dequeue(bxcan *dev, bxcan_frame *f) {
  if (dev == NULL || f == NULL) {
    return BXCAN_ERR_ARG;
  }
  uint32_t tail = dev->rxq.tail;
  if (dev->rxq.head == tail) {
    return BXCAN_ERR_EMPTY;
  }
  RING_BARRIER();
  *f = dev->rxq.f[tail % BXCAN_RING_LEN];
  RING_BARRIER();
  dev->rxq.tail = tail + 1u;
  return BXCAN_OK;
}

void bxcan_isr_tx(bxcan *dev) {
  account_tx(dev);
  /* At most three frames fit; the loop ends at the first refusal (all
   * mailboxes pending, or bus-off: the frames wait in the ring). */
  for (unsigned i = 0; i < 3u; ++i) {
    uint32_t tail = dev->txq.tail;
    if (dev->txq.head == tail) {
      return;
    }
    RING_BARRIER();
    uint32_t busy = dev->stats.tx_busy;
    if (bxcan_send(dev, &dev->txq.f[tail % BXCAN_RING_LEN], NULL) != BXCAN_OK) {
      dev->stats.tx_busy = busy; /* a full mailbox set is normal here, not a refusal */
      return;
    }
    RING_BARRIER();
    dev->txq.tail = tail + 1u;
  }
}

void bxcan_isr_rx0(bxcan *dev) {
  bxcan_frame f;
  /* FIFO0 holds three frames; one more may arrive while draining. */
  for (unsigned i = 0; i < 4u; ++i) {
    if (bxcan_receive(dev, &f) != BXCAN_OK) {
      return;
    }
    uint32_t head = dev->rxq.head;
    if (head - dev->rxq.tail >= BXCAN_RING_LEN) {
      count_saturating(&dev->stats.rx_dropped);
      continue;
    }
    dev->rxq.f[head % BXCAN_RING_LEN] = f;
    RING_BARRIER();
    dev->rxq.head = head + 1u;
  }
}

uint32_t bxcan_tx_pending(const bxcan *dev) { return dev->txq.head - dev->txq.tail; }

uint32_t bxcan_rx_lost(const bxcan *dev) {
  if (dev == NULL) {
    return 0u;
  }
  uint64_t sum = (uint64_t)dev->stats.rx_overrun + dev->stats.rx_dropped;
  return sum > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)sum;
}
