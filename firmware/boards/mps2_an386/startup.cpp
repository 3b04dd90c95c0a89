// Exception entry of the emulated board: the vector table, the handlers that report on the semihosting
// console, and the board's part of reset. Reset_Handler (.data copy, .bss zero, stack paint, FPU enable,
// stack guard, static constructors, main()) and the HardFault entry are the Cortex-M ones
// (../cortex_m/startup.cpp); main's return value becomes the emulator's exit status.
#include <cstdint>

#include "../cortex_m/startup.hpp"

#include "board.hpp"
#include "memory_map.hpp"
#include "semihosting.hpp"

extern "C" {
void Default_Handler();
void NMI_Handler();
// UART1's interrupt handlers (the host link, uart_can_port.cpp). Weak aliases of Default_Handler, so an image
// without the host link links, and an interrupt nobody enabled still ends in the unexpected-exception report.
void ISR_Uart1Rx_Handler() __attribute__((weak, alias("Default_Handler")));
void ISR_Uart1Tx_Handler() __attribute__((weak, alias("Default_Handler")));
}

namespace cm = airec::board::cortex_m;
namespace mps2 = airec::board::mps2_an386;
namespace sh = airec::board::semihosting;

// Nothing board-specific during reset: QEMU's VTOR resets to 0, where the table is.
extern "C" void board_reset_setup() {}

extern "C" void board_main_returned(int main_result) {
  mps2::board_exit(main_result);
}

// ISR context.
extern "C" void Default_Handler() {
  std::uint32_t ipsr = 0;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  sh::write0("FAULT: unexpected exception ");
  sh::write_uint(ipsr & 0x1FFu);
  sh::write0("\n");
  sh::exit(mps2::kExitUnexpectedException);
}

// ISR context.
extern "C" void NMI_Handler() {
  Default_Handler();
}

// ISR context (from HardFault_Handler). exception_frame is null after a stack overflow.
extern "C" void ISR_hard_fault(const std::uint32_t* exception_frame) {
  sh::write0("HARD FAULT: ");
  if (exception_frame == nullptr) {
    sh::write0("stack overflow (into the MPU guard; exception frame lost)");
  } else {
    sh::write0("pc=");
    sh::write_hex(exception_frame[6]);
    sh::write0(" lr=");
    sh::write_hex(exception_frame[5]);
  }
  sh::write0(" cfsr=");
  sh::write_hex(mps2::reg32(cm::kScbCfsr));
  sh::write0(" hfsr=");
  sh::write_hex(mps2::reg32(cm::kScbHfsr));
  sh::write0(" bfar=");
  sh::write_hex(mps2::reg32(cm::kScbBfar));
  sh::write0("\n");
  sh::exit(mps2::kExitHardFault);
}

// The vector table: 16 system exceptions and the AN386's first 32 external interrupts. Only UART1's RX and TX
// (2, 3: the host link) have handlers; the others are never enabled and land in Default_Handler.
namespace {
constexpr std::size_t kExternalInterrupts = 32;

constexpr std::array<cm::Vector, kExternalInterrupts> external_vectors() {
  auto v = cm::every_line_to<kExternalInterrupts>(Default_Handler);
  v[mps2::kUart1RxIrq] = ISR_Uart1Rx_Handler;
  v[mps2::kUart1TxIrq] = ISR_Uart1Tx_Handler;
  return v;
}
}  // namespace

extern "C" __attribute__((section(".isr_vector"), used)) const cm::VectorTable<kExternalInterrupts>
    g_vector_table = {&__stack_end__,
                      cm::system_vectors(NMI_Handler, Default_Handler, mps2::ISR_SysTick_Handler),
                      external_vectors()};
