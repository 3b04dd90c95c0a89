// The Cortex-M4 cycle counter (DWT CYCCNT, ARMv7-M ARM C1.8): core clock cycles, wrapping every 25.3 s at
// 170 MHz. Used for short busy-waits during clock bring-up and, on hardware, to measure a control tick in
// cycles (what the emulator's instruction count can only estimate; docs/firmware.md).
#pragma once

#include <cstdint>

#include "memory_map.hpp"

namespace airec::board::stm32g474 {

inline void enable_cycle_counter() {
  reg32(cortex_m::kDemcr) |= cortex_m::kDemcrTrcEna;  // the DWT is powered only with TRCENA (C1.6.5)
  reg32(cortex_m::kDwtCyccnt) = 0;
  reg32(cortex_m::kDwtCtrl) |= cortex_m::kDwtCtrlCycCntEna;
}

inline std::uint32_t cycle_count() {
  return reg32(cortex_m::kDwtCyccnt);
}

// Busy-waits at least `cycles` core cycles (unsigned difference: correct across one wrap).
inline void wait_cycles(std::uint32_t cycles) {
  const std::uint32_t start = cycle_count();
  while (cycle_count() - start < cycles) {
  }
}

}  // namespace airec::board::stm32g474
