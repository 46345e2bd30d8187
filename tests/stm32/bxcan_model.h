/*
 * bxcan_model.h - a behavioural model of the STM32F4 bxCAN registers
 * (RM0090 chapter 32) for host tests of firmware/port/stm32f405/bxcan.c.
 *
 * The driver reads and writes a bxcan_regs struct through its base pointer;
 * after each write the hardware would act on (and at each poll of a wait) it
 * calls its sync hook, which is bxcan_model_sync() here.  The model then
 * plays the hardware's part:
 *   - MCR.RESET: registers to their reset values, sleep mode;
 *   - MCR.INRQ / SLEEP -> MSR.INAK / SLAK (unless the model is "dead");
 *   - TIR.TXRQ in an empty mailbox: the mailbox becomes pending (TME = 0) and
 *     the frame is recorded; bxcan_model_complete() finishes it (TXOK or not);
 *   - write-1-to-clear bits of TSR (RQCP, which also clears TXOK/ALST/TERR),
 *     RF0R (FULL, FOVR) and ESR.LEC writes;
 *   - RF0R.RFOM0: the oldest frame leaves FIFO0;
 *   - acceptance filtering of delivered frames by the programmed banks
 *     (32-bit identifier/mask and identifier-list modes, FIFO assignment);
 *   - error state and bus-off, with recovery by ABOM or by the software's
 *     init-mode request, completed by bxcan_model_bus_idle() (the 128 x 11
 *     recessive bits).
 * It also counts rule violations the hardware would punish silently:
 * filter registers changed without FMR.FINIT or while the bank is active,
 * BTR changed outside initialisation mode, a mailbox written while pending.
 */
#ifndef BXCAN_MODEL_H
#define BXCAN_MODEL_H

#include <stdint.h>

#include "bxcan.h"

#define MODEL_FIFO_DEPTH 3u
#define MODEL_TX_LOG 32u

typedef struct model_frame {
  uint32_t rir, rdtr, rdlr, rdhr; /* as the receive mailbox shows it (FMI filled in) */
} model_frame;

typedef struct bxcan_model {
  bxcan_regs regs;
  /* hardware-side state, republished into regs at each sync */
  uint32_t hw_tsr, hw_rf0r, hw_esr, hw_msr;
  model_frame fifo[MODEL_FIFO_DEPTH];
  unsigned fifo_n;
  /* shadows to detect writes and rule violations */
  bxcan_regs shadow;
  uint32_t prev_fmr;
  /* test knobs and observations */
  int dead;              /* 1: never acknowledge INRQ/SLEEP */
  int prefer_highest;    /* 1: TSR.CODE names the highest-numbered empty mailbox (RM0090 only
                             says "the next free"; the driver must follow CODE) */
  unsigned syncs;        /* sync calls */
  unsigned resets;       /* MCR.RESET seen */
  unsigned init_entries; /* transitions into initialisation mode */
  unsigned init_exits;
  unsigned violations;              /* rule violations (see above) */
  unsigned aborted;                 /* ABRQ requests */
  uint32_t tx_log[MODEL_TX_LOG][4]; /* TIR, TDTR, TDLR, TDHR of each transmitted frame */
  unsigned tx_log_mailbox[MODEL_TX_LOG];
  unsigned tx_n;
  int recovery_armed; /* bus-off and the software has requested init mode (ABOM = 0) */
  int recovery_ready; /* ... and left it again: the bus-idle sequence may complete */
} bxcan_model;

/** Power-on state (reset values of RM0090 32.9). */
void bxcan_model_init(bxcan_model *m);

/** The driver's sync hook (ctx = the model). */
void bxcan_model_sync(void *ctx);

/** A frame arrives from the bus: filtered, then into FIFO0 (or FIFO1,
 *  counted as rejected here since the driver uses FIFO0 only), or lost with
 *  FOVR0 when FIFO0 is full.  Returns 1 if it entered FIFO0. */
int bxcan_model_deliver(bxcan_model *m, uint32_t id, int extended, int rtr, uint8_t dlc,
                        const uint8_t *data);

/** Finish the transmission pending in mailbox n, successfully or not
 *  (ok = 0: TERR, the frame was not acknowledged). */
void bxcan_model_complete(bxcan_model *m, unsigned n, int ok);

/** Set the error counters and flags (ESR) as the hardware would. */
void bxcan_model_set_errors(bxcan_model *m, uint8_t tec, uint8_t rec, uint8_t lec);

/** The controller goes bus-off (TEC > 255). */
void bxcan_model_bus_off(bxcan_model *m);

/** 128 x 11 recessive bits observed: bus-off ends if ABOM is set or the
 *  software has requested init mode and left it since going bus-off. */
void bxcan_model_bus_idle(bxcan_model *m);

#endif
