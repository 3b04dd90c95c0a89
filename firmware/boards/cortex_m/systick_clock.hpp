// SysTick as a board's 1 kHz control tick and monotonic clock (satisfies airec::hal::MonotonicClock), for any
// Cortex-M core clock: the board names its frequency (SysTickClock<kCoreClockHz>), instantiates the class
// once in its own systick source, and puts its ISR_SysTick_Handler (which calls count_systick_tick()) in its
// vector table.
//
// The counter runs from the core clock and reloads every 1 ms; the ISR counts reloads. now_ns() combines the
// reload count with the counter's position inside the current millisecond, so it resolves one core clock
// count (40 ns at 25 MHz, 100/17 = 5.9 ns at 170 MHz), and it never wraps (64 bits of milliseconds).
// Call now_ns() and wait_for_next_tick() from thread mode only: they rely on the SysTick interrupt being able
// to run between their reads.
#pragma once

#include <cstdint>
#include <numeric>

#include "airec/hal/clock.hpp"

#include "system_registers.hpp"
#include "systick_time.hpp"

namespace airec::board::cortex_m {

// The tick count, written only by the ISR (count_systick_tick()) and read in thread mode. 64 bits as two
// words: the ISR runs to completion before the thread resumes, so the thread re-reads until it saw the low
// word unchanged, which every ISR run changes (see now_ns()). Defined in systick_clock.cpp.
extern volatile std::uint32_t g_systick_ticks_low;
extern volatile std::uint32_t g_systick_ticks_high;

// ISR context: the SysTick handler's counting, inlined into the board's ISR_SysTick_Handler.
inline void count_systick_tick() {
  const std::uint32_t next = g_systick_ticks_low + 1u;
  if (next == 0u) g_systick_ticks_high = g_systick_ticks_high + 1u;
  g_systick_ticks_low = next;
}

template <std::uint32_t kCoreClockHz>
class SysTickClock {
 public:
  static constexpr std::uint32_t kTickHz = 1000;
  static constexpr std::uint32_t kTickPeriodNs = 1'000'000'000u / kTickHz;

  // Starts the counter and its interrupt at the lowest priority. Call once the core runs at kCoreClockHz.
  // Returns false if the reload did not read back.
  bool start();

  // Always inlined: called five times a control tick, where the call and its register saves were ~8 of its
  // ~33 instructions (2026-12-21).
  [[gnu::always_inline]] std::uint64_t now_ns() const;
  // Ticks (milliseconds) since start(), wrapping after 2^32 (49.7 days); now_ns() does not wrap.
  std::uint32_t ticks() const;
  // Sleeps (WFI) until the next tick interrupt has run; returns the new tick count.
  std::uint32_t wait_for_next_tick() const;

 private:
  static constexpr std::uint32_t kCountsPerTick = kCoreClockHz / kTickHz;  // 25,000 at 25 MHz
  static constexpr std::uint32_t kReload = kCountsPerTick - 1u;            // counts N-1 .. 0 (B3.3.3)
  static_assert(kCoreClockHz % kTickHz == 0, "the tick must be a whole number of counts");
  static_assert(kReload <= kSysTickMaxReload, "the reload must fit SysTick's 24 bits");
  // One count is 1e9 / kCoreClockHz ns, as the reduced fraction kNsNumerator / kNsDenominator (40 / 1 at
  // 25 MHz, 100 / 17 at 170 MHz): now_ns() multiplies and divides exactly, within 32 bits.
  static constexpr std::uint32_t kNsGcd = std::gcd(1'000'000'000u, kCoreClockHz);
  static constexpr std::uint32_t kNsNumerator = 1'000'000'000u / kNsGcd;
  static constexpr std::uint32_t kNsDenominator = kCoreClockHz / kNsGcd;
  static_assert(static_cast<std::uint64_t>(kCountsPerTick) * kNsNumerator < (1ull << 32));
};

template <std::uint32_t kCoreClockHz>
bool SysTickClock<kCoreClockHz>::start() {
  reg32(kSysTickCsr) = 0;
  reg32(kSysTickRvr) = kReload;
  reg32(kSysTickCvr) = 0;  // any write clears the counter (and COUNTFLAG)
  // Lowest priority (0xFF; the M4 implements the top bits): faults, and the interrupts that share its level,
  // preempt it or wait for it.
  reg32(kScbShpr3) = (reg32(kScbShpr3) & 0x00FF'FFFFu) | (0xFFu << 24);
  reg32(kSysTickCsr) = kSysTickEnable | kSysTickTickInt | kSysTickClkSourceCpu;
  return (reg32(kSysTickRvr) & kSysTickMaxReload) == kReload;
}

template <std::uint32_t kCoreClockHz>
[[gnu::always_inline]] inline std::uint64_t SysTickClock<kCoreClockHz>::now_ns() const {
  std::uint32_t high = 0;
  std::uint32_t low = 0;
  std::uint32_t count = 0;
  bool tick_pending = false;
  // If the counter reloads between the reads, its interrupt becomes pending and (thread mode, interrupts on)
  // runs before the next instruction, so the second read of the tick count differs and we read again. The
  // low word alone tells, read first: every run of the ISR changes it (2^32 runs, 49.7 days, between two
  // reads would bring it back) and the high word changes only in a run, so a low word unchanged from before
  // the high word's read to after the counter's means that no run came between any of the reads.
  // (Re-reading the high word too cost 3 instructions of each clock read, five a tick; 2026-12-21.)
  do {
    low = g_systick_ticks_low;
    high = g_systick_ticks_high;
    count = reg32(kSysTickCvr) & kSysTickMaxReload;
    tick_pending = count == 0u && (reg32(kScbIcsr) & kScbIcsrPendStSet) != 0u;
  } while (low != g_systick_ticks_low);
  const std::uint32_t elapsed_counts = systick_elapsed_counts(count, kReload, tick_pending);
  return systick_now_ns(high, low, kTickPeriodNs, elapsed_counts * kNsNumerator / kNsDenominator);
}

template <std::uint32_t kCoreClockHz>
std::uint32_t SysTickClock<kCoreClockHz>::ticks() const {
  return g_systick_ticks_low;
}

template <std::uint32_t kCoreClockHz>
std::uint32_t SysTickClock<kCoreClockHz>::wait_for_next_tick() const {
  return wait_for_tick_change(g_systick_ticks_low);
}

}  // namespace airec::board::cortex_m
