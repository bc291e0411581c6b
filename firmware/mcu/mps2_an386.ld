/* Linker script of the Cortex-M4F image for QEMU's mps2-an386 (ARM MPS2 + AN386).
 *
 * Memory map of the AN386 FPGA image (Application Note 386; QEMU hw/arm/mps2.c): code in
 * ZBT SSRAM1 at 0x00000000 (4 MiB, where the vector table must be at reset, VTOR = 0), data
 * in ZBT SSRAM2/3 at 0x20000000 (4 MiB). The stack grows down from the top of SSRAM2/3.
 *
 * The image must also fit the part it stands for: the link fails when its flash (code,
 * constants, .data's initial values) exceeds PSOCAL_FLASH_BUDGET or its static RAM (.data and
 * .bss) exceeds PSOCAL_RAM_BUDGET. The stack is not static RAM and has its own budget. */

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* An image may set other budgets with --defsym (the application image: its board's part). */
PSOCAL_FLASH_BUDGET = DEFINED(PSOCAL_FLASH_BUDGET) ? PSOCAL_FLASH_BUDGET : 64K;
PSOCAL_RAM_BUDGET = DEFINED(PSOCAL_RAM_BUDGET) ? PSOCAL_RAM_BUDGET : 16K;
__stack_size = 16K;

ENTRY(Reset_Handler)

SECTIONS
{
  .vectors :
  {
    KEEP(*(.vectors))
    KEEP(*(.vectors.irq))  /* external interrupts, right after the 16 core vectors */
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  __stack_limit = __stack_top - __stack_size;

  /DISCARD/ : { *(.fini_array*) *(.preinit_array*) }
}

ASSERT(__bss_end <= __stack_limit, "static RAM runs into the stack")
ASSERT(__data_load + SIZEOF(.data) - ORIGIN(FLASH) <= PSOCAL_FLASH_BUDGET,
       "the image exceeds its flash budget (PSOCAL_FLASH_BUDGET)")
ASSERT(__bss_end - ORIGIN(RAM) <= PSOCAL_RAM_BUDGET,
       "the image exceeds its static RAM budget (PSOCAL_RAM_BUDGET)")
