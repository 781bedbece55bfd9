/* QEMU mps2-an386: 4 MiB SSRAM at 0x0 (code, used as flash) and 4 MiB SSRAM at 0x2000_0000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
