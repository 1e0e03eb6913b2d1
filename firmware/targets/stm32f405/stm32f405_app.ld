/* The joint application in the update slot (docs/FIRMWARE.md, "Flash map"): flash sectors 1-4
   (0x08004000, 112 KiB) behind the bootloader's sector 0. The 512 B `.image_header` first
   (image_header.cpp; make_image.py completes it into the .img), the vectors at 0x08004200
   (VTOR.TBLOFF: 512-aligned), then code and the .data load image. The budget (96 KiB after the
   header) is checked by image_report.py after the link; the slot's end and the parameter banks
   (sectors 10-11 from 0x080C0000) are asserted here. RAM: the lower 64 KiB (the bootloader's is
   above it), the bootloader's request word at the top of SRAM (tjc_boot_request,
   boot_request.hpp). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08004000, LENGTH = 112K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCMRAM (rw) : ORIGIN = 0x10000000, LENGTH = 64K
}
__stack_size = DEFINED(__stack_size) ? __stack_size : 4K;

SECTIONS
{
  .image_header : { KEEP(*(.image_header)) } > FLASH
}
INCLUDE sections.ld

__image_header = ADDR(.image_header);
ASSERT(__image_header == 0x08004000 && SIZEOF(.image_header) == 512,
       "the image header is 512 B at the slot's start (0x08004000)")
ASSERT(__vector_table == 0x08004200, "the vectors follow the header (boot::kStm32f405Slot)")
ASSERT(__flash_end <= 0x08020000, "the image runs past the slot (sectors 1-4)")
__param_bank_a = 0x080C0000;
ASSERT(__flash_end <= __param_bank_a,
       "the image reaches the parameter banks (flash sectors 10-11 from 0x080C0000)")
tjc_boot_request = ORIGIN(RAM) + LENGTH(RAM) - 4;
ASSERT(__ram_used_end <= 0x20010000,
       "RAM runs into the bootloader's (stm32f405_boot.ld): the fault record would not survive")
