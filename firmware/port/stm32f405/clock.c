/* clock.c - see clock.h. */
#include "clock.h"

#include "regs.h"

#define HSI_HZ 16000000u
#define HSE_HZ 8000000u
#define PLL_M 8u   /* 8 MHz / 8 = 1 MHz VCO input (1-2 MHz allowed) */
#define PLL_N 336u /* 336 MHz VCO */
#define PLL_P 2u   /* 168 MHz SYSCLK */
#define PLL_Q 7u   /* 48 MHz */
#define SYSCLK_PLL_HZ (HSE_HZ / PLL_M * PLL_N / PLL_P)

static clock_info info = {HSI_HZ, HSI_HZ, HSI_HZ, HSI_HZ, HSI_HZ, CLOCK_HSI, CLOCK_FAULT_NONE};

static int wait_set(const volatile uint32_t *reg, uint32_t mask, uint32_t want) {
  for (uint32_t i = 0; i < CLOCK_WAIT_LIMIT; ++i) {
    if ((*reg & mask) == want) {
      return 1;
    }
  }
  return 0;
}

/* Back to the HSI at 16 MHz, everything /1, 0 wait states. */
static void fallback(clock_fault why) {
  RCC_CR |= RCC_CR_HSION;
  RCC_CFGR = (RCC_CFGR & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_HSI;
  RCC_CFGR &= ~((0xFu << RCC_CFGR_HPRE_SHIFT) | (7u << RCC_CFGR_PPRE1_SHIFT) |
                (7u << RCC_CFGR_PPRE2_SHIFT));
  RCC_CR &= ~RCC_CR_PLLON;
  FLASH_ACR = FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN; /* LATENCY 0 */
  info.sysclk_hz = HSI_HZ;
  info.hclk_hz = HSI_HZ;
  info.pclk1_hz = HSI_HZ;
  info.pclk2_hz = HSI_HZ;
  info.tim_apb1_hz = HSI_HZ;
  info.source = CLOCK_HSI;
  info.fault = why;
}

const clock_info *clock_setup(void) {
  /* Regulator scale 1 (needed above 144 MHz). */
  RCC_APB1ENR |= RCC_APB1ENR_PWREN;
  (void)RCC_APB1ENR; /* the write must land before PWR is touched (RM0090 7.3.24 note) */
  PWR_CR |= PWR_CR_VOS;

  RCC_CR |= RCC_CR_HSEON;
  if (!wait_set(&RCC_CR, RCC_CR_HSERDY, RCC_CR_HSERDY)) {
    RCC_CR &= ~RCC_CR_HSEON;
    fallback(CLOCK_FAULT_HSE);
    return &info;
  }
  RCC_CR &= ~RCC_CR_PLLON;
  /* Every field is written, zero ones too (PLLP = 0 is /2), so the word
   * reads as the configuration: */
  /* cppcheck-suppress badBitmaskCheck */
  RCC_PLLCFGR = (PLL_M << RCC_PLLCFGR_PLLM_SHIFT) | (PLL_N << RCC_PLLCFGR_PLLN_SHIFT) |
                (((PLL_P / 2u) - 1u) << RCC_PLLCFGR_PLLP_SHIFT) | RCC_PLLCFGR_PLLSRC_HSE |
                (PLL_Q << RCC_PLLCFGR_PLLQ_SHIFT);
  RCC_CR |= RCC_CR_PLLON;
  if (!wait_set(&RCC_CR, RCC_CR_PLLRDY, RCC_CR_PLLRDY)) {
    fallback(CLOCK_FAULT_PLL);
    return &info;
  }
  /* Wait states before raising the clock (RM0090 3.5.1). */
  FLASH_ACR = FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN | 5u;
  /* HPRE /1 is the field value 0, written all the same (see PLLCFGR): */
  RCC_CFGR = (RCC_CFGR & ~((0xFu << RCC_CFGR_HPRE_SHIFT) | (7u << RCC_CFGR_PPRE1_SHIFT) |
                           /* cppcheck-suppress badBitmaskCheck */
                           (7u << RCC_CFGR_PPRE2_SHIFT))) |
             (0u << RCC_CFGR_HPRE_SHIFT) | (5u << RCC_CFGR_PPRE1_SHIFT) |
             (4u << RCC_CFGR_PPRE2_SHIFT);
  RCC_CFGR = (RCC_CFGR & ~RCC_CFGR_SW_MASK) | RCC_CFGR_SW_PLL;
  if (!wait_set(&RCC_CFGR, RCC_CFGR_SW_MASK << RCC_CFGR_SWS_SHIFT,
                RCC_CFGR_SW_PLL << RCC_CFGR_SWS_SHIFT)) {
    fallback(CLOCK_FAULT_SWITCH);
    return &info;
  }
  info.sysclk_hz = SYSCLK_PLL_HZ;
  info.hclk_hz = SYSCLK_PLL_HZ;
  info.pclk1_hz = SYSCLK_PLL_HZ / 4u;
  info.pclk2_hz = SYSCLK_PLL_HZ / 2u;
  info.tim_apb1_hz = 2u * info.pclk1_hz;
  info.source = CLOCK_PLL_HSE;
  info.fault = CLOCK_FAULT_NONE;
  return &info;
}

const clock_info *clock_get(void) { return &info; }

const char *clock_fault_name(clock_fault f) {
  switch (f) {
  case CLOCK_FAULT_NONE: return "none";
  case CLOCK_FAULT_HSE: return "HSE crystal did not start";
  case CLOCK_FAULT_PLL: return "PLL did not lock";
  case CLOCK_FAULT_SWITCH: return "switch to PLL not confirmed";
  }
  return "unknown";
}
