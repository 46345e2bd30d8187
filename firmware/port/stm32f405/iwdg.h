/*
 * iwdg.h - driver of the STM32F4 independent watchdog (RM0090 chapter 19):
 * a 12-bit down counter clocked by the LSI oscillator through a prescaler,
 * which resets the MCU when it reaches 0 unless software reloads it first.
 * Once started it cannot be stopped (only a reset does), and it keeps
 * counting when the main clock fails, which is why it guards the control
 * loop: if the loop livelocks or a tick never completes, the part resets
 * and the start-up code sets zero torque.
 *
 * Every register access goes through the base pointer in iwdg.regs, so the
 * host tests (tests/stm32/) run this same code against a model of the
 * peripheral; on the MCU, regs = IWDG (0x40003000).  The one wait (for the
 * prescaler and reload values to reach the LSI domain, SR.PVU / SR.RVU) is
 * bounded by iwdg.wait_limit polls.
 *
 * Timeout: 4 * 2^prescaler * (reload + 1) / f_LSI.  The LSI is an RC
 * oscillator: 32 kHz typical, 17..47 kHz over parts, voltage and
 * temperature (DS8626 "LSI oscillator characteristics"), so a timeout set
 * for the typical clock is between 0.68 and 1.88 times as long on a part.
 */
#ifndef STM32F405_IWDG_H
#define STM32F405_IWDG_H

#include <stdint.h>

/* ---- Register map (RM0090 19.4) ------------------------------------------ */
typedef struct iwdg_regs {
  volatile uint32_t KR;  /**< key: write-only, 0xCCCC start, 0xAAAA reload, 0x5555 unlock PR/RLR */
  volatile uint32_t PR;  /**< prescaler code 0..6: divide the LSI by 4 << code */
  volatile uint32_t RLR; /**< reload value 0..0xFFF */
  volatile uint32_t SR;  /**< PVU, RVU: an update of PR / RLR is still under way */
} iwdg_regs;

#define IWDG_BASE 0x40003000u
#define IWDG_KEY_START 0xCCCCu
#define IWDG_KEY_RELOAD 0xAAAAu
#define IWDG_KEY_UNLOCK 0x5555u
#define IWDG_SR_PVU (1u << 0)
#define IWDG_SR_RVU (1u << 1)
#define IWDG_PR_MAX 6u
#define IWDG_RLR_MAX 0xFFFu

#define IWDG_LSI_TYP_HZ 32000u
#define IWDG_LSI_MIN_HZ 17000u
#define IWDG_LSI_MAX_HZ 47000u

/** The port's timeout at the typical LSI (34..94 ms over the LSI's range).
 *  The control loop refreshes the watchdog after each completed tick only,
 *  so this bounds how long a stalled tick or a livelocked loop keeps the
 *  last torque before the reset; it is over three periods of the slowest
 *  tick (100 Hz) even at the fastest LSI, and under the core's default
 *  Command watchdog (docs/protocol.md, watchdog_s) at the typical one. */
#define IWDG_TICK_TIMEOUT_MS 50u

typedef enum iwdg_status {
  IWDG_OK = 0,
  IWDG_ERR_ARG = 1,    /**< NULL, a timeout of 0 or beyond what the counter can hold */
  IWDG_ERR_TIMEOUT = 2 /**< SR did not clear within wait_limit polls: the watchdog runs,
                            but its period may still be the reset value's (512 ms typ.) */
} iwdg_status;

typedef struct iwdg {
  iwdg_regs *regs;         /**< peripheral (or model) base */
  uint32_t wait_limit;     /**< polls of SR before IWDG_ERR_TIMEOUT, >= 1 */
  void (*sync)(void *ctx); /**< host tests: called after each write and poll; NULL on the MCU */
  void *sync_ctx;
  uint8_t prescaler; /**< as programmed by iwdg_start */
  uint16_t reload;
} iwdg;

/** Set up dev for regs (wait_limit 100000, no sync); touches no register. */
void iwdg_attach(iwdg *dev, iwdg_regs *regs);

/** The smallest prescaler code (the finest step) and its reload value for a
 *  timeout of timeout_ms at lsi_hz, rounded down to a whole counter step;
 *  IWDG_ERR_ARG when the timeout is 0, shorter than one step or longer than
 *  the counter holds at the largest prescaler (about 32 s at 32 kHz). */
iwdg_status iwdg_settings(uint32_t timeout_ms, uint32_t lsi_hz, uint8_t *prescaler,
                          uint16_t *reload);

/** The timeout in microseconds of prescaler and reload at lsi_hz (0 for lsi_hz 0). */
uint32_t iwdg_timeout_us(uint8_t prescaler, uint16_t reload, uint32_t lsi_hz);

/** Start the watchdog (it cannot be stopped), program prescaler and reload
 *  (RM0090 19.3.2: start, unlock, PR, RLR, wait for SR to clear) and reload
 *  the counter.  IWDG_ERR_ARG for prescaler > 6 or reload > 0xFFF (nothing
 *  written); IWDG_ERR_TIMEOUT as above (started all the same). */
iwdg_status iwdg_start(iwdg *dev, uint8_t prescaler, uint16_t reload);

/** Reload the counter: the next reset is one timeout away. */
void iwdg_refresh(iwdg *dev);

#endif
