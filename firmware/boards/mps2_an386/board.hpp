// The emulated leader controller board, MPS2 + AN386 (Cortex-M4F, 25 MHz) under qemu-system-arm -M
// mps2-an386. One object per peripheral, bound at compile time: the application is templated on these types.
#pragma once

#include <cstdint>

#include "../cortex_m/startup.hpp"

#include "cmsdk_uart.hpp"
#include "memory_map.hpp"
#include "software_watchdog.hpp"
#include "systick.hpp"

namespace airec::board::mps2_an386 {

// Rates. The Dynamixel bus is 4 Mbit/s on the real leader; see cmsdk_uart.hpp for why 1 Mbit/s here.
inline constexpr std::uint32_t kDynamixelBaud = 1'000'000;
// The host link's UART (uart_can_port.hpp) at the CMSDK UART's fastest rate, BAUDDIV = 16: one LeaderState is
// ~75 carrier bytes per 1 ms tick, 750 kbit/s at 10 bits a byte, which 115200 Bd could not carry (QEMU
// ignores the rate; a real CMSDK UART at 25 MHz would not).
inline constexpr std::uint32_t kHostLinkBaud = 1'562'500;

struct Board {
  SysTickClock clock;
  SoftwareWatchdog watchdog;
  CmsdkUart dynamixel_uart{kUart0Base};
  CmsdkUart host_uart{kUart1Base};
};

// The one board instance (static storage, no heap).
Board& board();

// Brings up the clock tick and both UARTs (the watchdog is armed by the application when its loop starts).
// Returns false if a peripheral did not accept its configuration.
bool board_init();

// Bytes of the stack reserved by the linker script (mps2_an386.ld), and of it ever used since reset (highest
// address below the top that lost its paint): the Cortex-M startup's (../cortex_m/startup.hpp).
using cortex_m::stack_high_water_bytes;
using cortex_m::stack_reserved_bytes;

// Ends the emulation with an exit code (semihosting); on the real board this will be a reset.
[[noreturn]] void board_exit(int code);

// Exit codes of the emulated board besides the application's own 0 (pass) and 1 (fail).
inline constexpr int kExitWatchdogExpired = 3;
inline constexpr int kExitHardFault = 98;
inline constexpr int kExitUnexpectedException = 99;

}  // namespace airec::board::mps2_an386
