/* iwdg.c - see iwdg.h. */
#include "iwdg.h"

#include <stddef.h>

static void sync(iwdg *dev) {
  if (dev->sync != NULL) {
    dev->sync(dev->sync_ctx);
  }
}

void iwdg_attach(iwdg *dev, iwdg_regs *regs) {
  dev->regs = regs;
  dev->wait_limit = 100000u;
  dev->sync = NULL;
  dev->sync_ctx = NULL;
  dev->prescaler = 0u;
  dev->reload = 0u;
}

iwdg_status iwdg_settings(uint32_t timeout_ms, uint32_t lsi_hz, uint8_t *prescaler,
                          uint16_t *reload) {
  if (prescaler == NULL || reload == NULL || timeout_ms == 0u || lsi_hz == 0u) {
    return IWDG_ERR_ARG;
  }
  for (uint32_t pr = 0u; pr <= IWDG_PR_MAX; ++pr) {
    /* counter steps in the timeout: timeout_ms * lsi_hz / (1000 * (4 << pr)) */
    uint64_t steps = (uint64_t)timeout_ms * lsi_hz / ((uint64_t)1000u * (4u << pr));
    if (steps >= 1u && steps - 1u <= IWDG_RLR_MAX) {
      *prescaler = (uint8_t)pr;
      *reload = (uint16_t)(steps - 1u);
      return IWDG_OK;
    }
    if (steps == 0u) {
      return IWDG_ERR_ARG;
    }
  }
  return IWDG_ERR_ARG;
}

uint32_t iwdg_timeout_us(uint8_t prescaler, uint16_t reload, uint32_t lsi_hz) {
  if (lsi_hz == 0u) {
    return 0u;
  }
  return (uint32_t)((uint64_t)(4u << prescaler) * ((uint64_t)reload + 1u) * 1000000u / lsi_hz);
}

iwdg_status iwdg_start(iwdg *dev, uint8_t prescaler, uint16_t reload) {
  if (dev == NULL || dev->regs == NULL || dev->wait_limit == 0u || prescaler > IWDG_PR_MAX ||
      reload > IWDG_RLR_MAX) {
    return IWDG_ERR_ARG;
  }
  iwdg_regs *r = dev->regs;
  r->KR = IWDG_KEY_START; /* also starts the LSI */
  sync(dev);
  r->KR = IWDG_KEY_UNLOCK;
  sync(dev);
  r->PR = prescaler;
  sync(dev);
  r->RLR = reload;
  sync(dev);
  iwdg_status st = IWDG_ERR_TIMEOUT;
  for (uint32_t i = 0u; i < dev->wait_limit; ++i) {
    if ((r->SR & (IWDG_SR_PVU | IWDG_SR_RVU)) == 0u) {
      st = IWDG_OK;
      break;
    }
    sync(dev);
  }
  dev->prescaler = prescaler;
  dev->reload = reload;
  iwdg_refresh(dev);
  return st;
}

void iwdg_refresh(iwdg *dev) {
  dev->regs->KR = IWDG_KEY_RELOAD;
  sync(dev);
}
