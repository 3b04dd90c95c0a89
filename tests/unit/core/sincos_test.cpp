// The float fast paths of the core against the library: sin_cos<float> (polynomial, kinematics.hpp), the
// Goal Current rounding and ticks_to_rad<float> without the int64 conversion (actuator.hpp).
#include "airec/core/sincos.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include "airec/core/actuator.hpp"

namespace airec::core {
namespace {

// Max |error| against the double std::sin / std::cos of the same float angle, over a dense sweep and random
// angles of |x| <= 8192 rad: 1.2e-7 is stated in sincos.hpp (a float near 1 has an ulp of 1.2e-7, so this is
// about one ulp at the top of the range and far below the gravity check's 2e-6).
TEST(SinCosFloat, WithinOneUlpOfOneOverTheFastRange) {
  double worst = 0.0;
  auto check = [&worst](float x) {
    float s, c;
    sin_cos(x, s, c);
    worst = std::fmax(worst, std::fabs(static_cast<double>(s) - std::sin(static_cast<double>(x))));
    worst = std::fmax(worst, std::fabs(static_cast<double>(c) - std::cos(static_cast<double>(x))));
  };
  for (int i = -2'000'000; i <= 2'000'000; ++i) check(static_cast<float>(i) * 5e-6f);  // the joints' +-10 rad
  std::mt19937 rng(20261212);
  std::uniform_real_distribution<float> wide(-8192.0f, 8192.0f);
  for (int i = 0; i < 1'000'000; ++i) check(wide(rng));
  for (int k = -20; k <= 20; ++k) {  // quadrant boundaries and their neighbours
    const auto b = static_cast<float>(k * 1.5707963267948966);
    check(b);
    check(std::nextafter(b, 1e9f));
    check(std::nextafter(b, -1e9f));
  }
  check(0.0f);
  check(-0.0f);
  check(8192.0f);
  check(-8192.0f);
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", worst);
  RecordProperty("max_abs_error", text);  // 7.76e-08 (2026-12-12, docs/firmware.md)
  EXPECT_LE(worst, 1.2e-7) << worst;
}

TEST(SinCosFloat, OutsideTheRangeAndNonFiniteIsTheLibrary) {
  for (const float x : {8192.5f, -1e6f, 3e30f, std::numeric_limits<float>::infinity(),
                        std::numeric_limits<float>::quiet_NaN()}) {
    float s, c;
    sin_cos(x, s, c);
    if (std::isnan(x) || std::isinf(x)) {
      EXPECT_TRUE(std::isnan(s) && std::isnan(c));
    } else {
      EXPECT_EQ(s, std::sin(x));
      EXPECT_EQ(c, std::cos(x));
    }
  }
}

TEST(SinCosDouble, IsExactlyTheLibrary) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-100.0, 100.0);
  for (int i = 0; i < 100'000; ++i) {
    const double x = d(rng);
    double s, c;
    sin_cos(x, s, c);
    ASSERT_EQ(s, std::sin(x));
    ASSERT_EQ(c, std::cos(x));
  }
}

// The integer rounding of the Goal Current and the LeaderState encode (2026-12-17; a float-returning version
// before), on its domain |x| < 2^23.
TEST(FloatRounding, EqualsStdRoundOnEveryHalfAndNeighbour) {
  auto same = [](float x) {
    if (!(std::fabs(x) < 8388608.0f)) return true;  // outside the domain: the callers never pass it
    const float want = std::round(x);
    const std::int32_t got = detail::round_half_away_from_zero_to_int_below_2p23(x);
    return static_cast<float>(got) == want;
  };
  for (int i = -40000; i <= 40000; ++i) {
    const float h = static_cast<float>(i) + 0.5f;
    for (const float x : {h, std::nextafter(h, 1e9f), std::nextafter(h, -1e9f), static_cast<float>(i),
                          static_cast<float>(i) * 0.37f})
      ASSERT_TRUE(same(x)) << x;
  }
  std::mt19937 rng(3);
  for (int i = 0; i < 1'000'000; ++i) {
    std::uint32_t bits = static_cast<std::uint32_t>(rng());
    float x;
    std::memcpy(&x, &bits, sizeof x);
    ASSERT_TRUE(same(x)) << x;
  }
  for (const float x :
       {0.49999997f, -0.49999997f, 8388607.5f, -8388607.5f, 8388607.0f, -8388607.0f, 4194303.5f, -4194303.5f})
    EXPECT_TRUE(same(x)) << x;
}

TEST(FloatRounding, GoalCurrentUnchangedOverTheTorqueRange) {
  for (int i = -200000; i <= 200000; ++i) {
    const float tau_Nm = static_cast<float>(i) * 5e-5f;  // +-10 N.m, beyond the current limit
    const float current_mA = tau_Nm / kXm430W350.torque_constant_Nm_per_A * 1000.0f;
    float lsb = std::round(current_mA / kXm430W350.current_lsb_mA);
    lsb = std::fmin(std::fmax(lsb, -1193.0f), 1193.0f);
    ASSERT_EQ(torque_to_goal_current_lsb<float>(kXm430W350, tau_Nm), static_cast<std::int16_t>(lsb))
        << tau_Nm;
  }
  // Far beyond the limit, where the integer path takes +-2^15 for the value (2026-12-17): still the limit.
  for (const float tau_Nm : {1e3f, -1e3f, 1e6f, -1e6f, 3.0e38f, -3.0e38f}) {
    const float sign = tau_Nm > 0.0f ? 1.0f : -1.0f;
    EXPECT_EQ(torque_to_goal_current_lsb<float>(kXm430W350, tau_Nm),
              static_cast<std::int16_t>(sign * 1193.0f))
        << tau_Nm;
  }
  EXPECT_EQ(torque_to_goal_current_lsb<float>(kXm430W350, std::nanf("")), 0);
  EXPECT_EQ(torque_to_goal_current_lsb<float>(kXm430W350, INFINITY), 0);
}

TEST(TicksToRadFloat, EqualsTheInt64Conversion) {
  std::mt19937 rng(11);
  for (int i = 0; i < 200'000; ++i) {
    ServoAngleMap map{static_cast<std::int32_t>(rng()), static_cast<std::int8_t>(rng() % 2 ? 1 : -1), 4096};
    if (i % 2) map.zero_ticks %= 100000;
    const auto ticks = static_cast<std::int32_t>(i % 3 ? rng() : rng() % 8192);
    const auto delta = static_cast<float>(static_cast<std::int64_t>(ticks) - map.zero_ticks);
    const float want =
        static_cast<float>(map.direction) * delta * (2.0f * std::numbers::pi_v<float>) / 4096.0f;
    ASSERT_EQ(ticks_to_rad<float>(map, ticks), want);
  }
}

}  // namespace
}  // namespace airec::core
