/*
 * flash.c - program and erase the STM32F405's flash (see flash.h).
 */
#include "flash.h"

#include <stddef.h>
#include <string.h>

static void sync(const stm32_flash *f) {
  if (f->sync != NULL) {
    f->sync(f->sync_ctx);
  }
}

static int wait_idle(stm32_flash *f) {
  for (uint32_t i = 0; i < f->wait_limit; ++i) {
    if (!(f->regs->SR & FLASH_SR_BSY)) {
      return 0;
    }
    sync(f);
  }
  if (!(f->regs->SR & FLASH_SR_BSY)) {
    return 0;
  }
  f->last_error = FLASH_SR_BSY;
  return -1;
}

/* Wait for the controller, unlock it, clear old flags. */
static int begin(stm32_flash *f) {
  f->last_error = 0u;
  if (wait_idle(f) != 0) {
    return -1;
  }
  if (f->regs->CR & FLASH_CR_LOCK) {
    f->regs->KEYR = FLASH_KEY1;
    sync(f);
    f->regs->KEYR = FLASH_KEY2;
    sync(f);
    if (f->regs->CR & FLASH_CR_LOCK) {
      f->last_error = FLASH_SR_WRPERR;
      return -1;
    }
  }
  f->regs->SR = FLASH_SR_EOP | FLASH_SR_ERRORS;
  sync(f);
  return 0;
}

/* Wait for the end of the operation and take its error flags. */
static int finish_op(stm32_flash *f) {
  if (wait_idle(f) != 0) {
    return -1;
  }
  uint32_t err = f->regs->SR & FLASH_SR_ERRORS;
  if (err != 0u) {
    f->last_error = err;
    f->regs->SR = FLASH_SR_EOP | FLASH_SR_ERRORS; /* write 1 to clear */
    sync(f);
    return -1;
  }
  return 0;
}

static void lock(stm32_flash *f) {
  f->regs->CR = FLASH_CR_LOCK;
  sync(f);
}

/* An erased sector may sit in the data cache: reset it (it must be off). */
static void flush_data_cache(stm32_flash *f) {
  uint32_t acr = f->regs->ACR;
  if (!(acr & FLASH_ACR_DCEN)) {
    return;
  }
  f->regs->ACR = acr & ~FLASH_ACR_DCEN;
  sync(f);
  f->regs->ACR = (acr & ~FLASH_ACR_DCEN) | FLASH_ACR_DCRST;
  sync(f);
  f->regs->ACR = acr;
  sync(f);
}

int stm32_flash_erase(stm32_flash *f, unsigned sector) {
  if (sector > 1u) {
    return -1;
  }
  if (begin(f) != 0) {
    lock(f);
    return -1;
  }
  f->regs->CR =
      FLASH_CR_PSIZE_X32 | FLASH_CR_SER | ((uint32_t)f->snb[sector] << FLASH_CR_SNB_SHIFT);
  sync(f);
  f->regs->CR |= FLASH_CR_STRT;
  sync(f);
  int rc = finish_op(f);
  lock(f);
  flush_data_cache(f);
  return rc;
}

int stm32_flash_program(stm32_flash *f, unsigned sector, uint32_t offset, const uint32_t *words,
                        uint32_t n_words) {
  if (sector > 1u || words == NULL || offset % 4u != 0u || offset > f->sector_bytes ||
      n_words > (f->sector_bytes - offset) / 4u) {
    return -1;
  }
  if (begin(f) != 0) {
    lock(f);
    return -1;
  }
  f->regs->CR = FLASH_CR_PSIZE_X32 | FLASH_CR_PG;
  sync(f);
  int rc = 0;
  volatile uint32_t *dst = f->mem[sector] + offset / 4u;
  for (uint32_t i = 0; i < n_words && rc == 0; ++i) {
    dst[i] = words[i];
    sync(f);
    rc = finish_op(f);
    if (rc == 0 && dst[i] != words[i]) {
      f->last_error = FLASH_SR_PGSERR; /* not erased before: the word holds the AND */
      rc = -1;
    }
  }
  lock(f);
  return rc;
}

int stm32_flash_read(stm32_flash *f, unsigned sector, uint32_t offset, void *buf,
                     uint32_t n_bytes) {
  if (sector > 1u || buf == NULL || offset > f->sector_bytes ||
      n_bytes > f->sector_bytes - offset) {
    return -1;
  }
  const volatile uint8_t *src = (const volatile uint8_t *)f->mem[sector] + offset;
  uint8_t *out = (uint8_t *)buf;
  for (uint32_t i = 0; i < n_bytes; ++i) {
    out[i] = src[i];
  }
  return 0;
}

static int t_erase(void *ctx, unsigned sector) {
  return stm32_flash_erase((stm32_flash *)ctx, sector);
}
static int t_program(void *ctx, unsigned sector, uint32_t offset, const uint32_t *w, uint32_t n) {
  return stm32_flash_program((stm32_flash *)ctx, sector, offset, w, n);
}
static int t_read(void *ctx, unsigned sector, uint32_t offset, void *buf, uint32_t n) {
  return stm32_flash_read((stm32_flash *)ctx, sector, offset, buf, n);
}

fw_flash stm32_flash_table(stm32_flash *f) {
  fw_flash t;
  t.ctx = f;
  t.sector_bytes = f->sector_bytes;
  t.erase = t_erase;
  t.program = t_program;
  t.read = t_read;
  return t;
}

void stm32_flash_attach(stm32_flash *f) {
  memset(f, 0, sizeof *f);
  f->regs = (stm32_flash_regs *)(uintptr_t)FLASH_IF_BASE;
  f->mem[0] = (volatile uint32_t *)(uintptr_t)FLASH_STORE_BASE;
  f->mem[1] = (volatile uint32_t *)(uintptr_t)(FLASH_STORE_BASE + FLASH_SECTOR_BYTES);
  f->snb[0] = FLASH_STORE_SECTOR0;
  f->snb[1] = FLASH_STORE_SECTOR1;
  f->sector_bytes = FLASH_SECTOR_BYTES;
  /* The code waits in flash, stalled, while the controller is busy: a poll
   * returns only when it is done, so a few polls suffice; the limit only
   * guards a controller that never clears BSY. */
  f->wait_limit = 100000000u;
}
