/* ARM MPS2 with the AN385 FPGA image (Cortex-M3, QEMU machine mps2-an385): 4 MiB ZBT SSRAM1 at
   0x00000000 holds code and vectors (QEMU loads the ELF there), 4 MiB SSRAM2/3 at 0x20000000. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4096K
}
__stack_size = DEFINED(__stack_size) ? __stack_size : 8K;
INCLUDE sections.ld
