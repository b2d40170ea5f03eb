/* Memory map of QEMU's mps2-an500 (ARM MPS2 board, AN500 FPGA image, Cortex-M7), as
   `info mtree` in QEMU's monitor shows it:
     0x00000000  4 MiB  ZBT SSRAM1     the image (code, read-only data, the model, the pair)
     0x20000000  4 MiB  ZBT SSRAM2&3   statics and the stack
     0x60000000 16 MiB  PSRAM          the heap (src/main.rs hands it to the allocator)
   QEMU loads the ELF into SSRAM1; cortex-m-rt copies .data into RAM at reset. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
