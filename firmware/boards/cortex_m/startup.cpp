// Reset and hard-fault entry of every Cortex-M board (startup.hpp). No crt0 (-nostartfiles), no heap, no exit
// handlers.
#include "startup.hpp"

#include "system_registers.hpp"

extern "C" {
// From the linker script.
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
}

namespace cm = airec::board::cortex_m;

// The constructor tables are walked here, in Reset_Handler itself: the stack analysis (tests/firmware/tools/
// stack_report.cpp) resolves Reset_Handler's indirect calls through them and refuses any other.
extern "C" void Reset_Handler() {
  for (std::uint32_t *src = &__data_load__, *dst = &__data_start__; dst < &__data_end__;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start__; dst < &__bss_end__;) *dst++ = 0;
  // Paint the unused part of the stack (leaving 64 bytes below the current frame) for the high-water mark.
  std::uint32_t* sp = nullptr;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &__stack_start__; p < sp - 16; ++p) *p = cm::kStackPaint;
#if defined(__ARM_FP)
  // CP10/CP11 (the FPU) full access before the first floating-point instruction, which may be in a
  // constructor.
  cm::reg32(cm::kScbCpacr) |= cm::kCpacrCp10Cp11Full;
  asm volatile("dsb\n\tisb" ::: "memory");
#endif
  board_reset_setup();
  // An integer division by zero traps (UsageFault -> HardFault) instead of silently giving 0.
  cm::reg32(cm::kScbCcr) |= cm::kCcrDivByZeroTrap;
  // Stack guard: MPU region 0 = the 32 bytes below the stack, no access. The rest of the memory map stays as
  // the default (PRIVDEFENA); everything runs privileged. (On the STM32G474, below SRAM1 lie system memory
  // and the option bytes, which a runaway stack must not reach either.)
  cm::reg32(cm::kMpuRbar) = reinterpret_cast<std::uintptr_t>(&__stack_guard_start__) | cm::kMpuRbarValid | 0u;
  cm::reg32(cm::kMpuRasr) = cm::kMpuRasrExecuteNever | cm::kMpuRasrSize32Bytes | cm::kMpuRasrEnable;
  cm::reg32(cm::kMpuCtrl) = cm::kMpuCtrlEnable | cm::kMpuCtrlPrivDefEna;
  asm volatile("dsb\n\tisb" ::: "memory");
  for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  board_main_returned(main());
}

// ISR context. Finds the stacked exception frame (main or process stack) and hands it to the board. If the
// stack pointer is below the stack (an overflow ran into the MPU guard, and the exception entry could not
// stack its frame either), the frame is lost: the handler takes a fresh stack (the board's handler never
// returns) and passes null.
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
      "b ISR_hard_fault\n\t");
}

namespace airec::board::cortex_m {

std::uint32_t stack_reserved_bytes() {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&__stack_end__) -
                                    reinterpret_cast<std::uintptr_t>(&__stack_start__));
}

std::uint32_t stack_high_water_bytes() {
  const volatile std::uint32_t* p = &__stack_start__;
  const volatile std::uint32_t* const end = &__stack_end__;
  while (p < end && *p == kStackPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(end) -
                                    reinterpret_cast<std::uintptr_t>(p));
}

}  // namespace airec::board::cortex_m
