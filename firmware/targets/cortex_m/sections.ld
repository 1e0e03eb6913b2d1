/* Sections shared by the Cortex-M boards; the board script defines MEMORY (FLASH, RAM),
   __stack_size and includes this file. Layout: vectors and code in FLASH; .data (loaded from
   FLASH), .bss, .noinit (survives resets: the fault record) in RAM,
   above the stack. No heap: there
   is no heap section and no _end/end symbol, so anything that pulls in _sbrk fails to link. */
ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector : ALIGN(512)  /* VTOR.TBLOFF: the table size rounded up to a power of two */
  {
    __vector_table = .;
    KEEP(*(.isr_vector))
  } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    *(.glue_7) *(.glue_7t)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH

  .preinit_array : ALIGN(4)
  {
    PROVIDE_HIDDEN(__preinit_array_start = .);
    KEEP(*(.preinit_array*))
    PROVIDE_HIDDEN(__preinit_array_end = .);
  } > FLASH
  .init_array : ALIGN(4)
  {
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    PROVIDE_HIDDEN(__init_array_end = .);
  } > FLASH

  /* The stack first, at the bottom of RAM: an overflow runs into the unmapped space below RAM and
     faults (recorded, reset) instead of silently overwriting .bss. */
  .stack (NOLOAD) : ALIGN(8)
  {
    _sstack = .;
    . = . + __stack_size;
    . = ALIGN(8);
    _estack = .;
  } > RAM

  _sidata = LOADADDR(.data);
  .data : ALIGN(4)
  {
    _sdata = .;
    *(.data .data.*)
    . = ALIGN(4);
    _edata = .;
  } > RAM AT > FLASH
  __flash_end = LOADADDR(.data) + SIZEOF(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    _sbss = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    _ebss = .;
  } > RAM

  .noinit (NOLOAD) : ALIGN(4)
  {
    *(.noinit .noinit.*)
    . = ALIGN(4);
  } > RAM

  __ram_used_end = .;

  /DISCARD/ : { *(.ARM.attributes.discard) }
}
