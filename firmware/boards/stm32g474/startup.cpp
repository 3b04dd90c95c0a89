// Exception entry of the STM32G474 board: the vector table, the handlers that record a fault and reset, and
// the board's part of reset (VTOR). Reset_Handler (.data copy, .bss zero, stack paint, FPU enable, stack
// guard, static constructors, main()) and the HardFault entry are the Cortex-M ones
// (../cortex_m/startup.cpp). main() does not return; if it did, the board resets.
//
// Faults do not print (there is no console on the real board): the handler stores what it saw in a record
// that survives the reset (board.hpp, FaultRecord), and resets. The servos' own Bus Watchdog (100 ms) drops
// their Goal Current while the MCU restarts, and the next boot reports the record and RCC_CSR's reset flags.
#include <array>
#include <cstdint>

#include "../cortex_m/startup.hpp"

#include "board.hpp"
#include "memory_map.hpp"

extern "C" {
void Default_Handler();
void NMI_Handler();
}

namespace cm = airec::board::cortex_m;
namespace g474 = airec::board::stm32g474;

// The table is at the start of flash, which the boot pins alias at 0 too; say so explicitly, in case a
// bootloader ran first with its own table.
extern "C" void board_reset_setup() {
  g474::reg32(cm::kScbVtor) = static_cast<std::uint32_t>(g474::kFlashBase);
}

extern "C" void board_main_returned(int) {
  g474::board_reset();
}

// ISR context. No interrupt is enabled in the NVIC (every driver is polled), so this is a bug or a spurious
// exception: record it and reset.
extern "C" void Default_Handler() {
  g474::ISR_record_fault_and_reset(g474::FaultKind::kUnexpectedException, nullptr);
}

// ISR context. The G4 raises NMI for a clock security system failure (not enabled) and for flash ECC / SRAM
// parity double errors.
extern "C" void NMI_Handler() {
  g474::ISR_record_fault_and_reset(g474::FaultKind::kUnexpectedException, nullptr);
}

// ISR context (from HardFault_Handler). exception_frame is null after a stack overflow.
extern "C" void ISR_hard_fault(const std::uint32_t* exception_frame) {
  g474::ISR_record_fault_and_reset(
      exception_frame == nullptr ? g474::FaultKind::kStackOverflow : g474::FaultKind::kHardFault,
      exception_frame);
}

// The vector table: the initial stack pointer, 15 system exceptions, and the G474's 102 interrupt lines, WWDG
// (0) to FMAC (101), as RM0440's NVIC chapter lists them. All interrupt lines land in Default_Handler: none
// is enabled.
constexpr std::size_t kExternalInterrupts = 102;

extern "C" __attribute__((section(".isr_vector"), used)) const cm::VectorTable<kExternalInterrupts>
    g_vector_table = {&__stack_end__,
                      cm::system_vectors(NMI_Handler, Default_Handler, g474::ISR_SysTick_Handler),
                      cm::every_line_to<kExternalInterrupts>(Default_Handler)};
