// Memory map and register addresses of the emulated board: ARM MPS2 with the AN386 FPGA image (Cortex-M4F),
// as QEMU 7.2's `-M mps2-an386` models it.
//
// Sources: ARM Application Note AN386 ("ARM Cortex-M4 SMM on V2M-MPS2"), table "Memory map"; ARM DDI 0479C
// (Cortex-M System Design Kit TRM), section 4.3 "UART"; ARMv7-M ARM (DDI 0403E) B3.2 (SCB) and B3.3
// (SysTick). Only what the firmware uses is listed.
#pragma once

#include <cstdint>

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

// --- System Control Space (ARMv7-M).
inline constexpr std::uintptr_t kSysTickCsr = 0xE000'E010u;  // control and status
inline constexpr std::uintptr_t kSysTickRvr = 0xE000'E014u;  // reload value (24 bits)
inline constexpr std::uintptr_t kSysTickCvr = 0xE000'E018u;  // current value (counts down)
inline constexpr std::uintptr_t kNvicIser0 = 0xE000'E100u;   // set-enable, IRQ 0..31 (ARMv7-M B3.4)
inline constexpr std::uintptr_t kNvicIcer0 = 0xE000'E180u;   // clear-enable
inline constexpr std::uintptr_t kNvicIcpr0 = 0xE000'E280u;   // clear-pending
inline constexpr std::uintptr_t kNvicIpr0 = 0xE000'E400u;    // one priority byte per IRQ
inline constexpr std::uintptr_t kScbIcsr = 0xE000'ED04u;
inline constexpr std::uintptr_t kScbVtor = 0xE000'ED08u;
inline constexpr std::uintptr_t kScbCcr = 0xE000'ED14u;
inline constexpr std::uintptr_t kScbShpr3 = 0xE000'ED20u;  // priorities of PendSV [23:16] and SysTick [31:24]
inline constexpr std::uintptr_t kScbCfsr = 0xE000'ED28u;   // configurable fault status (MMFSR|BFSR|UFSR)
inline constexpr std::uintptr_t kScbHfsr = 0xE000'ED2Cu;
inline constexpr std::uintptr_t kScbBfar = 0xE000'ED38u;
inline constexpr std::uintptr_t kScbCpacr = 0xE000'ED88u;
inline constexpr std::uintptr_t kMpuCtrl = 0xE000'ED94u;  // PMSAv7 MPU (ARMv7-M ARM B3.5)
inline constexpr std::uintptr_t kMpuRbar = 0xE000'ED9Cu;
inline constexpr std::uintptr_t kMpuRasr = 0xE000'EDA0u;

inline constexpr std::uint32_t kSysTickEnable = 1u << 0;
inline constexpr std::uint32_t kSysTickTickInt = 1u << 1;
inline constexpr std::uint32_t kSysTickClkSourceCpu = 1u << 2;
inline constexpr std::uint32_t kSysTickMaxReload = 0x00FF'FFFFu;
inline constexpr std::uint32_t kScbIcsrPendStSet = 1u << 26;  // reads 1 while SysTick is pending
inline constexpr std::uint32_t kCcrDivByZeroTrap = 1u << 4;
inline constexpr std::uint32_t kCpacrCp10Cp11Full = 0xFu << 20;
inline constexpr std::uint32_t kMpuCtrlEnable = 1u << 0;
inline constexpr std::uint32_t kMpuCtrlPrivDefEna = 1u << 2;  // the default map for everything else
inline constexpr std::uint32_t kMpuRbarValid = 1u << 4;
inline constexpr std::uint32_t kMpuRasrEnable = 1u << 0;
inline constexpr std::uint32_t kMpuRasrSize32Bytes = 4u << 1;    // SIZE = log2(32) - 1
inline constexpr std::uint32_t kMpuRasrExecuteNever = 1u << 28;  // AP = 0b000: no access

// A memory-mapped 32-bit register.
inline volatile std::uint32_t& reg32(std::uintptr_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

}  // namespace airec::board::mps2_an386
