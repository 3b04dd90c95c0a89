#include "systick_clock.hpp"

namespace airec::board::cortex_m {

volatile std::uint32_t g_systick_ticks_low = 0;
volatile std::uint32_t g_systick_ticks_high = 0;

}  // namespace airec::board::cortex_m
