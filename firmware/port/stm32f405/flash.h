/*
 * flash.h - the STM32F405's flash interface (RM0090 section 3) as the
 * parameter store's two sectors (fw_flash, fw_hw.h): sectors 10 and 11
 * (128 KiB each at 0x080C0000 and 0x080E0000), which the image does not
 * reach (main.c checks the image's end against FLASH_STORE_BASE at boot and
 * runs without a store, on the compiled-in parameters, if it does).
 *
 * Sequences (RM0090 3.5.1, 3.6.3, 3.6.4):
 *   unlock   FLASH_KEYR = KEY1 then KEY2 while FLASH_CR.LOCK is set (a wrong
 *            key locks the interface until reset: the driver never writes one);
 *   erase    wait BSY = 0; clear the error flags; CR = PSIZE x32 | SER |
 *            SNB; CR |= STRT; wait BSY = 0; check the error flags; flush the
 *            data cache (an erased sector may be cached);
 *   program  wait BSY = 0; clear the error flags; CR = PSIZE x32 | PG; each
 *            word: write it, wait BSY = 0, check the error flags, read it
 *            back;
 *   then     CR = LOCK (locked again whatever happened).
 * PSIZE x32 needs VDD 2.7..3.6 V (RM0090 table 6), which the boards this
 * port targets have.  Error flags: OPERR, WRPERR, PGAERR, PGPERR, PGSERR;
 * any of them (or a wait over wait_limit polls, or a word that reads back
 * different) fails the call; the flags are kept in last_error.
 * While an erase or a program runs, code fetched from flash stalls: the
 * core stops for the erase time (datasheet DS8626: 128 KiB, x32, typically
 * 1 s, at most 2 s).
 */
#ifndef STM32F405_FLASH_H
#define STM32F405_FLASH_H

#include <stdint.h>

#include "fw_hw.h"

typedef struct stm32_flash_regs {
  volatile uint32_t ACR;     /**< 0x00 access control (latency, caches) */
  volatile uint32_t KEYR;    /**< 0x04 key */
  volatile uint32_t OPTKEYR; /**< 0x08 option key (not used) */
  volatile uint32_t SR;      /**< 0x0C status (error flags: write 1 to clear) */
  volatile uint32_t CR;      /**< 0x10 control */
  volatile uint32_t OPTCR;   /**< 0x14 option control (not used) */
} stm32_flash_regs;

#define FLASH_IF_BASE 0x40023C00u
#define FLASH_KEY1 0x45670123u
#define FLASH_KEY2 0xCDEF89ABu

#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)
#define FLASH_ACR_ICRST (1u << 11)
#define FLASH_ACR_DCRST (1u << 12)

#define FLASH_SR_EOP (1u << 0)
#define FLASH_SR_OPERR (1u << 1)
#define FLASH_SR_WRPERR (1u << 4)
#define FLASH_SR_PGAERR (1u << 5)
#define FLASH_SR_PGPERR (1u << 6)
#define FLASH_SR_PGSERR (1u << 7)
#define FLASH_SR_BSY (1u << 16)
#define FLASH_SR_ERRORS                                                                            \
  (FLASH_SR_OPERR | FLASH_SR_WRPERR | FLASH_SR_PGAERR | FLASH_SR_PGPERR | FLASH_SR_PGSERR)

#define FLASH_CR_PG (1u << 0)
#define FLASH_CR_SER (1u << 1)
#define FLASH_CR_SNB_SHIFT 3u
#define FLASH_CR_SNB_MASK (0xFu << FLASH_CR_SNB_SHIFT)
#define FLASH_CR_PSIZE_X32 (2u << 8)
#define FLASH_CR_PSIZE_MASK (3u << 8)
#define FLASH_CR_STRT (1u << 16)
#define FLASH_CR_LOCK (1u << 31)

/** The store's sectors on the STM32F405. */
#define FLASH_STORE_SECTOR0 10u
#define FLASH_STORE_SECTOR1 11u
#define FLASH_STORE_BASE 0x080C0000u
#define FLASH_SECTOR_BYTES (128u * 1024u)

typedef struct stm32_flash {
  stm32_flash_regs *regs;    /**< FLASH_IF_BASE, or a host model */
  volatile uint32_t *mem[2]; /**< the two sectors' memory (word-aligned) */
  uint8_t snb[2];            /**< their sector numbers (SNB) */
  uint32_t sector_bytes;     /**< bytes per sector */
  uint32_t wait_limit;       /**< polls of BSY before giving up, >= 1 */
  /** Called after each register or memory write the hardware acts on and at
   *  each poll of a wait: NULL on the MCU; the host model's hook. */
  void (*sync)(void *ctx);
  void *sync_ctx;
  uint32_t last_error; /**< SR error flags of the last failed call, or
                                      FLASH_SR_BSY for a timeout, 0 if none */
} stm32_flash;

/** The real part: sectors 10 and 11, wait_limit for the longest erase. */
void stm32_flash_attach(stm32_flash *f);

int stm32_flash_erase(stm32_flash *f, unsigned sector);
int stm32_flash_program(stm32_flash *f, unsigned sector, uint32_t offset, const uint32_t *words,
                        uint32_t n_words);
int stm32_flash_read(stm32_flash *f, unsigned sector, uint32_t offset, void *buf, uint32_t n_bytes);

/** The fw_flash table over f (ctx = f). */
fw_flash stm32_flash_table(stm32_flash *f);

#endif
