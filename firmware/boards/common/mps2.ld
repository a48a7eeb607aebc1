/* Linker script for the QEMU MPS2 boards (mps2-an386 Cortex-M4F, mps2-an500 Cortex-M7).
 * Code and constants at 0x00000000 (the boards' 4 MiB code SSRAM, loaded by qemu -kernel),
 * data, bss and stack at 0x20000000 (4 MiB SSRAM). A board with another memory map has its
 * own board.ld in its folder (firmware/boards/CMakeLists.txt picks it); the sections are
 * common (sections.ld). */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

INCLUDE sections.ld
