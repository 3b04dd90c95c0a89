#include "bridge/safety_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace airec::host::bridge {
namespace {

using Pose = std::array<double, kMaxBridgeJoints>;
constexpr std::uint64_t kTick_ns = 1'000'000;

SafetyConfig config(int joints = 3) {
  SafetyConfig c;
  c.joint_count = joints;
  for (int j = 0; j < joints; ++j) c.joints[static_cast<std::size_t>(j)] = {-1.0 - 0.2 * j, 1.5, 2.0, 20.0};
  return c;
}

Pose pose(double a, double b = 0, double c = 0) {
  Pose p{};
  p[0] = a;
  p[1] = b;
  p[2] = c;
  return p;
}

TEST(SafetyFilter, RefusesBadConfigurations) {
  SafetyFilter f;
  SafetyConfig c = config();
  c.joints[1].lower_rad = 2.0;
  EXPECT_FALSE(f.configure(c));
  c = config();
  c.engage_speed_rad_s = 5.0;  // faster than joint max velocity
  EXPECT_FALSE(f.configure(c));
  c = config();
  c.joints[2].max_acceleration_rad_s2 = 0.0;
  EXPECT_FALSE(f.configure(c));
  EXPECT_TRUE(f.configure(config()));
}

TEST(SafetyFilter, EngagesBumplesslyFromTheFollowersOwnPose) {
  SafetyFilter f;
  ASSERT_TRUE(f.configure(config()));
  f.set_follower_pose(pose(-0.8, 0.2, 1.0));
  const Pose leader = pose(0.9, -0.5, 0.0);
  std::uint64_t t = 0;
  // Disengaged: the follower is held where it is, whatever the leader does.
  for (int i = 0; i < 10; ++i) EXPECT_DOUBLE_EQ(f.step(t += kTick_ns, leader).command_rad[0], -0.8);
  f.engage();
  double previous = -0.8, fastest = 0.0;
  int ticks = 0;
  while (f.state() != BridgeState::kEngaged && ticks < 20000) {
    const SafetyCommand& c = f.step(t += kTick_ns, leader);
    fastest = std::max(fastest, std::fabs(c.command_rad[0] - previous) / 1e-3);
    previous = c.command_rad[0];
    ++ticks;
  }
  ASSERT_EQ(f.state(), BridgeState::kEngaged);
  EXPECT_LE(fastest, 0.3 + 1e-9);             // never faster than the engage speed
  EXPECT_GT(ticks, 1.7 / 0.3 * 1000 * 0.95);  // 1.7 rad at 0.3 rad/s takes ~5.7 s: no jump
  EXPECT_NEAR(f.step(t += kTick_ns, leader).command_rad[0], 0.9, 0.011);
}

TEST(SafetyFilter, StaleLeaderHoldsAndReengagesOnlyThroughTheRamp) {
  SafetyFilter f;
  ASSERT_TRUE(f.configure(config()));
  f.set_follower_pose(pose(0.0));
  f.engage();
  std::uint64_t t = 0;
  for (int i = 0; i < 200; ++i) f.step(t += kTick_ns, pose(0.0));
  ASSERT_EQ(f.state(), BridgeState::kEngaged);
  for (int i = 0; i < 19; ++i) EXPECT_EQ(f.step(t += kTick_ns, std::nullopt).state, BridgeState::kEngaged);
  for (int i = 0; i < 5; ++i) f.step(t += kTick_ns, std::nullopt);
  EXPECT_EQ(f.state(), BridgeState::kStaleHold);
  EXPECT_EQ(f.counters().stale_events, 1u);
  // The leader comes back 1 rad away: the follower ramps, it does not jump.
  const SafetyCommand& c = f.step(t += kTick_ns, pose(1.0));
  EXPECT_EQ(c.state, BridgeState::kEngaging);
  EXPECT_LT(c.command_rad[0], 0.001);
}

TEST(SafetyFilter, EstopLatchesUntilResetAndThenNeedsEngage) {
  SafetyFilter f;
  ASSERT_TRUE(f.configure(config()));
  f.set_follower_pose(pose(0.0));
  f.engage();
  std::uint64_t t = 0;
  for (int i = 0; i < 100; ++i) f.step(t += kTick_ns, pose(0.2));
  f.estop();
  const double held = f.step(t += kTick_ns, pose(1.0)).command_rad[0];
  for (int i = 0; i < 500; ++i) f.step(t += kTick_ns, pose(1.0));
  EXPECT_EQ(f.state(), BridgeState::kEstop);
  EXPECT_NEAR(f.step(t += kTick_ns, pose(1.0)).command_rad[0], held, 0.01);  // comes to rest, does not follow
  f.engage();  // engage alone does not clear the latch
  EXPECT_EQ(f.state(), BridgeState::kEstop);
  EXPECT_TRUE(f.reset_estop());
  EXPECT_EQ(f.state(), BridgeState::kDisengaged);
}

TEST(SafetyFilter, ClipsAreLoggedWithTheRawValue) {
  SafetyFilter f;
  ASSERT_TRUE(f.configure(config()));
  f.set_follower_pose(pose(1.4));
  f.engage();
  std::uint64_t t = 0;
  SafetyCommand c;
  for (int i = 0; i < 3000; ++i) c = f.step(t += kTick_ns, pose(7.0));  // far beyond the upper limit
  EXPECT_DOUBLE_EQ(c.raw_rad[0], 7.0);
  EXPECT_DOUBLE_EQ(c.command_rad[0], 1.5);
  EXPECT_TRUE(c.clipped_mask & 1u);
  EXPECT_GT(f.counters().clip_events[0], 2900u);
}

// The property: whatever the leader sends - noise, jumps, NaN, out-of-range values, gaps, stale and reordered
// frames, e-stops - every command is inside the position limits and its velocity and acceleration bounds.
TEST(SafetyFilter, AMillionAdversarialInputsNeverLeaveTheLimits) {
  SafetyFilter f;
  const SafetyConfig c = config(3);
  ASSERT_TRUE(f.configure(c));
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  f.set_follower_pose(pose(0.1, -0.3, 0.5));
  f.engage();
  Pose target = pose(0, 0, 0), previous_cmd = pose(0.1, -0.3, 0.5), previous_v{};
  std::vector<Pose> history;
  std::uint64_t t = 0;
  double worst_v_excess = -1, worst_a_excess = -1;
  for (int i = 0; i < 1'000'000; ++i) {
    t += kTick_ns;
    const int kind = static_cast<int>(rng() % 100);
    std::optional<Pose> in;
    if (kind < 60) {  // a plausible, noisy leader
      for (int j = 0; j < 3; ++j) target[static_cast<std::size_t>(j)] += 0.01 * u(rng);
      in = target;
    } else if (kind < 65) {  // a jump anywhere, even far out of range
      for (int j = 0; j < 3; ++j) target[static_cast<std::size_t>(j)] = 10.0 * u(rng);
      in = target;
    } else if (kind < 70) {  // NaN or infinity in one joint
      in = target;
      (*in)[rng() % 3] =
          rng() % 2 ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity();
    } else if (kind < 75 && !history.empty()) {  // a reordered, older frame
      in = history[rng() % history.size()];
    } else if (kind < 95) {  // nothing this tick (sometimes long gaps)
      if (rng() % 1000 == 0) t += (rng() % 50) * kTick_ns;
    } else if (kind == 99 && rng() % 100 == 0) {
      f.estop();
    } else if (kind == 98 && rng() % 50 == 0) {
      f.reset_estop();
      f.engage();
    } else {
      f.engage();
    }
    if (history.size() < 64)
      history.push_back(target);
    else
      history[rng() % 64] = target;
    const SafetyCommand& out = f.step(t, in);
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const auto& l = c.joints[k];
      ASSERT_TRUE(std::isfinite(out.command_rad[k])) << "tick " << i;
      ASSERT_GE(out.command_rad[k], l.lower_rad) << "tick " << i;
      ASSERT_LE(out.command_rad[k], l.upper_rad) << "tick " << i;
      const double v = (out.command_rad[k] - previous_cmd[k]) / c.period_s;
      worst_v_excess = std::max(worst_v_excess, std::fabs(v) - l.max_velocity_rad_s);
      worst_a_excess =
          std::max(worst_a_excess, std::fabs(v - previous_v[k]) / c.period_s - l.max_acceleration_rad_s2);
      previous_v[k] = v;
      previous_cmd[k] = out.command_rad[k];
    }
  }
  EXPECT_LE(worst_v_excess, 1e-9);
  EXPECT_LE(worst_a_excess, 1e-6);
  EXPECT_GT(f.counters().rejected_targets, 10000u);
  EXPECT_GT(f.counters().stale_events, 0u);
}

TEST(SafetyFilter, IrregularFrameTimingNeverBeatsTheVelocityLimitInWallTime) {
  SafetyFilter f;
  const SafetyConfig c = config(3);
  ASSERT_TRUE(f.configure(c));
  std::mt19937_64 rng(7);
  f.set_follower_pose(pose(0.0, 0.0, 0.0));
  f.engage();
  std::uint64_t t = 0;
  Pose previous = pose(0.0, 0.0, 0.0);
  for (int i = 0; i < 200'000; ++i) {
    // Early, late, bunched (several in the same nanosecond) and now and then a long gap.
    const int kind = static_cast<int>(rng() % 10);
    const std::uint64_t dt = kind < 3 ? 0 : kind < 9 ? rng() % (2 * kTick_ns) : (rng() % 100) * kTick_ns;
    t += dt;
    const double goal = (rng() % 2) ? 2.0 : -2.0;  // always far: the limit is what moves it
    const SafetyCommand& out = f.step(t, pose(goal, -goal, goal));
    for (std::size_t j = 0; j < 3; ++j) {
      const double allowed =
          c.joints[j].max_velocity_rad_s * std::min(static_cast<double>(dt) * 1e-9, c.period_s);
      ASSERT_LE(std::fabs(out.command_rad[j] - previous[j]), allowed + 1e-12) << "step " << i << " dt " << dt;
      previous[j] = out.command_rad[j];
    }
  }
}

}  // namespace
}  // namespace airec::host::bridge
