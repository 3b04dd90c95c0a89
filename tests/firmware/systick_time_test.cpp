// The SysTick arithmetic both boards use (firmware/boards/cortex_m/systick_time.hpp), on the host: a clock
// built from it never steps back across a tick, including at the ambiguous count 0.
#include "../../firmware/boards/cortex_m/systick_time.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>

namespace airec::board::cortex_m {
namespace {

TEST(SysTickTime, ElapsedCountsOverOnePeriod) {
  constexpr std::uint32_t reload = 24'999;  // 25,000 counts per tick
  EXPECT_EQ(systick_elapsed_counts(reload, reload, false), 1u);
  EXPECT_EQ(systick_elapsed_counts(1, reload, false), 24'999u);
  EXPECT_EQ(systick_elapsed_counts(0, reload, true), 25'000u);  // period ended, ISR not yet run
  EXPECT_EQ(systick_elapsed_counts(0, reload, false), 0u);      // ISR ran: first count of the next period
}

TEST(SysTickTime, AClockBuiltFromItIsMonotonicAcrossTicks) {
  constexpr std::uint32_t reload = 99;
  std::uint64_t previous = 0;
  // Walk three periods count by count, with the tick counter and the pending flag as the hardware has them:
  // at count 0 first pending (old tick count), then taken (new tick count).
  for (std::uint64_t tick = 0; tick < 3; ++tick) {
    for (std::uint32_t count = reload; count >= 1; --count) {
      const std::uint64_t now = tick * 100 + systick_elapsed_counts(count, reload, false);
      EXPECT_GE(now, previous);
      previous = now;
    }
    const std::uint64_t pending = tick * 100 + systick_elapsed_counts(0, reload, true);
    EXPECT_GE(pending, previous);
    previous = pending;
    const std::uint64_t taken = (tick + 1) * 100 + systick_elapsed_counts(0, reload, false);
    EXPECT_GE(taken, previous);
    previous = taken;
  }
}

// The 32-bit form of now_ns()'s arithmetic equals the 64-bit formula it replaced,
// (ticks_high * 2^32 + ticks_low) * period_ns + elapsed_ns modulo 2^64, at both boards' periods.
TEST(SysTickTime, NowNsInWordsIsTheSixtyFourBitFormula) {
  const auto formula = [](std::uint32_t high, std::uint32_t low, std::uint32_t period_ns,
                          std::uint32_t elapsed_ns) {
    const std::uint64_t ticks = (static_cast<std::uint64_t>(high) << 32) | low;
    return ticks * period_ns + elapsed_ns;
  };
  constexpr std::uint32_t kEdges[] = {0u,    1u,           2u,           999u,         1000u,       4294u,
                                      4295u, 0x7FFF'FFFFu, 0x8000'0000u, 0xFFFF'FFFEu, 0xFFFF'FFFFu};
  // 1 ms (both boards), and periods whose products carry into the upper word in other ways.
  constexpr std::uint32_t kPeriods[] = {1'000'000u, 1u, 1000u, 0xFFFF'FFFFu};
  // Elapsed: 0, one count, a whole period at 25 MHz (25,000 x 40) and at 170 MHz (170,000 x 100 / 17).
  constexpr std::uint32_t kElapsed[] = {0u, 40u, 999'999u, 1'000'000u, 0xFFFF'FFFFu};
  for (const std::uint32_t period : kPeriods)
    for (const std::uint32_t high : kEdges)
      for (const std::uint32_t low : kEdges)
        for (const std::uint32_t elapsed : kElapsed)
          ASSERT_EQ(systick_now_ns(high, low, period, elapsed), formula(high, low, period, elapsed))
              << high << " " << low << " " << period << " " << elapsed;
  std::mt19937_64 rng(20261221);
  for (int i = 0; i < 1'000'000; ++i) {
    const auto high = static_cast<std::uint32_t>(rng() >> (rng() % 33));
    const auto low = static_cast<std::uint32_t>(rng());
    const auto elapsed = static_cast<std::uint32_t>(rng() % 1'000'001u);
    ASSERT_EQ(systick_now_ns(high, low, 1'000'000u, elapsed), formula(high, low, 1'000'000u, elapsed))
        << high << " " << low << " " << elapsed;
  }
}

}  // namespace
}  // namespace airec::board::cortex_m
