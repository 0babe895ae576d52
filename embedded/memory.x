/* STM32F405RG (Netduino Plus 2): 1 MiB flash; the contiguous SRAM1 + SRAM2 (112 + 16
   KiB). The 64 KiB core-coupled RAM at 0x1000_0000 is not used. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
