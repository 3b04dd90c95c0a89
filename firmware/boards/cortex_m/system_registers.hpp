// The Cortex-M4 system registers every board uses: the System Control Space of the ARMv7-M architecture
// (ARM DDI 0403E: B3.2 SCB, B3.3 SysTick, B3.4 NVIC, B3.5 MPU, C1.6.5 DEMCR, C1.8 DWT), the same addresses on
// every vendor's part. The boards' memory_map.hpp list only what is theirs (memories, peripherals, clocks).
#pragma once

#include <cstdint>

namespace airec::board::cortex_m {

inline constexpr std::uintptr_t kDwtCtrl = 0xE000'1000u;     // C1.8.7: CYCCNTENA is bit 0
inline constexpr std::uintptr_t kDwtCyccnt = 0xE000'1004u;   // C1.8.8: core clock cycles, wraps at 2^32
inline constexpr std::uintptr_t kSysTickCsr = 0xE000'E010u;  // control and status
inline constexpr std::uintptr_t kSysTickRvr = 0xE000'E014u;  // reload value (24 bits)
inline constexpr std::uintptr_t kSysTickCvr = 0xE000'E018u;  // current value (counts down)
inline constexpr std::uintptr_t kNvicIser0 = 0xE000'E100u;   // set-enable, IRQ 0..31
inline constexpr std::uintptr_t kNvicIcer0 = 0xE000'E180u;   // clear-enable
inline constexpr std::uintptr_t kNvicIcpr0 = 0xE000'E280u;   // clear-pending
inline constexpr std::uintptr_t kNvicIpr0 = 0xE000'E400u;    // one priority byte per IRQ
inline constexpr std::uintptr_t kScbIcsr = 0xE000'ED04u;
inline constexpr std::uintptr_t kScbVtor = 0xE000'ED08u;
inline constexpr std::uintptr_t kScbAircr = 0xE000'ED0Cu;
inline constexpr std::uintptr_t kScbCcr = 0xE000'ED14u;
inline constexpr std::uintptr_t kScbShpr3 = 0xE000'ED20u;  // priorities of PendSV [23:16] and SysTick [31:24]
inline constexpr std::uintptr_t kScbCfsr = 0xE000'ED28u;   // configurable fault status (MMFSR|BFSR|UFSR)
inline constexpr std::uintptr_t kScbHfsr = 0xE000'ED2Cu;
inline constexpr std::uintptr_t kScbBfar = 0xE000'ED38u;
inline constexpr std::uintptr_t kScbCpacr = 0xE000'ED88u;
inline constexpr std::uintptr_t kMpuCtrl = 0xE000'ED94u;  // PMSAv7 MPU
inline constexpr std::uintptr_t kMpuRbar = 0xE000'ED9Cu;
inline constexpr std::uintptr_t kMpuRasr = 0xE000'EDA0u;
inline constexpr std::uintptr_t kDemcr = 0xE000'EDFCu;  // C1.6.5: TRCENA (bit 24) powers the DWT

inline constexpr std::uint32_t kDwtCtrlCycCntEna = 1u << 0;
inline constexpr std::uint32_t kDemcrTrcEna = 1u << 24;
inline constexpr std::uint32_t kSysTickEnable = 1u << 0;
inline constexpr std::uint32_t kSysTickTickInt = 1u << 1;
inline constexpr std::uint32_t kSysTickClkSourceCpu = 1u << 2;  // the core clock; 0 is the vendor's reference
inline constexpr std::uint32_t kSysTickMaxReload = 0x00FF'FFFFu;
inline constexpr std::uint32_t kScbIcsrPendStSet = 1u << 26;   // reads 1 while SysTick is pending
inline constexpr std::uint32_t kAircrVectKey = 0x05FAu << 16;  // B3.2.6: writes without the key are ignored
inline constexpr std::uint32_t kAircrSysResetReq = 1u << 2;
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

}  // namespace airec::board::cortex_m
