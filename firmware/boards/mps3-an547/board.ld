/* Linker script for QEMU's mps3-an547 (Cortex-M55, booted in the Secure state): code and
 * constants in the Secure alias of the 512 KiB ITCM (0x10000000); data, bss and stack in the
 * board's Secure DDR (0x70000000, 4 MiB used: the benchmark's float baselines need more than
 * the 512 KiB DTCM). QEMU counts instructions, not memory wait states. */
ENTRY(Reset_Handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x10000000, LENGTH = 512K
  RAM   (rwx) : ORIGIN = 0x70000000, LENGTH = 4M
}

INCLUDE sections.ld
