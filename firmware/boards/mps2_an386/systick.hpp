// SysTick: the 1 kHz control tick and the board's monotonic clock, the Cortex-M one
// (../cortex_m/systick_clock.hpp) at the AN386's 25 MHz CPU clock, so now_ns() resolves 40 ns. What is the
// board's own: the frequency, and the per-tick work its ISR does (the software watchdog, ISR_board_tick()).
#pragma once

#include "../cortex_m/systick_clock.hpp"

#include "memory_map.hpp"

namespace airec::board::mps2_an386 {

using SysTickClock = cortex_m::SysTickClock<kCoreClockHz>;
static_assert(airec::hal::MonotonicClock<SysTickClock>);

// The SysTick interrupt handler (in the vector table). Counts the tick, then calls ISR_board_tick().
extern "C" void ISR_SysTick_Handler();

// The board's per-tick work in ISR context (the software watchdog), defined in board.cpp. A direct call
// rather than a function pointer, so that the stack analysis sees the whole call graph.
void ISR_board_tick();

}  // namespace airec::board::mps2_an386

// Instantiated once, in systick.cpp.
extern template class airec::board::cortex_m::SysTickClock<airec::board::mps2_an386::kCoreClockHz>;
