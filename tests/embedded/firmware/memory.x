/* QEMU `-machine mps2-an386` (ARM MPS2 with the AN386 Cortex-M4F image), after QEMU's hw/arm/mps2.c:
 * SSRAM1, 4 MiB at 0x0000_0000, holds the code and the vector table (QEMU loads the ELF there);
 * SSRAM2/3, 4 MiB at 0x2000_0000, is the data RAM. The stack starts at the top of RAM. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
