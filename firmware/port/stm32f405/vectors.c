/*
 * vectors.c - the vector table (ARMv7-M: initial SP, then 15 system
 * exceptions, then the STM32F405's 82 interrupts, RM0090 table 61) and the
 * handlers every image shares.  Unused interrupts go to the fault path: an
 * interrupt nobody enabled is a bug, not something to ignore.
 */
#include <stdint.h>

#include "motor.h"
#include "port.h"
#include "regs.h"

/* The top of RAM, defined by stm32f405.ld and used by startup.S under the
 * GNU toolchain's conventional name. */
extern uint32_t _estack; /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp) */
void Reset_Handler(void);
/* The timers the tick may use (tick.c defines the configured one's handler;
 * the others stay on the fault path). */
void TIM2_IRQHandler(void);
void TIM3_IRQHandler(void);
void TIM4_IRQHandler(void);
void TIM5_IRQHandler(void);
void TIM7_IRQHandler(void);
void CAN1_TX_IRQHandler(void);
void CAN1_RX0_IRQHandler(void);

typedef void (*vector_fn)(void);

/* Any fault or stray interrupt: torque off first, then the image's policy. */
static void Fault_Handler(void) {
  uint32_t ipsr;
  __asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  motor_output_safe();
  port_fatal(ipsr & 0x1FFu, SCB_CFSR, SCB_HFSR, SCB_BFAR);
}

void TIM2_IRQHandler(void) __attribute__((weak, alias("Fault_Handler")));
void TIM3_IRQHandler(void) __attribute__((weak, alias("Fault_Handler")));
void TIM4_IRQHandler(void) __attribute__((weak, alias("Fault_Handler")));
void TIM5_IRQHandler(void) __attribute__((weak, alias("Fault_Handler")));
void TIM7_IRQHandler(void) __attribute__((weak, alias("Fault_Handler")));

void port_reset(void) {
  __asm volatile("dsb" ::: "memory");
  SCB_AIRCR = SCB_AIRCR_VECTKEY | SCB_AIRCR_SYSRESETREQ;
  __asm volatile("dsb" ::: "memory");
  for (;;) {
  }
}

#define F Fault_Handler
#define F8 F, F, F, F, F, F, F, F

typedef struct vector_table {
  uint32_t *initial_sp;
  vector_fn vectors[15u + IRQ_COUNT];
} vector_table;

__attribute__((section(".isr_vector"), used)) const vector_table vector_table_flash = {
    &_estack,
    {
        Reset_Handler, /* 1 reset */
        F,             /* 2 NMI */
        F,             /* 3 HardFault */
        F,             /* 4 MemManage */
        F,             /* 5 BusFault */
        F,             /* 6 UsageFault */
        0,
        0,
        0,
        0, /* 7-10 reserved */
        F, /* 11 SVCall */
        F, /* 12 DebugMonitor */
        0, /* 13 reserved */
        F, /* 14 PendSV */
        F, /* 15 SysTick (used as a counter only, never with TICKINT) */
        /* IRQ 0-18 */
        F8,
        F8,
        F,
        F,
        F,
        CAN1_TX_IRQHandler,  /* IRQ 19 */
        CAN1_RX0_IRQHandler, /* IRQ 20 */
        /* IRQ 21-27 */
        F,
        F,
        F,
        F,
        F,
        F,
        F,
        TIM2_IRQHandler, /* IRQ 28 */
        TIM3_IRQHandler, /* IRQ 29 */
        TIM4_IRQHandler, /* IRQ 30 */
        /* IRQ 31-49 */
        F8,
        F8,
        F,
        F,
        F,
        TIM5_IRQHandler, /* IRQ 50 */
        /* IRQ 51-54 */
        F,
        F,
        F,
        F,
        TIM7_IRQHandler, /* IRQ 55 */
        /* IRQ 56-81 (26 entries) */
        F8,
        F8,
        F8,
        F,
        F,
    }};

_Static_assert(sizeof(vector_table) == 4u * (16u + IRQ_COUNT), "vector table size");
