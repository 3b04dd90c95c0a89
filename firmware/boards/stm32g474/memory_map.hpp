// Memory map of the STM32G474 leader controller (the Cortex-M4 system registers are in
// ../cortex_m/system_registers.hpp). Only what the firmware touches is listed; each peripheral's own register
// offsets and bits live next to its driver.
//
// Sources. ST RM0440 (STM32G4 reference manual) §2.2.2 "Memory map and register boundary addresses" for the
// bases. Chapter numbers of RM0440 below are those of Rev 4 (USART §37, IWDG §42, FDCAN §44 checked against
// its pages; FLASH §5, PWR §6, RCC §7, GPIO §9, DMA §12, DMAMUX §13 by the manual's layout).
// No vendor header is used: Debian packages none for the G4, and the numbers are few enough to review here.
#pragma once

#include <cstdint>

#include "../cortex_m/system_registers.hpp"

namespace airec::board::stm32g474 {

// --- memories (RM0440 §2.2.2). The device has 512 KiB of flash and 80 + 16 KiB SRAM1/SRAM2 plus 32 KiB CCM
// SRAM; the linker script (stm32g474.ld) gives the image only the project's budget, 64 KiB / 16 KiB.
inline constexpr std::uintptr_t kFlashBase = 0x0800'0000u;
inline constexpr std::uintptr_t kSram1Base = 0x2000'0000u;

// --- APB1 (RM0440 §2.2.2, Table 4).
inline constexpr std::uintptr_t kIwdgBase = 0x4000'3000u;
inline constexpr std::uintptr_t kFdcan1Base = 0x4000'6400u;
inline constexpr std::uintptr_t kFdcanConfigBase = 0x4000'6500u;  // FDCAN_CKDIV, shared by the three FDCANs
inline constexpr std::uintptr_t kPwrBase = 0x4000'7000u;
inline constexpr std::uintptr_t kSramCanBase = 0x4000'A400u;  // FDCAN message RAM (0x350 bytes per instance)
// --- APB2.
inline constexpr std::uintptr_t kUsart1Base = 0x4001'3800u;
// --- AHB1.
inline constexpr std::uintptr_t kDma1Base = 0x4002'0000u;
inline constexpr std::uintptr_t kDmamux1Base = 0x4002'0800u;
inline constexpr std::uintptr_t kRccBase = 0x4002'1000u;
inline constexpr std::uintptr_t kFlashInterfaceBase = 0x4002'2000u;
// --- AHB2.
inline constexpr std::uintptr_t kGpioABase = 0x4800'0000u;

// The architectural system registers (SCB, SysTick, MPU, DWT, DEMCR) and reg32() are the Cortex-M's, not the
// board's: ../cortex_m/system_registers.hpp.
using cortex_m::reg32;

}  // namespace airec::board::stm32g474
