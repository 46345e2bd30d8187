/*
 * flash_model.h - a behavioural model of the STM32F4 flash interface
 * (RM0090 section 3) for host tests of firmware/port/stm32f405/flash.c.
 *
 * The driver writes the registers and the sectors' memory (bus[], what its
 * mem pointers see) and calls the sync hook, flash_model_sync(), after each
 * write and at each poll of a wait.  The model then plays the hardware:
 *   - KEYR: KEY1 then KEY2 clears CR.LOCK; any other value, or a key out of
 *     order, locks the interface until flash_model_init() (a reset);
 *   - CR: ignored while LOCK is set (counted); LOCK set by software locks;
 *     STRT with SER erases sector SNB (BSY for busy_polls syncs, then EOP);
 *   - a changed word of bus[]: with PG set, PSIZE x32 and BSY clear it is
 *     programmed (the cell becomes old AND new: NOR flash); else PGSERR
 *     (no PG, or busy) or PGPERR (wrong PSIZE) and the cell is unchanged;
 *   - SR: error flags and EOP are cleared by writing 1;
 *   - ACR.DCRST with DCEN clear resets the data cache (counted).
 * It also counts rule violations: CR written while BSY, a wrong key, CR
 * written while locked.  Knobs: busy_polls, inject_error (SR flags raised
 * by the next erase or program instead of doing it).
 */
#ifndef FLASH_MODEL_H
#define FLASH_MODEL_H

#include <stdint.h>

#include "flash.h"

#define MODEL_SECTOR_BYTES 2048u
#define MODEL_SECTOR_WORDS (MODEL_SECTOR_BYTES / 4u)

typedef struct flash_model {
  stm32_flash_regs regs;
  uint32_t bus[2][MODEL_SECTOR_WORDS];  /* what the driver reads and writes */
  uint32_t cell[2][MODEL_SECTOR_WORDS]; /* what the flash holds */
  uint32_t hw_sr, hw_cr;
  uint32_t pub_sr, pub_cr; /* as last published in regs: a difference is a write */
  int key_state;           /* 0: expect KEY1, 1: expect KEY2 */
  int locked_hard;         /* a wrong key: locked until reset */
  unsigned busy_left;      /* syncs until BSY clears */
  unsigned busy_polls;
  uint32_t inject_error;
  unsigned erases, programs, cache_resets, violations;
  uint8_t snb_erased[16];
} flash_model;

void flash_model_init(flash_model *m);
void flash_model_sync(void *ctx);
/** A driver set up on the model: sectors 10 and 11 in bus[0], bus[1]. */
void flash_model_driver(flash_model *m, stm32_flash *f);

#endif
