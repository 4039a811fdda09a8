/* QEMU's mps2-an386 (Cortex-M4F): code and constants in SSRAM1 at 0x00000000 (4 MiB), data and the
   stack in SSRAM2/3 at 0x20000000 (4 MiB). The vector table comes first. */
MEMORY {
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  DATA (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(reset)
SECTIONS {
  .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) . = ALIGN(4); } > CODE
  .data : { __data_start = .; *(.data*) . = ALIGN(4); __data_end = .; } > DATA AT > CODE
  __data_load = LOADADDR(.data);
  .bss (NOLOAD) : { __bss_start = .; *(.bss*) *(COMMON) . = ALIGN(4); __bss_end = .; } > DATA
  __stack_top = ORIGIN(DATA) + LENGTH(DATA);
}
