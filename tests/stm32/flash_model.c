/* flash_model.c - see flash_model.h. */
#include "flash_model.h"

#include <string.h>

void flash_model_init(flash_model *m) {
  memset(m, 0, sizeof *m);
  memset(m->cell, 0xFF, sizeof m->cell);
  memcpy(m->bus, m->cell, sizeof m->bus);
  m->hw_cr = FLASH_CR_LOCK; /* reset value 0x80000000 */
  m->regs.CR = m->hw_cr;
  m->pub_cr = m->hw_cr;
  m->busy_polls = 3u;
}

static int sector_index(uint32_t snb) {
  return snb == FLASH_STORE_SECTOR0 ? 0 : (snb == FLASH_STORE_SECTOR1 ? 1 : -1);
}

static void keyr(flash_model *m) {
  uint32_t k = m->regs.KEYR;
  if (k == 0u) {
    return;
  }
  m->regs.KEYR = 0u; /* reads as 0 */
  if (!m->locked_hard && m->key_state == 0 && k == FLASH_KEY1) {
    m->key_state = 1;
  } else if (!m->locked_hard && m->key_state == 1 && k == FLASH_KEY2) {
    m->key_state = 0;
    m->hw_cr &= ~FLASH_CR_LOCK;
  } else {
    m->locked_hard = 1;
    m->violations++;
  }
}

static void start_erase(flash_model *m) {
  uint32_t snb = (m->hw_cr & FLASH_CR_SNB_MASK) >> FLASH_CR_SNB_SHIFT;
  m->hw_cr &= ~FLASH_CR_STRT;
  if (m->inject_error != 0u) {
    m->hw_sr |= m->inject_error;
    m->inject_error = 0u;
    return;
  }
  int s = sector_index(snb);
  m->snb_erased[snb]++;
  if (s >= 0) {
    memset(m->cell[s], 0xFF, sizeof m->cell[s]);
  }
  m->erases++;
  m->busy_left = m->busy_polls;
  m->hw_sr |= FLASH_SR_BSY;
}

static void control(flash_model *m) {
  uint32_t w = m->regs.CR;
  if (w == m->pub_cr) {
    return;
  }
  if (m->hw_sr & FLASH_SR_BSY) {
    m->violations++; /* no effect while busy */
    return;
  }
  if ((m->hw_cr & FLASH_CR_LOCK) && !(w & FLASH_CR_LOCK)) {
    m->violations++; /* locked: ignored */
    return;
  }
  m->hw_cr = w;
  if ((w & FLASH_CR_STRT) && (w & FLASH_CR_SER)) {
    start_erase(m);
  }
}

static void program_word(flash_model *m, int s, unsigned i) {
  uint32_t w = m->bus[s][i];
  if (!(m->hw_cr & FLASH_CR_PG) || (m->hw_sr & FLASH_SR_BSY) || (m->hw_cr & FLASH_CR_LOCK)) {
    m->hw_sr |= FLASH_SR_PGSERR;
  } else if ((m->hw_cr & FLASH_CR_PSIZE_MASK) != FLASH_CR_PSIZE_X32) {
    m->hw_sr |= FLASH_SR_PGPERR;
  } else if (m->inject_error != 0u) {
    m->hw_sr |= m->inject_error;
    m->inject_error = 0u;
  } else {
    m->cell[s][i] &= w;
    m->programs++;
    m->busy_left = m->busy_polls;
    m->hw_sr |= FLASH_SR_BSY;
  }
}

static void memory(flash_model *m) {
  for (int s = 0; s < 2; ++s) {
    for (unsigned i = 0; i < MODEL_SECTOR_WORDS; ++i) {
      if (m->bus[s][i] != m->cell[s][i]) {
        program_word(m, s, i);
      }
    }
  }
}

void flash_model_sync(void *ctx) {
  flash_model *m = (flash_model *)ctx;
  keyr(m);
  if (m->regs.SR != m->pub_sr) {
    m->hw_sr &= ~(m->regs.SR & (FLASH_SR_EOP | FLASH_SR_ERRORS));
  }
  memory(m); /* before control(): an erase it starts is not a write of the driver's */
  control(m);
  if (m->busy_left > 0u && --m->busy_left == 0u) {
    m->hw_sr = (m->hw_sr & ~FLASH_SR_BSY) | FLASH_SR_EOP;
  }
  if ((m->regs.ACR & FLASH_ACR_DCRST) && !(m->regs.ACR & FLASH_ACR_DCEN)) {
    m->cache_resets++;
  }
  m->regs.SR = m->pub_sr = m->hw_sr;
  m->regs.CR = m->pub_cr = m->hw_cr;
  memcpy(m->bus, m->cell, sizeof m->bus);
}

void flash_model_driver(flash_model *m, stm32_flash *f) {
  memset(f, 0, sizeof *f);
  f->regs = &m->regs;
  f->mem[0] = m->bus[0];
  f->mem[1] = m->bus[1];
  f->snb[0] = FLASH_STORE_SECTOR0;
  f->snb[1] = FLASH_STORE_SECTOR1;
  f->sector_bytes = MODEL_SECTOR_BYTES;
  f->wait_limit = 1000u;
  f->sync = flash_model_sync;
  f->sync_ctx = m;
}
