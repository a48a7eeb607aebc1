/* Sections of every QEMU board image (included by the board's MEMORY script: mps2.ld, or
 * firmware/boards/<board>/board.ld): code and constants in FLASH, data, bss and stack in RAM.
 * No heap section: the image has no heap. */
__stack_size__ = DEFINED(__stack_size__) ? __stack_size__ : 64K;

SECTIONS
{
  .isr_vector : ALIGN(128)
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

  /DISCARD/ : { *(.note.GNU-stack) }
}
