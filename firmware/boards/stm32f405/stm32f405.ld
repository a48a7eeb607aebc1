/* Linker script for the STM32F405RG (Cortex-M4F; QEMU: -M netduinoplus2).
 * Flash 1 MiB at 0x08000000 (aliased at 0x0 when booting from flash; the vector table is
 * read there), SRAM 128 KiB at 0x20000000 (SRAM1 112 KiB + SRAM2 16 KiB, contiguous): .data,
 * .bss and the stack; CCM 64 KiB at 0x10000000 (core-coupled: the CPU only, no DMA): the
 * section .ccm, for buffers placed there by hand (__attribute__((section(".ccm"))), not
 * initialised by the startup code). The stack stays in SRAM because QEMU 7.2's netduinoplus2
 * maps no CCM (a write to 0x1000FFF0 is a BusFault there); on the chip it may move to CCM
 * (".stack ... > CCM"). No heap.
 * Symbols shared with firmware/boards/common (startup.cpp, common.cpp): __data_load__,
 * __data_start__/__data_end__, __bss_start__/__bss_end__, __stack_bottom__/__stack_top__. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

__stack_size__ = DEFINED(__stack_size__) ? __stack_size__ : 16K;

SECTIONS
{
  .isr_vector : ALIGN(512)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    KEEP(*(.init))
    KEEP(*(.fini))
  } > FLASH

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.*)
    KEEP(*(.quadfx.board))   /* "quadfx-board=<board>": read by quadfx-hil */
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .preinit_array : ALIGN(4)
  {
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > FLASH
  .init_array : ALIGN(4)
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH
  .fini_array : ALIGN(4)
  {
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
  } > FLASH

  .data : ALIGN(8)
  {
    __data_start__ = .;
    *(.data .data.*)
    . = ALIGN(8);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    __bss_start__ = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(8);
    __bss_end__ = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    __stack_bottom__ = .;
    . += __stack_size__;
    . = ALIGN(8);
    __stack_top__ = .;
  } > RAM

  .ccm (NOLOAD) : ALIGN(8)
  {
    *(.ccm .ccm.*)
  } > CCM

  /DISCARD/ : { *(.note.GNU-stack) }
}
