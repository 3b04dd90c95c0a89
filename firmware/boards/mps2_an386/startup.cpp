// Reset and exception entry for the emulated board: the vector table, then .data copy, .bss zero, stack
// paint, FPU enable, stack guard (MPU), static constructors, main(). No crt0 (-nostartfiles), no heap, no
// exit handlers: main's return value becomes the emulator's exit status.
#include <cstdint>

#include "board.hpp"
#include "memory_map.hpp"
#include "semihosting.hpp"

extern "C" {
// From the linker script (mps2_an386.ld).
extern std::uint32_t __data_load__, __data_start__, __data_end__, __bss_start__, __bss_end__;
extern std::uint32_t __stack_guard_start__, __stack_start__, __stack_end__;
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

int main();

[[noreturn]] void Reset_Handler();
void Default_Handler();
void NMI_Handler();
void HardFault_Handler();
[[noreturn]] void hard_fault_report(const std::uint32_t* exception_frame);
// UART1's interrupt handlers (the host link, uart_can_port.cpp). Weak aliases of Default_Handler, so an image
// without the host link links, and an interrupt nobody enabled still ends in the unexpected-exception report.
void ISR_Uart1Rx_Handler() __attribute__((weak, alias("Default_Handler")));
void ISR_Uart1Tx_Handler() __attribute__((weak, alias("Default_Handler")));
}

namespace mps2 = airec::board::mps2_an386;
namespace sh = airec::board::semihosting;

extern "C" void Reset_Handler() {
  for (std::uint32_t *src = &__data_load__, *dst = &__data_start__; dst < &__data_end__;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start__; dst < &__bss_end__;) *dst++ = 0;
  // Paint the unused part of the stack (leaving 64 bytes below the current frame) for the high-water mark.
  std::uint32_t* sp = nullptr;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &__stack_start__; p < sp - 16; ++p) *p = mps2::kStackPaint;
#if defined(__ARM_FP)
  // CP10/CP11 (the FPU) full access before the first floating-point instruction, which may be in a
  // constructor.
  mps2::reg32(mps2::kScbCpacr) |= mps2::kCpacrCp10Cp11Full;
  asm volatile("dsb\n\tisb" ::: "memory");
#endif
  // An integer division by zero traps (UsageFault -> HardFault) instead of silently giving 0.
  mps2::reg32(mps2::kScbCcr) |= mps2::kCcrDivByZeroTrap;
  // Stack guard: MPU region 0 = the 32 bytes below the stack, no access. The rest of the memory map stays as
  // the default (PRIVDEFENA); everything runs privileged.
  mps2::reg32(mps2::kMpuRbar) =
      reinterpret_cast<std::uintptr_t>(&__stack_guard_start__) | mps2::kMpuRbarValid | 0u;
  mps2::reg32(mps2::kMpuRasr) = mps2::kMpuRasrExecuteNever | mps2::kMpuRasrSize32Bytes | mps2::kMpuRasrEnable;
  mps2::reg32(mps2::kMpuCtrl) = mps2::kMpuCtrlEnable | mps2::kMpuCtrlPrivDefEna;
  asm volatile("dsb\n\tisb" ::: "memory");
  for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  mps2::board_exit(main());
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

// ISR context. Finds the stacked exception frame (main or process stack) and reports it. If the stack pointer
// is below the stack (an overflow ran into the MPU guard, and the exception entry could not stack its frame
// either), the frame is lost: the handler takes a fresh stack (it never returns) and reports the overflow.
extern "C" __attribute__((naked)) void HardFault_Handler() {
  asm volatile(
      "tst lr, #4\n\t"
      "ite eq\n\t"
      "mrseq r0, msp\n\t"
      "mrsne r0, psp\n\t"
      "ldr r1, =__stack_start__\n\t"
      "cmp sp, r1\n\t"
      "bhs 1f\n\t"
      "ldr r1, =__stack_end__\n\t"
      "mov sp, r1\n\t"
      "movs r0, #0\n"
      "1:\n\t"
      "b hard_fault_report\n\t");
}

// ISR context. exception_frame is null after a stack overflow.
extern "C" void hard_fault_report(const std::uint32_t* exception_frame) {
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
  sh::write_hex(mps2::reg32(mps2::kScbCfsr));
  sh::write0(" hfsr=");
  sh::write_hex(mps2::reg32(mps2::kScbHfsr));
  sh::write0(" bfar=");
  sh::write_hex(mps2::reg32(mps2::kScbBfar));
  sh::write0("\n");
  sh::exit(mps2::kExitHardFault);
}

// The vector table: 16 system exceptions and the AN386's first 32 external interrupts. Only UART1's RX and TX
// (2, 3: the host link) have handlers; the others are never enabled and land in Default_Handler.
using Vector = void (*)();
extern "C" __attribute__((section(".isr_vector"), used)) const Vector g_vector_table[16 + 32] = {
    reinterpret_cast<Vector>(&__stack_end__),  // initial main stack pointer
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    Default_Handler,  // MemManage (escalates to HardFault unless enabled)
    Default_Handler,  // BusFault
    Default_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,
    Default_Handler,  // PendSV
    mps2::ISR_SysTick_Handler,
    // External interrupts 0..31.
    Default_Handler,      // 0 UART0 RX
    Default_Handler,      // 1 UART0 TX
    ISR_Uart1Rx_Handler,  // 2 UART1 RX
    ISR_Uart1Tx_Handler,  // 3 UART1 TX
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
    Default_Handler,
};
