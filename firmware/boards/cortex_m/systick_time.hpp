// What every Cortex-M board's SysTick clock shares (ARMv7-M B3.3): how far into the current tick period a
// counter reading is, and the race-free wait for the next tick. Pure arithmetic in the first part, so the
// host unit tests check it (tests/firmware/systick_time_test.cpp).
#pragma once

#include <cstdint>

namespace airec::board::cortex_m {

// Counts elapsed in the current period for a SysTick reading. The counter runs reload .. 1, 0 (period
// reload + 1 counts): the interrupt comes as it reaches 0 and it reloads one count later, so a 0 is
// ambiguous. With the interrupt still pending (the tick count read alongside is the old one) the period has
// just ended; once the ISR has run, 0 is the first count of the next period. Reading every 0 as the period's
// end put the clock ~1 ms ahead right after each tick wherever a count outlasts the ISR's return (seen under
// QEMU at -icount shift=0: the clock stepped back within a tick; 2026-12-12).
constexpr std::uint32_t systick_elapsed_counts(std::uint32_t count, std::uint32_t reload, bool tick_pending) {
  const std::uint32_t counts_per_tick = reload + 1u;
  if (count == 0u) return tick_pending ? counts_per_tick : 0u;
  return counts_per_tick - (count > reload ? reload : count);
}

// The clock reading in ns: ticks * period_ns + elapsed_ns, ticks = ticks_high * 2^32 + ticks_low, modulo 2^64
// exactly as that 64-bit formula (tests/firmware/systick_time_test.cpp). Written as a 32x32->64 multiply-add
// of the low word (umull/umlal on the M4) and a 32-bit multiply of the high word into the upper half: GCC
// expands the 64-bit product by the constant 10^6 into ~20 shifts and adds instead (2026-12-21, in the
// tick's five clock reads).
constexpr std::uint64_t systick_now_ns(std::uint32_t ticks_high, std::uint32_t ticks_low,
                                       std::uint32_t period_ns, std::uint32_t elapsed_ns) {
  const std::uint64_t low_part = static_cast<std::uint64_t>(ticks_low) * period_ns + elapsed_ns;
  return low_part + (static_cast<std::uint64_t>(ticks_high * period_ns) << 32);
}

// Sleeps (WFI) until the tick counter differs from its value at entry; returns the new value. Masking
// interrupts around the test closes the window in which the tick could fire between the test and the WFI
// (which would then sleep a whole extra tick). WFI still wakes on an interrupt masked by PRIMASK; it is taken
// as soon as cpsie unmasks it.
inline std::uint32_t wait_for_tick_change(const volatile std::uint32_t& ticks) {
  const std::uint32_t start = ticks;
  for (;;) {
    asm volatile("cpsid i" ::: "memory");
    if (ticks != start) {
      asm volatile("cpsie i" ::: "memory");
      return ticks;
    }
    asm volatile("dsb\n\twfi" ::: "memory");
    asm volatile("cpsie i\n\tisb" ::: "memory");
  }
}

}  // namespace airec::board::cortex_m
