/* The bootloader (main_boot.cpp, docs/FIRMWARE.md "Firmware update over CAN"): flash sector 0
   (0x08000000, 16 KiB: its budget, and the linker refuses more). Its RAM is the upper half of
   SRAM1, away from the application's (which starts at 0x20000000): the application's .noinit
   (the fault record, the boot note) survives a reset through the bootloader, whose startup
   initialises only its own region. The request word at the top of SRAM (boot_request.hpp) is in
   neither. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 16K
  RAM   (rwx) : ORIGIN = 0x20010000, LENGTH = 64K - 4
  CCMRAM (rw) : ORIGIN = 0x10000000, LENGTH = 64K
}
__stack_size = DEFINED(__stack_size) ? __stack_size : 4K;
INCLUDE sections.ld

ASSERT(__vector_table == 0x08000000, "the bootloader's vectors start flash (reset, BOOT0 = 0)")
tjc_boot_request = 0x2001FFFC;
ASSERT(__ram_used_end <= tjc_boot_request, "RAM runs into the request word")
