// The real leader controller board: an STM32G474 (Cortex-M4F, 170 MHz). One object per peripheral, bound at
// compile time: the application is templated on these types (firmware/app).
//
// NOT RUN ON SILICON (2026-12-12): this port compiles, links, fits its budget and passes the heap, symbol and
// worst-case stack checks (tests/firmware/check_stm32g474.sh); no emulator models the G474, and no board has
// run it yet. See docs/firmware.md, "STM32G474 port".
//
// Pinout (alternate functions from the datasheet DS12288, "Alternate function" table; 64-pin and larger
// packages):
//   PA9   USART1_TX  AF7  Dynamixel TTL data line, single-wire half-duplex, 4 Mbit/s. Push-pull while the
//                         USART transmits and released otherwise (HDSEL); the internal pull-up holds the idle
//                         line high. RM0440 suggests open drain with an external pull-up for single-wire
//                         mode; at 4 Mbit/s an open-drain edge needs a pull-up well under 1 kOhm, so we drive
//                         both edges and rely on the protocol (nobody answers while we send). A series
//                         resistor or a 74LVC-class buffer on the board changes nothing here.
//   PA11  FDCAN1_RX  AF9  host link, to a CAN FD transceiver rated for 5 Mbit/s
//   PA12  FDCAN1_TX  AF9
//   PF0/PF1 OSC_IN/OSC_OUT: the 24 MHz crystal (HSE), no alternate function to select
//   PA13/PA14 SWDIO/SWCLK: left as after reset, for the debugger (OpenOCD, ST-LINK)
//   PA0   input, pull-up: the arm-side strap. Open (high) = left arm, tied to GND = right arm. It picks the
//         host link's identifiers (docs/protocol.md); the two controllers run the same image and blob format.
// Not PB8/PB9 for FDCAN1: PB8 is also BOOT0, sampled at reset while the factory option bytes have
// nSWBOOT0 = 1, and a CAN transceiver's RXD idles high, which would start the system bootloader instead.
#pragma once

#include <cstdint>

#include "../cortex_m/startup.hpp"

#include "clock_tree.hpp"
#include "fdcan1.hpp"
#include "gpio.hpp"
#include "iwdg.hpp"
#include "memory_map.hpp"
#include "systick_clock.hpp"
#include "usart1_half_duplex.hpp"

namespace airec::board::stm32g474 {

inline constexpr AlternateFunctionPin kDynamixelDataPin{
    kGpioABase, 9, 7, OutputType::kPushPull, Pull::kUp, Speed::kVeryHigh};
inline constexpr AlternateFunctionPin kHostCanRxPin{
    kGpioABase, 11, 9, OutputType::kPushPull, Pull::kNone, Speed::kVeryHigh};
inline constexpr std::uintptr_t kArmSideStrapPort = kGpioABase;
inline constexpr std::uint8_t kArmSideStrapPin = 0;
inline constexpr AlternateFunctionPin kHostCanTxPin{
    kGpioABase, 12, 9, OutputType::kPushPull, Pull::kNone, Speed::kVeryHigh};

struct Board {
  SysTickClock clock;
  Iwdg watchdog;
  Usart1HalfDuplex dynamixel{clock};
  Fdcan1 host_can{clock};
};

// The one board instance (static storage, constant-initialised, no heap).
Board& board();

struct BoardStatus {
  ResetCause reset_cause;
  ClockTreeStatus clocks;
  bool pins_ok = false;
  bool systick_ok = false;
  bool dynamixel_ok = false;
  bool host_can_ok = false;
  // What the leader loop cannot run without; the host link is not among it (the arm homes on its own).
  bool loop_can_run() const { return clocks.ok && pins_ok && systick_ok && dynamixel_ok; }
};

// Clock tree, peripheral clocks, pins, SysTick, USART1 + DMA, FDCAN1, in that order; stops after the clock
// tree if that failed (nothing else would be timed right). The watchdog is started by the application when
// its loop starts.
BoardStatus board_init();

// Why the last reset happened, beyond RCC_CSR's flags: the fault handler's record, kept in RAM that startup
// does not clear (.noinit), valid after a reset the handler itself requested.
enum class FaultKind : std::uint32_t {
  kNone = 0,
  kHardFault = 1,
  kStackOverflow = 2,
  kUnexpectedException = 3
};
struct FaultRecord {
  FaultKind kind = FaultKind::kNone;
  std::uint32_t exception_number = 0;  // IPSR
  std::uint32_t pc = 0;
  std::uint32_t lr = 0;
  std::uint32_t cfsr = 0;
  std::uint32_t hfsr = 0;
  std::uint32_t bfar = 0;
};
// The record of the fault that caused the last reset (kind kNone if there was none); read once per boot, then
// cleared.
FaultRecord take_fault_record();

// ISR context: stores the record and resets the MCU (SYSRESETREQ). exception_frame may be null (stack
// overflow).
[[noreturn]] void ISR_record_fault_and_reset(FaultKind kind, const std::uint32_t* exception_frame);

// Bytes of the reserved stack ever used since reset, and the reserve itself (linker script): the Cortex-M
// startup's (../cortex_m/startup.hpp).
using cortex_m::stack_high_water_bytes;
using cortex_m::stack_reserved_bytes;

// A system reset through SCB AIRCR (ARMv7-M B3.2.6).
[[noreturn]] void board_reset();

}  // namespace airec::board::stm32g474
