// What every Cortex-M board's reset and fault entry shares (startup.cpp): Reset_Handler (.data copy, .bss
// zero, stack paint, FPU enable, divide-by-zero trap, MPU stack guard, static constructors, main()), the
// HardFault entry that finds the stacked frame, the stack high-water measurement, and the vector table's
// layout. What stays each board's (its startup.cpp): the vector table itself (how many interrupt lines, which
// handlers), Default_Handler / NMI_Handler, what a hard fault does (ISR_hard_fault: print, or record and
// reset), one board step during reset (board_reset_setup) and what follows a return from main().
//
// The linker scripts of the boards provide the symbols below and lay out RAM as [stack guard 32 B][stack]
// [.data][.bss].
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

extern "C" {
// From the board's linker script.
extern std::uint32_t __data_load__, __data_start__, __data_end__, __bss_start__, __bss_end__;
extern std::uint32_t __stack_guard_start__, __stack_start__, __stack_end__;

int main();

// Defined in cortex_m/startup.cpp; in every board's vector table.
[[noreturn]] void Reset_Handler();
void HardFault_Handler();

// Defined by each board.
// Thread mode, during reset: after .data/.bss and the FPU are ready, before the stack guard and the static
// constructors (the STM32G474 points VTOR at its table here).
void board_reset_setup();
// ISR context: a hard fault, with its stacked exception frame, or null after a stack overflow (the frame is
// lost).
[[noreturn]] void ISR_hard_fault(const std::uint32_t* exception_frame);
// main() returned (the emulator's images end the run with its value; the real board resets).
[[noreturn]] void board_main_returned(int main_result);
}

namespace airec::board::cortex_m {

// The fill of the unused stack at reset, so that the deepest use since can be measured
// (stack_high_water_bytes()).
inline constexpr std::uint32_t kStackPaint = 0xA5A5'A5A5u;

// The stack reserve (__stack_start__ .. __stack_end__) and the most of it used since reset (the part no
// longer painted).
std::uint32_t stack_reserved_bytes();
std::uint32_t stack_high_water_bytes();

// The vector table (ARMv7-M B1.5.3): the initial stack pointer, exceptions 1..15, then the board's interrupt
// lines.
using Vector = void (*)();
template <std::size_t kExternalInterrupts>
struct VectorTable {
  const void* initial_stack_pointer;
  std::array<Vector, 15> system;
  std::array<Vector, kExternalInterrupts> external;
};

// Every interrupt line to one handler (the board then sets the few it enables).
template <std::size_t kExternalInterrupts>
constexpr std::array<Vector, kExternalInterrupts> every_line_to(Vector handler) {
  static_assert(sizeof(VectorTable<kExternalInterrupts>) == 4 * (16 + kExternalInterrupts),
                "no padding in the vector table");
  std::array<Vector, kExternalInterrupts> v{};
  v.fill(handler);
  return v;
}

// Exceptions 1..15: Reset_Handler and HardFault_Handler from startup.cpp, the board's NMI, SysTick and
// default handlers. MemManage, BusFault and UsageFault escalate to HardFault unless enabled in SHCSR.
constexpr std::array<Vector, 15> system_vectors(Vector nmi, Vector default_handler, Vector systick) {
  return {
      Reset_Handler,   nmi,     HardFault_Handler,
      default_handler,  // MemManage
      default_handler,  // BusFault
      default_handler,  // UsageFault
      nullptr,         nullptr, nullptr,           nullptr,
      default_handler,  // SVCall
      default_handler,  // DebugMonitor
      nullptr,
      default_handler,  // PendSV
      systick,
  };
}

}  // namespace airec::board::cortex_m
