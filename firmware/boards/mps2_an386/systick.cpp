#include "systick.hpp"

template class airec::board::cortex_m::SysTickClock<airec::board::mps2_an386::kCoreClockHz>;

namespace airec::board::mps2_an386 {

// ISR context.
extern "C" void ISR_SysTick_Handler() {
  cortex_m::count_systick_tick();
  ISR_board_tick();
}

}  // namespace airec::board::mps2_an386
