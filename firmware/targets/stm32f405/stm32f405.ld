/* STM32F405RG/VG (RM0090 2.3, 2.4): 1 MiB flash at 0x08000000 (sectors 0-3 16 KiB, 4 64 KiB,
   5-11 128 KiB), 112 + 16 KiB SRAM1/2 at 0x20000000, 64 KiB CCM at 0x10000000 (unused).
   The image uses flash sectors 0-3 (64 KiB: its budget); sectors 10 and 11 (0x080C0000 on) are
   the parameter banks A and B (main_joint.cpp): asserted below, the image never reaches them.
   The budgets (64 KiB flash, 16 KiB static RAM incl. stack) are checked after the link by
   image_report.py, not here, so an over-budget build says by how much. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCMRAM (rw) : ORIGIN = 0x10000000, LENGTH = 64K
}
__stack_size = DEFINED(__stack_size) ? __stack_size : 4K;
INCLUDE sections.ld

__param_bank_a = 0x080C0000;
ASSERT(__flash_end <= __param_bank_a,
       "the image reaches the parameter banks (flash sectors 10-11 from 0x080C0000)")
