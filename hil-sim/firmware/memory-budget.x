/* The budget profile (feature `budget`): the reference processor's
   memory for the flight core — 1 MiB of flash, of which the last 320 KiB
   hold the tables (fsw_core::nv, section .nv), and the flight core's
   64 KiB share of the 128 KiB SRAM, stack included. A build whose static
   RAM and stack do not fit fails to link ("region RAM overflowed").
   Addresses are mps2-an386's, so that the image still runs in QEMU. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 704K
  NVM   : ORIGIN = 0x000B0000, LENGTH = 320K
  RAM   : ORIGIN = 0x20000000, LENGTH = 64K
}

SECTIONS
{
  .nv (NOLOAD) : ALIGN(4)
  {
    *(.nv .nv.*);
  } > NVM
} INSERT AFTER .rodata;
/* After .rodata, not .bss: cortex-m-rt ends its zeroed .bss at the
   location after any section inserted after .bss (it would then zero up
   to the table storage's end, and fault). */

/* The stack is at most 8 KiB: that much must stay free above .bss. */
_stack_budget = 8K;
ASSERT(ORIGIN(RAM) + LENGTH(RAM) - _stack_budget >= __ebss,
       "the flight core's static RAM leaves less than 8 KiB of the 64 KiB for the stack");
