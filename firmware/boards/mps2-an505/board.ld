/* Linker script for QEMU's mps2-an505 (Cortex-M33, booted in the Secure state, which fetches
 * its vector table at 0x10000000): code and constants in the Secure alias of the 4 MiB code
 * SSRAM (0x10000000), data, bss and stack in the Secure alias of SSRAM2 (0x38000000, 2 MiB). */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x10000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x38000000, LENGTH = 2M
}

INCLUDE sections.ld
