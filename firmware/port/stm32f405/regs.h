/*
 * regs.h - the STM32F405 registers this port touches, from the reference
 * manual RM0090 (rev 19) and the Cortex-M4 generic user guide (ARM DUI 0553).
 *
 * Only what the port uses is defined, as plain addresses and bit masks; the
 * bxCAN block has its own struct in bxcan.h (so that the host tests can
 * substitute a model of it).  Every register is accessed through REG32(),
 * a volatile 32-bit access.
 */
#ifndef STM32F405_REGS_H
#define STM32F405_REGS_H

#include <stdint.h>

#define REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* ---- Cortex-M4 system control space -------------------------------------- */
#define SCB_CPACR REG32(0xE000ED88u) /* coprocessor access (FPU: CP10, CP11) */
#define SCB_AIRCR REG32(0xE000ED0Cu)
#define SCB_AIRCR_VECTKEY (0x05FAu << 16)
#define SCB_AIRCR_SYSRESETREQ (1u << 2)
#define SCB_CFSR REG32(0xE000ED28u)  /* configurable fault status */
#define SCB_HFSR REG32(0xE000ED2Cu)  /* hard fault status */
#define SCB_BFAR REG32(0xE000ED38u)  /* bus fault address */
#define SCB_SHCSR REG32(0xE000ED24u) /* system handler control: enable Mem/Bus/Usage faults */
#define SCB_SHCSR_FAULTS_ENA ((1u << 16) | (1u << 17) | (1u << 18))

/* SysTick (ARM DUI 0553 4.4): a 24-bit down counter on the processor clock. */
#define SYST_CSR REG32(0xE000E010u)
#define SYST_RVR REG32(0xE000E014u)
#define SYST_CVR REG32(0xE000E018u)
#define SYST_CSR_ENABLE (1u << 0)
#define SYST_CSR_TICKINT (1u << 1)
#define SYST_CSR_CLKSOURCE (1u << 2) /* 1 = processor clock */
#define SYST_MAX 0x00FFFFFFu

/* NVIC (ARM DUI 0553 4.2). */
#define NVIC_ISER(n) REG32(0xE000E100u + 4u * (uint32_t)(n))
#define NVIC_ICER(n) REG32(0xE000E180u + 4u * (uint32_t)(n))
#define NVIC_ISPR(n) REG32(0xE000E200u + 4u * (uint32_t)(n))
#define NVIC_IPR_BYTE(irq) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (uint32_t)(irq)))

/* Debug: DEMCR.TRCENA gates the DWT; DWT_CYCCNT counts core clock cycles. */
#define DEMCR REG32(0xE000EDFCu)
#define DEMCR_TRCENA (1u << 24)
#define DWT_CTRL REG32(0xE0001000u)
#define DWT_CTRL_CYCCNTENA (1u << 0)
#define DWT_CYCCNT REG32(0xE0001004u)

/* ---- STM32F405 interrupt numbers (RM0090 table 61) ----------------------- */
#define IRQ_CAN1_TX 19u
#define IRQ_CAN1_RX0 20u
#define IRQ_CAN1_SCE 22u
#define IRQ_TIM2 28u
#define IRQ_TIM3 29u
#define IRQ_TIM4 30u
#define IRQ_TIM5 50u
#define IRQ_TIM7 55u
#define IRQ_COUNT 82u

/* ---- RCC (RM0090 section 7.3), base 0x40023800 ---------------------------- */
#define RCC_BASE 0x40023800u
#define RCC_CR REG32(RCC_BASE + 0x00u)
#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_HSEBYP (1u << 18)
#define RCC_CR_CSSON (1u << 19)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_PLLCFGR REG32(RCC_BASE + 0x04u)
#define RCC_PLLCFGR_PLLM_SHIFT 0u  /* [5:0]  VCO input = PLL input / M (must be 1-2 MHz) */
#define RCC_PLLCFGR_PLLN_SHIFT 6u  /* [14:6] VCO = input * N (100-432 MHz) */
#define RCC_PLLCFGR_PLLP_SHIFT 16u /* [17:16] SYSCLK = VCO / P, P = 2, 4, 6, 8 coded 0-3 */
#define RCC_PLLCFGR_PLLSRC_HSE (1u << 22)
#define RCC_PLLCFGR_PLLQ_SHIFT 24u /* [27:24] USB/SDIO clock = VCO / Q (48 MHz) */
#define RCC_CFGR REG32(RCC_BASE + 0x08u)
#define RCC_CFGR_SW_MASK 0x3u
#define RCC_CFGR_SW_HSI 0x0u
#define RCC_CFGR_SW_PLL 0x2u
#define RCC_CFGR_SWS_SHIFT 2u
#define RCC_CFGR_HPRE_SHIFT 4u   /* AHB prescaler: 0 = /1 */
#define RCC_CFGR_PPRE1_SHIFT 10u /* APB1: 0b101 = /4 */
#define RCC_CFGR_PPRE2_SHIFT 13u /* APB2: 0b100 = /2 */
#define RCC_AHB1ENR REG32(RCC_BASE + 0x30u)
#define RCC_AHB1ENR_GPIOBEN (1u << 1)
#define RCC_APB1ENR REG32(RCC_BASE + 0x40u)
#define RCC_APB1ENR_TIM2EN (1u << 0)
#define RCC_APB1ENR_TIM3EN (1u << 1)
#define RCC_APB1ENR_TIM4EN (1u << 2)
#define RCC_APB1ENR_TIM5EN (1u << 3)
#define RCC_APB1ENR_TIM7EN (1u << 5)
#define RCC_APB1ENR_CAN1EN (1u << 25)
#define RCC_APB1ENR_PWREN (1u << 28)
#define RCC_APB1RSTR REG32(RCC_BASE + 0x20u)

/* ---- PWR (RM0090 section 5.4): regulator scale 1 for 168 MHz ------------- */
#define PWR_CR REG32(0x40007000u)
#define PWR_CR_VOS (1u << 14)

/* ---- Flash interface (RM0090 section 3.9): wait states ------------------- */
#define FLASH_ACR REG32(0x40023C00u)
#define FLASH_ACR_LATENCY_MASK 0x7u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)

/* ---- GPIOB (RM0090 section 8.4): CAN1 on PB8 (RX) / PB9 (TX), AF9 -------- */
#define GPIOB_BASE 0x40020400u
#define GPIOB_MODER REG32(GPIOB_BASE + 0x00u)
#define GPIOB_OSPEEDR REG32(GPIOB_BASE + 0x08u)
#define GPIOB_PUPDR REG32(GPIOB_BASE + 0x0Cu)
#define GPIOB_AFRH REG32(GPIOB_BASE + 0x24u)

/* ---- TIM2..TIM5 (RM0090 18.4) and TIM6/TIM7 (20.4) on APB1 ---------------
 * The registers the tick uses sit at the same offsets in the general-purpose
 * timers (TIM2, TIM5 32-bit; TIM3, TIM4 16-bit) and the basic ones (TIM6,
 * TIM7, 16-bit, no pins); the others are reserved in a basic timer. */
typedef struct stm32_tim {
  volatile uint32_t CR1;   /* 0x00 */
  volatile uint32_t CR2;   /* 0x04 */
  volatile uint32_t SMCR;  /* 0x08 */
  volatile uint32_t DIER;  /* 0x0C */
  volatile uint32_t SR;    /* 0x10: UIF rc_w0 */
  volatile uint32_t EGR;   /* 0x14 */
  volatile uint32_t CCMR1; /* 0x18 */
  volatile uint32_t CCMR2; /* 0x1C */
  volatile uint32_t CCER;  /* 0x20 */
  volatile uint32_t CNT;   /* 0x24 */
  volatile uint32_t PSC;   /* 0x28 */
  volatile uint32_t ARR;   /* 0x2C */
} stm32_tim;
#define TIM2_BASE 0x40000000u
#define TIM3_BASE 0x40000400u
#define TIM4_BASE 0x40000800u
#define TIM5_BASE 0x40000C00u
#define TIM7_BASE 0x40001400u
#define TIM_CR1_CEN (1u << 0)
#define TIM_CR1_URS (1u << 2)
#define TIM_DIER_UIE (1u << 0)
#define TIM_SR_UIF (1u << 0)
#define TIM_EGR_UG (1u << 0)

/* ---- bxCAN1 base (registers in bxcan.h) ---------------------------------- */
#define CAN1_BASE 0x40006400u

static inline void nvic_enable(uint32_t irq, uint8_t priority) {
  NVIC_IPR_BYTE(irq) = (uint8_t)(priority << 4); /* STM32F4: 4 priority bits, high nibble */
  NVIC_ISER(irq >> 5) = 1u << (irq & 31u);
}

static inline void nvic_disable(uint32_t irq) { NVIC_ICER(irq >> 5) = 1u << (irq & 31u); }

#endif /* STM32F405_REGS_H */
