/*
 * iwdg_model.h - a behavioural model of the STM32F4 independent watchdog
 * (RM0090 chapter 19) for host tests of firmware/port/stm32f405/iwdg.c.
 *
 * The driver writes an iwdg_regs struct through its base pointer and calls
 * its sync hook, iwdg_model_sync() here, after each write and each poll.
 * The model then plays the hardware's part:
 *   - KR: 0xCCCC starts the counter (from 0xFFF, the reset value) and it
 *     cannot be stopped; 0x5555 unlocks PR and RLR; 0xAAAA reloads the
 *     counter from the effective RLR; any key but 0x5555 locks PR and RLR
 *     again; KR reads 0;
 *   - PR and RLR written while unlocked take effect update_syncs syncs
 *     later, SR.PVU / SR.RVU set until then (never with "stuck");
 *   - iwdg_model_lsi() advances the LSI clock: the counter steps down once
 *     every 4 << PR LSI cycles and, reaching 0, asserts the reset (counted,
 *     and the watchdog is off again, as after a real reset).
 * It counts rule violations the hardware would ignore silently: PR or RLR
 * written while locked (the write is undone) or while an update is still
 * under way.
 */
#ifndef IWDG_MODEL_H
#define IWDG_MODEL_H

#include <stdint.h>

#include "iwdg.h"

typedef struct iwdg_model {
  iwdg_regs regs;
  iwdg_regs shadow; /* registers as of the last sync, to see writes */
  int started;
  int unlocked;
  uint32_t pr, rlr; /* effective prescaler code and reload */
  uint32_t pending_pr, pending_rlr;
  unsigned pr_wait, rlr_wait; /* syncs until a written PR / RLR takes effect */
  uint32_t counter;           /* the 12-bit down counter */
  uint32_t lsi_phase;         /* LSI cycles since the last step */
  /* test knobs and observations */
  unsigned update_syncs; /* syncs an update of PR or RLR takes (default 3) */
  int stuck;             /* 1: SR never clears */
  unsigned syncs;
  unsigned starts;
  unsigned reloads;
  unsigned resets; /* resets asserted */
  unsigned violations;
} iwdg_model;

/** Power-on state: stopped, PR 0, RLR 0xFFF, locked. */
void iwdg_model_init(iwdg_model *m);

/** The driver's sync hook (ctx = the model). */
void iwdg_model_sync(void *ctx);

/** lsi_cycles of the LSI clock pass; returns 1 if a reset was asserted in them. */
int iwdg_model_lsi(iwdg_model *m, uint32_t lsi_cycles);

#endif
