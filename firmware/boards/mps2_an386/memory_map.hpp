// Memory map and register addresses of the emulated board: ARM MPS2 with the AN386 FPGA image (Cortex-M4F),
// as QEMU 7.2's `-M mps2-an386` models it.
//
// Sources: ARM Application Note AN386 ("ARM Cortex-M4 SMM on V2M-MPS2"), table "Memory map"; ARM DDI 0479C
// (Cortex-M System Design Kit TRM), section 4.3 "UART". The architectural registers are in
// ../cortex_m/system_registers.hpp. Only what the firmware uses is listed.
#pragma once

#include <cstdint>

#include "../cortex_m/system_registers.hpp"

namespace airec::board::mps2_an386 {

// --- memories. QEMU's ZBT SSRAM1 at 0x0 (4 MiB) plays the flash, SSRAM2/3 at 0x20000000 (4 MiB) the RAM. The
// linker script gives the image only the budget of the real target (64 KiB / 16 KiB): see mps2_an386.ld.
inline constexpr std::uintptr_t kFlashBase = 0x0000'0000u;
inline constexpr std::uintptr_t kRamBase = 0x2000'0000u;

// --- clocks. AN386: the CPU and the APB peripherals run from the 25 MHz FPGA system clock (QEMU:
// SYSCLK_FRQ).
inline constexpr std::uint32_t kCoreClockHz = 25'000'000u;
inline constexpr std::uint32_t kApbClockHz = 25'000'000u;

// --- APB peripherals (AN386 memory map). UART0..2 are the ones QEMU connects to -serial 0..2.
inline constexpr std::uintptr_t kUart0Base =
    0x4000'4000u;  // Dynamixel bus (a QEMU chardev in the next issue)
inline constexpr std::uintptr_t kUart1Base = 0x4000'5000u;  // host link (CAN frames over UART)
inline constexpr std::uintptr_t kUart2Base = 0x4000'6000u;
// External interrupt numbers of UART1 (QEMU 7.2 hw/arm/mps2.c, as AN386's interrupt map: UARTn RX = 2n, TX =
// 2n + 1 for n = 0..2).
inline constexpr int kUart1RxIrq = 2;
inline constexpr int kUart1TxIrq = 3;

// The architectural system registers (SCB, SysTick, NVIC, MPU) and reg32() are the Cortex-M's, not the
// board's: ../cortex_m/system_registers.hpp.
using cortex_m::reg32;

}  // namespace airec::board::mps2_an386
