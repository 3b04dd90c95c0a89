// SysTick: the 1 kHz control tick and the board's monotonic clock, the Cortex-M one
// (../cortex_m/systick_clock.hpp) at HCLK = 170 MHz (170,000 counts a tick), so now_ns() resolves
// 100/17 = 5.9 ns. Start it after start_clock_tree() succeeded: the reload assumes HCLK = 170 MHz.
// Why SysTick and not DWT CYCCNT alone: CYCCNT wraps every 25 s, so a 64-bit clock from it would need a
// periodic extension anyway, and the loop needs the 1 kHz tick regardless. CYCCNT is on too
// (cycle_counter.hpp), for measuring in cycles.
#pragma once

#include "../cortex_m/systick_clock.hpp"

#include "clock_tree.hpp"

namespace airec::board::stm32g474 {

using SysTickClock = cortex_m::SysTickClock<kHclkHz>;
static_assert(airec::hal::MonotonicClock<SysTickClock>);

// The SysTick interrupt handler (in the vector table): counts the tick.
extern "C" void ISR_SysTick_Handler();

}  // namespace airec::board::stm32g474

// Instantiated once, in systick_clock.cpp.
extern template class airec::board::cortex_m::SysTickClock<airec::board::stm32g474::kHclkHz>;
