/* Memory map of qemu's mps2-an386 (ARM MPS2 with the AN386 FPGA image,
 * Cortex-M4F), as qemu models it (hw/arm/mps2.c, shared with AN385):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MiB   code ("flash"; boot at 0)
 *   0x00400000 .. 0x007fffff  mirror of SSRAM1
 *   0x01000000 .. 0x01003fff  block RAM, 16 KiB (unused here)
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2&3, 4 MiB  data
 *   0x20400000 .. 0x207fffff  mirror of SSRAM2&3
 *   0x21000000 .. 0x21ffffff  PSRAM, 16 MiB (unused here)
 * In qemu all of it is RAM; we use SSRAM1 as if it were flash (text, rodata,
 * and the initial values of .data, copied out by Reset_Handler) so the image
 * is laid out like one for a real M4F part.
 *
 * RAM layout: the stack comes first, at the bottom of SSRAM2&3, so an
 * overflow runs off the bottom of RAM instead of silently into .data/.bss
 * (on a real part with nothing mapped below RAM that faults; on qemu the
 * region below is an "unimplemented device" that ignores writes).
 */
ENTRY(Reset_Handler)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rw)  : ORIGIN = 0x20000000, LENGTH = 4M
}

/* Main stack size; the image's CMake sets it with --defsym. */
__stack_size__ = DEFINED(__stack_size__) ? __stack_size__ : 0x8000;

SECTIONS
{
  .isr_vector ORIGIN(CODE) :
  {
    KEEP(*(.isr_vector))
  } > CODE

  .text :
  {
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > CODE

  /* Unwind tables: with -fno-exceptions our code only marks frames
   * "cannot unwind", but library objects may carry entries. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > CODE

  .preinit_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > CODE

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT_BY_INIT_PRIORITY(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > CODE

  /* Never run (no exit path runs destructors) but kept so nothing is
   * silently discarded. */
  .fini_array :
  {
    . = ALIGN(4);
    KEEP(*(SORT_BY_INIT_PRIORITY(.fini_array.*)))
    KEEP(*(.fini_array))
  } > CODE

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_limit__ = .;
    . += __stack_size__;
    . = ALIGN(8);              /* AAPCS: SP 8-byte aligned at entry */
    __stack_top__ = .;
  } > RAM

  .data :
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > CODE
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  /* No heap: nothing defines `end` or a heap region, and _sbrk traps. */

  /* Debug sections stay at address 0 as usual. */
  .ARM.attributes 0 : { KEEP(*(.ARM.attributes)) }
}
