/*
 * port.h - what each STM32F405 image (flash image main.c, self-test
 * tests/stm32/selftest/selftest.c) provides to the shared start-up code, and what the
 * start-up code provides to them.
 */
#ifndef STM32F405_PORT_H
#define STM32F405_PORT_H

#include <stdint.h>

/** Called by Reset_Handler after .data/.bss, before main: fault handlers on,
 *  clocks (clock_setup), motor output safe. */
void port_system_init(void);

/** Called by Reset_Handler with main's return value.  Image-specific: the
 *  self-test exits through semihosting; the flash image resets. */
void port_main_returned(int status);

/** Called on any fault or unexpected interrupt, with the exception number
 *  (IPSR) and the fault status registers.  Image-specific; must not return. */
__attribute__((noreturn)) void port_fatal(uint32_t exception, uint32_t cfsr, uint32_t hfsr,
                                          uint32_t bfar);

/** Request a system reset (SCB.AIRCR.SYSRESETREQ). */
__attribute__((noreturn)) void port_reset(void);

#endif
