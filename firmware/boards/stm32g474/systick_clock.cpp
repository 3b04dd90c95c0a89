#include "systick_clock.hpp"

template class airec::board::cortex_m::SysTickClock<airec::board::stm32g474::kHclkHz>;

namespace airec::board::stm32g474 {

// ISR context.
extern "C" void ISR_SysTick_Handler() {
  cortex_m::count_systick_tick();
}

}  // namespace airec::board::stm32g474
