/* Linker script of the leader controller on the STM32G474 (RM0440 §2.2.2: flash at 0x08000000, SRAM1 at
 * 0x20000000).
 *
 * The regions are the firmware's BUDGET, not the device's memories (512 KiB flash, 80 KiB SRAM1): 64 KiB of
 * flash and 16 KiB of RAM, the same budget as the emulated board, so an image over budget fails to link
 * ("region FLASH overflowed"). The calibration blob has its page at 0x08010000 (CALIB below); the rest of the
 * flash is for a bootloader; the rest of
 * SRAM1, SRAM2 and CCM SRAM are unused. (2026-12-12)
 *
 * RAM layout, lowest address first: [stack guard 32 B][stack][.data][.bss][.noinit][unused]. The stack grows
 * down into the guard, a no-access MPU region, and faults there instead of overwriting .data. .noinit holds the
 * fault record that must survive a reset: startup neither loads nor zeroes it. There is no heap: no `end`
 * symbol, no heap section, and the firmware links with --wrap on every allocator.
 */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 64K
  /* The calibration blob (docs/calibration.md), flashed on its own (`flash_calibration_stm32g474`, OpenOCD) and
   * never by the image: nothing is linked here, so programming the ELF does not erase it. 4 KiB right after
   * the image's budget: one page in single-bank mode (4 KiB pages), two in the factory dual-bank mode (2 KiB
   * pages), aligned either way (RM0440 §5.3.1). The largest blob (kCalibrationBlobMaxBytes, 8 joints) is
   * 1676 bytes. (2026-12-12) */
  CALIB (r)   : ORIGIN = 0x08010000, LENGTH = 4K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 16K
}

/* leader_main.cpp reads the blob between these two. */
__calibration_start__ = ORIGIN(CALIB);
__calibration_end__ = ORIGIN(CALIB) + LENGTH(CALIB);

/* The stack reserve; tests/firmware checks the worst-case stack figure against it. */
AIREC_STACK_BYTES = DEFINED(AIREC_STACK_BYTES) ? AIREC_STACK_BYTES : 4K;

ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector :
  {
    . = ALIGN(512);          /* VTOR alignment: 118 vectors (472 bytes) round up to 512 */
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  /* Unwind tables of library objects built with them; our code has none (-fno-exceptions). */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .preinit_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array*))
    __preinit_array_end = .;
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    __init_array_end = .;
  } > FLASH

  /* Destructors never run (main does not return), so nothing is kept for them. */
  /DISCARD/ : { *(.fini_array*) *(.fini) }

  /* The bottom 32 bytes are a no-access MPU region (startup.cpp): an overflow faults at once. */
  .stack (NOLOAD) :
  {
    . = ALIGN(32);
    __stack_guard_start__ = .;
    . = . + 32;
    __stack_start__ = .;
    . = . + AIREC_STACK_BYTES;
    . = ALIGN(8);
    __stack_end__ = .;
  } > RAM

  .data :
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM AT > FLASH
  __data_load__ = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  .noinit (NOLOAD) :
  {
    . = ALIGN(4);
    *(.noinit .noinit.*)
    . = ALIGN(4);
  } > RAM

  .ARM.attributes 0 : { *(.ARM.attributes) }
}

ASSERT(__stack_guard_start__ == ORIGIN(RAM), "the stack must sit at the bottom of RAM, under .data")
ASSERT(__stack_end__ - __stack_start__ >= 1K, "stack reserve too small")
ASSERT(ADDR(.isr_vector) == ORIGIN(FLASH), "the vector table must start the flash (VTOR and the boot alias)")
ASSERT(ORIGIN(CALIB) >= ORIGIN(FLASH) + LENGTH(FLASH), "the calibration page must lie beyond the image")
