/*
 * bxcan.h - driver of the STM32F4 bxCAN controller (RM0090 chapter 32),
 * classic CAN, standard and extended identifiers; polled, or with
 * interrupt-driven software rings (below).
 *
 * Every register access goes through the base pointer in bxcan.regs, so the
 * host tests (tests/stm32/) run this same code against a struct that models
 * the peripheral.  On the MCU, regs = BXCAN1 (0x40006400).
 *
 * What it uses of the hardware:
 *   - initialisation mode (MCR.INRQ / MSR.INAK) for bit timing and options;
 *     every wait for the hardware is bounded (bxcan.wait_limit polls), so a
 *     missing or unclocked peripheral (as under qemu, which does not model
 *     bxCAN) gives BXCAN_ERR_TIMEOUT instead of a hang;
 *   - 32-bit identifier/mask filters in banks 0..13 (CAN1's share when
 *     CAN2SB keeps its reset value 14), all assigned to FIFO0;
 *   - the three transmit mailboxes, in request order (MCR.TXFP = 1: the node's
 *     own status frames then leave in the order their sequence counters were
 *     assigned), the empty one chosen from TSR.CODE;
 *   - FIFO0 reception (three-deep), one frame per bxcan_receive() call,
 *     released with RF0R.RFOM0; overruns (FOVR0) counted and cleared;
 *   - the error status ESR: TEC, REC, last error code, warning, passive and
 *     bus-off, sampled by bxcan_poll();
 *   - optionally (bxcan_irq_enable) interrupt-driven queues: a receive ring
 *     filled from FIFO0 by bxcan_isr_rx0() and a transmit ring drained into
 *     the mailboxes by bxcan_isr_tx(), because the hardware holds only three
 *     frames each way: at 1 Mbit/s a frame takes about 0.13 ms, so one 1 kHz
 *     tick can receive more than three, and the core sends up to a dozen
 *     frames in one tick (heartbeat group plus telemetry);
 *   - bus-off recovery either by the hardware (MCR.ABOM = 1, the default) or
 *     by software: with ABOM = 0, bxcan_poll() leaves bus-off by requesting
 *     and leaving initialisation mode after a hold-off of
 *     bxcan_config.recovery_holdoff polls (RM0090 32.7.6: the controller then
 *     waits for 128 x 11 recessive bits itself).
 *
 * Contexts: without interrupts, one caller (the control loop) owns a bxcan.
 * With them, the rings are single-producer single-consumer: the thread calls
 * bxcan_enqueue / bxcan_dequeue / bxcan_poll, the CAN interrupts call
 * bxcan_isr_tx / bxcan_isr_rx0, and nothing else.
 */
#ifndef STM32F405_BXCAN_H
#define STM32F405_BXCAN_H

#include <stddef.h>
#include <stdint.h>

/* ---- Register map (RM0090 32.9.5) ---------------------------------------- */
typedef struct bxcan_tx_mailbox {
  volatile uint32_t TIR;  /**< identifier, IDE, RTR, TXRQ */
  volatile uint32_t TDTR; /**< DLC, TGT, time stamp */
  volatile uint32_t TDLR; /**< data bytes 0-3 (byte 0 in bits 7:0) */
  volatile uint32_t TDHR; /**< data bytes 4-7 */
} bxcan_tx_mailbox;

typedef struct bxcan_rx_mailbox {
  volatile uint32_t RIR;  /**< identifier, IDE, RTR */
  volatile uint32_t RDTR; /**< DLC, filter match index, time stamp */
  volatile uint32_t RDLR;
  volatile uint32_t RDHR;
} bxcan_rx_mailbox;

typedef struct bxcan_filter_bank {
  volatile uint32_t FR1; /**< identifier (mask mode) */
  volatile uint32_t FR2; /**< mask (mask mode) */
} bxcan_filter_bank;

typedef struct bxcan_regs {
  volatile uint32_t MCR;  /**< 0x000 master control */
  volatile uint32_t MSR;  /**< 0x004 master status */
  volatile uint32_t TSR;  /**< 0x008 transmit status */
  volatile uint32_t RF0R; /**< 0x00C receive FIFO 0 */
  volatile uint32_t RF1R; /**< 0x010 receive FIFO 1 */
  volatile uint32_t IER;  /**< 0x014 interrupt enable */
  volatile uint32_t ESR;  /**< 0x018 error status */
  volatile uint32_t BTR;  /**< 0x01C bit timing */
  uint32_t reserved0[88]; /* 0x020 - 0x17F */
  bxcan_tx_mailbox tx[3]; /**< 0x180 */
  bxcan_rx_mailbox rx[2]; /**< 0x1B0: FIFO0, FIFO1 output mailboxes */
  uint32_t reserved1[12]; /* 0x1D0 - 0x1FF */
  volatile uint32_t FMR;  /**< 0x200 filter master */
  volatile uint32_t FM1R; /**< 0x204 filter mode (0 = mask) */
  uint32_t reserved2;
  volatile uint32_t FS1R; /**< 0x20C filter scale (1 = 32-bit) */
  uint32_t reserved3;
  volatile uint32_t FFA1R; /**< 0x214 FIFO assignment (0 = FIFO0) */
  uint32_t reserved4;
  volatile uint32_t FA1R;       /**< 0x21C filter activation */
  uint32_t reserved5[8];        /* 0x220 - 0x23F */
  bxcan_filter_bank filter[28]; /**< 0x240 */
} bxcan_regs;

/* MCR */
#define BXCAN_MCR_INRQ (1u << 0)
#define BXCAN_MCR_SLEEP (1u << 1)
#define BXCAN_MCR_TXFP (1u << 2)
#define BXCAN_MCR_RFLM (1u << 3)
#define BXCAN_MCR_NART (1u << 4)
#define BXCAN_MCR_AWUM (1u << 5)
#define BXCAN_MCR_ABOM (1u << 6)
#define BXCAN_MCR_TTCM (1u << 7)
#define BXCAN_MCR_RESET (1u << 15)
#define BXCAN_MCR_DBF (1u << 16)
/* MSR */
#define BXCAN_MSR_INAK (1u << 0)
#define BXCAN_MSR_SLAK (1u << 1)
#define BXCAN_MSR_ERRI (1u << 2)
/* TSR: per mailbox n, the status bits are at 8 n + (0 RQCP, 1 TXOK, 2 ALST, 3 TERR, 7 ABRQ) */
#define BXCAN_TSR_RQCP(n) (1u << (8u * (n)))
#define BXCAN_TSR_TXOK(n) (1u << (8u * (n) + 1u))
#define BXCAN_TSR_ALST(n) (1u << (8u * (n) + 2u))
#define BXCAN_TSR_TERR(n) (1u << (8u * (n) + 3u))
#define BXCAN_TSR_ABRQ(n) (1u << (8u * (n) + 7u))
#define BXCAN_TSR_CODE_SHIFT 24u
#define BXCAN_TSR_TME(n) (1u << (26u + (n)))
#define BXCAN_TSR_TME_ALL (BXCAN_TSR_TME(0) | BXCAN_TSR_TME(1) | BXCAN_TSR_TME(2))
/* RF0R */
#define BXCAN_RFR_FMP_MASK 0x3u
#define BXCAN_RFR_FULL (1u << 3)
#define BXCAN_RFR_FOVR (1u << 4)
#define BXCAN_RFR_RFOM (1u << 5)
/* ESR */
#define BXCAN_ESR_EWGF (1u << 0)
#define BXCAN_ESR_EPVF (1u << 1)
#define BXCAN_ESR_BOFF (1u << 2)
#define BXCAN_ESR_LEC_SHIFT 4u
#define BXCAN_ESR_LEC_MASK (7u << 4)
#define BXCAN_ESR_TEC_SHIFT 16u
#define BXCAN_ESR_REC_SHIFT 24u
/* BTR */
#define BXCAN_BTR_LBKM (1u << 30)
#define BXCAN_BTR_SILM (1u << 31)
/* TIR / RIR */
#define BXCAN_IR_TXRQ (1u << 0)
#define BXCAN_IR_RTR (1u << 1)
#define BXCAN_IR_IDE (1u << 2)
#define BXCAN_IR_STID_SHIFT 21u
#define BXCAN_IR_EXID_SHIFT 3u
/* IER */
#define BXCAN_IER_TMEIE (1u << 0)  /* transmit mailbox empty (an RQCP bit set) */
#define BXCAN_IER_FMPIE0 (1u << 1) /* FIFO0 message pending */
/* FMR */
#define BXCAN_FMR_FINIT (1u << 0)

/** Number of filter banks CAN1 owns with CAN2SB at its reset value. */
#define BXCAN_FILTER_BANKS 14u

/* ---- Driver -------------------------------------------------------------- */

/** A classic CAN frame. */
typedef struct bxcan_frame {
  uint32_t id;      /**< 11-bit (standard) or 29-bit (extended) identifier */
  uint8_t extended; /**< 1: 29-bit identifier */
  uint8_t rtr;      /**< 1: remote frame (no data) */
  uint8_t dlc;      /**< 0..8 */
  uint8_t data[8];
} bxcan_frame;

typedef enum bxcan_status {
  BXCAN_OK = 0,
  BXCAN_ERR_TIMEOUT = 1, /**< the hardware did not acknowledge within wait_limit polls */
  BXCAN_ERR_TIMING = 2,  /**< no bit timing gives exactly that bit rate from that clock */
  BXCAN_ERR_ARG = 3,     /**< an argument is out of range (id, dlc, bank, NULL) */
  BXCAN_ERR_BUSY = 4,    /**< all three transmit mailboxes are pending */
  BXCAN_ERR_BUS_OFF = 5, /**< the controller is bus-off; nothing was queued */
  BXCAN_ERR_EMPTY = 6    /**< no frame waiting in FIFO0 */
} bxcan_status;

/** Static English name of a status. */
const char *bxcan_status_name(bxcan_status s);

/** Depth of each software ring (a power of two). */
#define BXCAN_RING_LEN 32u

/** A single-producer single-consumer ring of frames: head and tail run
 *  freely (modulo 2^32); the count is head - tail. */
typedef struct bxcan_ring {
  bxcan_frame f[BXCAN_RING_LEN];
  volatile uint32_t head; /**< written by the producer only */
  volatile uint32_t tail; /**< written by the consumer only */
} bxcan_ring;

/** Bus-off recovery policy. */
typedef enum bxcan_recovery {
  BXCAN_RECOVERY_AUTO = 0,    /**< MCR.ABOM = 1: the hardware leaves bus-off by itself */
  BXCAN_RECOVERY_SOFTWARE = 1 /**< ABOM = 0: bxcan_poll() restarts after a hold-off */
} bxcan_recovery;

typedef struct bxcan_config {
  uint32_t pclk_hz;        /**< APB1 clock feeding the controller (42 MHz at 168 MHz SYSCLK) */
  uint32_t bitrate;        /**< bit/s, e.g. 1000000 */
  bxcan_recovery recovery; /**< bus-off policy */
  uint32_t
      recovery_holdoff; /**< software recovery: bxcan_poll() calls in bus-off before restart, >= 1 */
  uint8_t loopback;     /**< 1: BTR.LBKM (self-test without a bus) */
  uint8_t silent;       /**< 1: BTR.SILM (listen only) */
} bxcan_config;

/** Bit timing (in time quanta; RM0090 32.7.7): bit = (1 + ts1 + ts2) tq,
 *  tq = prescaler / pclk, sample point after 1 + ts1 quanta. */
typedef struct bxcan_timing {
  uint32_t prescaler; /**< 1..1024 */
  uint32_t ts1;       /**< 1..16 */
  uint32_t ts2;       /**< 1..8 */
  uint32_t sjw;       /**< 1..4, at most ts2 */
} bxcan_timing;

/** Counters kept by the driver: monotonic, wrapping at 2^32 (take deltas),
 *  except rx_overrun and rx_dropped, which saturate at 2^32 - 1 so that
 *  bxcan_rx_lost(), a total of lost frames, never goes down. */
typedef struct bxcan_stats {
  uint32_t tx_queued;  /**< frames placed in a mailbox */
  uint32_t tx_ok;      /**< transmissions completed (TSR.TXOK) */
  uint32_t tx_failed;  /**< completed without success (arbitration lost with NART, error, abort) */
  uint32_t tx_busy;    /**< bxcan_send() refused: all mailboxes pending */
  uint32_t rx_frames;  /**< frames taken from FIFO0 */
  uint32_t rx_overrun; /**< FIFO0 overruns (a frame was lost); saturates */
  uint32_t bus_errors; /**< new last-error codes seen (stuff, form, ack, bit, CRC) */
  uint32_t bus_off;    /**< entries into bus-off */
  uint32_t recoveries; /**< software restarts after bus-off */
  uint32_t timeouts;   /**< hardware waits that hit wait_limit */
  uint32_t tx_dropped; /**< bxcan_enqueue() refused: transmit ring full */
  uint32_t rx_dropped; /**< frames taken from FIFO0 by the interrupt with the receive ring full;
                             saturates */
} bxcan_stats;

/** Error state from ESR as of the last bxcan_poll(). */
typedef struct bxcan_error_state {
  uint8_t tec;     /**< transmit error counter */
  uint8_t rec;     /**< receive error counter */
  uint8_t lec;     /**< last error code 0..7 (7: none since the last poll) */
  uint8_t warning; /**< a counter >= 96 */
  uint8_t passive; /**< a counter > 127 */
  uint8_t bus_off; /**< TEC > 255 */
} bxcan_error_state;

typedef struct bxcan {
  bxcan_regs *regs;    /**< peripheral (or model) base */
  uint32_t wait_limit; /**< polls of MSR before BXCAN_ERR_TIMEOUT, >= 1 */
  /** Called after every register write that the hardware acts on and at each
   *  poll of a wait: NULL on the MCU; the host tests' register model uses it
   *  to play the hardware's part. */
  void (*sync)(void *ctx);
  void *sync_ctx;
  bxcan_config config;
  bxcan_stats stats;
  bxcan_error_state err;
  uint32_t off_polls; /**< consecutive polls seen in bus-off (software recovery) */
  uint8_t running;    /**< 1 after a successful bxcan_init() */
  uint8_t irq_mode;   /**< 1 after bxcan_irq_enable(): the rings are in use */
  bxcan_ring rxq;     /**< FIFO0 -> bxcan_dequeue (interrupt mode) */
  bxcan_ring txq;     /**< bxcan_enqueue -> mailboxes (interrupt mode) */
} bxcan;

/** Bit timing for a clock and bit rate with the sample point nearest 87.5 %
 *  (CiA 301's recommendation), preferring more quanta per bit on ties.
 *  BXCAN_ERR_TIMING if pclk_hz is not an integer multiple of bitrate times
 *  some 8..25 quanta. */
bxcan_status bxcan_compute_timing(uint32_t pclk_hz, uint32_t bitrate, bxcan_timing *t);

/** BTR value of a timing (without LBKM/SILM). */
uint32_t bxcan_btr(const bxcan_timing *t);

/** Set up dev for regs with default options (wait_limit 100000, no sync). */
void bxcan_attach(bxcan *dev, bxcan_regs *regs);

/** Reset the controller (MCR.RESET), enter initialisation mode, program the
 *  bit timing and options (TXFP, ABOM per policy, no TTCM, no NART, no sleep),
 *  accept nothing (all filters off), and stay in initialisation mode: add
 *  filters with bxcan_filter(), then bxcan_start(). */
bxcan_status bxcan_init(bxcan *dev, const bxcan_config *cfg);

/** Filter bank (0..13) in 32-bit identifier/mask mode to FIFO0: a frame is
 *  accepted when (frame id & mask) == (id & mask) and its IDE equals
 *  extended; remote frames are never accepted.  May be called in any mode
 *  (the filter block has its own initialisation bit). */
bxcan_status bxcan_filter(bxcan *dev, uint32_t bank, uint32_t id, uint32_t mask, uint8_t extended);

/** Deactivate one filter bank. */
bxcan_status bxcan_filter_off(bxcan *dev, uint32_t bank);

/** Leave initialisation mode (join the bus after 11 recessive bits). */
bxcan_status bxcan_start(bxcan *dev);

/** Queue a frame in an empty transmit mailbox.  BXCAN_ERR_BUSY (counted in
 *  tx_busy) when all three are pending, BXCAN_ERR_BUS_OFF while bus-off,
 *  BXCAN_ERR_ARG for an identifier or DLC out of range.  *mailbox (may be
 *  NULL) receives the mailbox used. */
bxcan_status bxcan_send(bxcan *dev, const bxcan_frame *f, uint32_t *mailbox);

/** Take the oldest frame from FIFO0 and release its mailbox.
 *  BXCAN_ERR_EMPTY when there is none.  An overrun flag is counted and
 *  cleared first. */
bxcan_status bxcan_receive(bxcan *dev, bxcan_frame *f);

/** Once per control tick: account finished transmissions (TXOK or failure,
 *  clearing RQCP; left to bxcan_isr_tx in interrupt mode), sample ESR into dev->err, count new bus errors and
 *  bus-off entries, and run software bus-off recovery when so configured.
 *  Returns BXCAN_ERR_BUS_OFF while the controller is bus-off. */
bxcan_status bxcan_poll(bxcan *dev);

/** Switch to interrupt-driven queues: IER = TMEIE | FMPIE0 (the port
 *  enables the CAN1_TX and CAN1_RX0 lines in the NVIC).  From then on use
 *  bxcan_enqueue/bxcan_dequeue, not bxcan_send/bxcan_receive. */
void bxcan_irq_enable(bxcan *dev);

/** Thread side: put a frame in the transmit ring (validated as bxcan_send
 *  does).  BXCAN_ERR_BUSY (counted in tx_dropped) when the ring is full,
 *  BXCAN_ERR_BUS_OFF while bus-off.  The caller then triggers the transmit
 *  interrupt (or calls bxcan_isr_tx) so that an idle mailbox starts. */
bxcan_status bxcan_enqueue(bxcan *dev, const bxcan_frame *f);

/** Thread side: take the oldest frame from the receive ring, or
 *  BXCAN_ERR_EMPTY. */
bxcan_status bxcan_dequeue(bxcan *dev, bxcan_frame *f);

/** Transmit interrupt: account finished transmissions (clearing RQCP, which
 *  ends the interrupt request), then move frames from the ring into every
 *  empty mailbox, in order. */
void bxcan_isr_tx(bxcan *dev);

/** FIFO0 interrupt: move every pending frame into the receive ring
 *  (releasing the hardware FIFO; with the ring full the frame is counted in
 *  rx_dropped). */
void bxcan_isr_rx0(bxcan *dev);

/** Received frames lost before the thread saw them: FIFO0 overruns plus
 *  receive-ring drops, saturating at 2^32 - 1 (each term may be near it).
 *  Never goes down: the port's fw_bus_status.rx_lost, whose increments the
 *  core reports as overruns.  0 for a NULL dev. */
uint32_t bxcan_rx_lost(const bxcan *dev);

/** Frames waiting in the transmit ring. */
uint32_t bxcan_tx_pending(const bxcan *dev);

/** Number of transmit mailboxes currently empty (0..3). */
uint32_t bxcan_tx_free(const bxcan *dev);

#endif /* STM32F405_BXCAN_H */
