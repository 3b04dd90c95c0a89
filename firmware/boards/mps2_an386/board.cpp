#include "board.hpp"

#include "semihosting.hpp"

namespace airec::board::mps2_an386 {
namespace {
Board g_board;
}  // namespace

Board& board() {
  return g_board;
}

bool board_init() {
  bool ok = g_board.dynamixel_uart.init(kDynamixelBaud, kApbClockHz) == UartStatus::kOk;
  ok = g_board.host_uart.init(kHostLinkBaud, kApbClockHz) == UartStatus::kOk && ok;
  ok = g_board.clock.start() && ok;
  return ok;
}

// ISR context (called by ISR_SysTick_Handler).
void ISR_board_tick() {
  if (g_board.watchdog.ISR_tick()) {
    // The emulator's stand-in for a watchdog reset: say so and stop with a code the test harness recognises.
    semihosting::write0("WATCHDOG EXPIRED: the loop stopped kicking (a stage did not check in)\n");
    semihosting::exit(kExitWatchdogExpired);
  }
}

void board_exit(int code) {
  semihosting::exit(code);
}

}  // namespace airec::board::mps2_an386
