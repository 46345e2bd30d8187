/*
 * startup.S - reset entry of the STM32F405 images.
 *
 * Written in assembly so that no floating-point instruction can run before the
 * FPU is enabled: the compiler may place VFP instructions (vpush, vmov) in any
 * C function built with -mfloat-abi=hard, and the FPU is off at reset
 * (CPACR = 0); the first VFP instruction would then fault with a NOCP usage
 * fault (CFSR 0x00080000).
 *
 * Order: stack pointer, FPU (CPACR CP10/CP11 full access, then DSB/ISB as the
 * Cortex-M4 TRM requires before the next FP instruction), copy .data from
 * flash, zero .bss, port_system_init() (clocks; C), main(), and
 * port_main_returned(status) with main's return value (the self-test image
 * exits through semihosting; the flash image resets).
 */
  .syntax unified
  .cpu cortex-m4
  .fpu fpv4-sp-d16
  .thumb

  .section .text.Reset_Handler,"ax",%progbits
  .global Reset_Handler
  .type Reset_Handler, %function
  .thumb_func
Reset_Handler:
  ldr r0, =_estack
  mov sp, r0

  /* CPACR (0xE000ED88): CP10 and CP11 = 0b11 (full access), bits 20-23. */
  ldr r0, =0xE000ED88
  ldr r1, [r0]
  orr r1, r1, #(0xF << 20)
  str r1, [r0]
  dsb
  isb

  /* Copy .data: words from _sidata (flash) to [_sdata, _edata) (RAM). */
  ldr r0, =_sidata
  ldr r1, =_sdata
  ldr r2, =_edata
1:
  cmp r1, r2
  bhs 2f
  ldr r3, [r0], #4
  str r3, [r1], #4
  b 1b
2:
  /* Zero .bss: [_sbss, _ebss). */
  ldr r1, =_sbss
  ldr r2, =_ebss
  movs r3, #0
3:
  cmp r1, r2
  bhs 4f
  str r3, [r1], #4
  b 3b
4:
  bl port_system_init
  bl main
  bl port_main_returned
5:
  b 5b
  .size Reset_Handler, . - Reset_Handler
  .ltorg

/* No crti/crtn (the images link with -nostartfiles): newlib's exit() calls
 * __libc_fini_array, which calls _fini.  C only, so nothing to run. */
  .section .text._init,"ax",%progbits
  .global _init
  .type _init, %function
  .thumb_func
_init:
  bx lr
  .size _init, . - _init

  .section .text._fini,"ax",%progbits
  .global _fini
  .type _fini, %function
  .thumb_func
_fini:
  bx lr
  .size _fini, . - _fini
