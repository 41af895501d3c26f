/* mps2-an386 in QEMU: 4 MiB of code memory at 0, 4 MiB of SRAM at
   0x2000_0000 (the emulator's, far more than the reference processor's
   128 KiB; the budget profile is memory-budget.x; build.rs installs one of them as memory.x). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM   : ORIGIN = 0x20000000, LENGTH = 4096K
}
