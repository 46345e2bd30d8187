/*
 * stm32f405.ld - memory map of the STM32F405 (RM0090 section 2.3, datasheet DS8626):
 * 1 MiB flash at 0x08000000, 128 KiB SRAM1+SRAM2 at 0x20000000 (contiguous),
 * 64 KiB CCM RAM at 0x10000000 (data bus only; not used).
 *
 * Layout: vector table first in flash (the core fetches the initial SP and the
 * reset vector from 0x08000000, aliased at 0 when booting from flash), code and
 * read-only data, then the initial values of .data (copied to RAM by
 * Reset_Handler), .bss (zeroed by Reset_Handler), a heap for newlib (the
 * self-test image's semihosting printf only; the flash image must not use it),
 * and the main stack at the top of RAM.
 */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}

/* Main stack size reserved at the top of RAM; the link fails if RAM overflows. */
_stack_size = 8K;
_estack = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
  .isr_vector : ALIGN(4)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .init_array : ALIGN(4) {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  .preinit_array : ALIGN(4) {
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > FLASH
  .fini_array : ALIGN(4) {
    __fini_array_start = .;
    KEEP(*(.fini_array))
    __fini_array_end = .;
  } > FLASH

  _sidata = LOADADDR(.data);
  .data : ALIGN(4)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(4)
  {
    _sbss = .;
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
    __bss_end__ = .;
  } > RAM

  /* newlib's _sbrk grows the heap from `end` towards the stack. */
  .heap (NOLOAD) : ALIGN(8)
  {
    end = .;
    _end = .;
    __end__ = .;
  } > RAM

  /* Reserve the stack so that the link fails when .data + .bss leave no room. */
  .stack (NOLOAD) : ALIGN(8)
  {
    . = . + _stack_size;
  } > RAM
  ASSERT(ADDR(.stack) + SIZEOF(.stack) <= _estack, "RAM overflow: no room for the stack")

  /DISCARD/ : { *(.note.GNU-stack) }
}
