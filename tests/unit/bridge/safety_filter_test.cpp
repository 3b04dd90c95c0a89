#include "bridge/safety_filter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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
// frames, e-stops - and whatever the operator and the follower do - engage, disengage, reset, a follower pose
// reported at any time, inside or outside the limits - every motion command (engaging, engaged, stale hold,
// e-stop) stays within the position limits (or, if it started outside them, never goes further out) and
// within its velocity and acceleration bounds, starting after an engage from the follower's latest pose at
// rest; every disengaged command is the follower's pose from when it became disengaged, unclamped.
TEST(SafetyFilter, AMillionAdversarialInputsNeverLeaveTheLimits) {
  SafetyFilter f;
  const SafetyConfig c = config(3);
  ASSERT_TRUE(f.configure(c));
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Pose follower = pose(0.1, -0.3, 0.5);
  f.set_follower_pose(follower);
  Pose hold = follower;
  f.engage();
  Pose target = pose(0, 0, 0), previous_cmd = follower, previous_v{};
  std::vector<Pose> history;
  std::uint64_t t = 0;
  double worst_v_excess = -1, worst_a_excess = -1, worst_outward = -1;
  std::uint64_t disengaged_ticks = 0, ramps_from_outside = 0;
  auto outside = [&c](int j, double x) {
    const auto& l = c.joints[static_cast<std::size_t>(j)];
    return std::max({0.0, x - l.upper_rad, l.lower_rad - x});
  };
  for (int i = 0; i < 1'000'000; ++i) {
    t += kTick_ns;
    const int kind = static_cast<int>(rng() % 100);
    std::optional<Pose> in;
    const BridgeState before = f.state();
    if (kind < 55) {  // a plausible, noisy leader
      for (int j = 0; j < 3; ++j) target[static_cast<std::size_t>(j)] += 0.01 * u(rng);
      in = target;
    } else if (kind < 60) {  // a jump anywhere, even far out of range
      for (int j = 0; j < 3; ++j) target[static_cast<std::size_t>(j)] = 10.0 * u(rng);
      in = target;
    } else if (kind < 65) {  // NaN or infinity in one joint
      in = target;
      (*in)[rng() % 3] =
          rng() % 2 ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity();
    } else if (kind < 70 && !history.empty()) {  // a reordered, older frame
      in = history[rng() % history.size()];
    } else if (kind < 90) {  // nothing this tick (sometimes long gaps)
      if (rng() % 1000 == 0) t += (rng() % 50) * kTick_ns;
    } else if (kind < 94) {  // the follower reports its pose: near the command, or outside the limits
      for (int j = 0; j < 3; ++j)
        follower[static_cast<std::size_t>(j)] =
            rng() % 20 == 0 ? 2.0 * u(rng) + (u(rng) > 0 ? 1.0 : -1.0)
                            : previous_cmd[static_cast<std::size_t>(j)] + 0.05 * u(rng);
      f.set_follower_pose(follower);
    } else if (kind == 94 && rng() % 20 == 0) {
      f.disengage();
    } else if (kind == 99 && rng() % 100 == 0) {
      f.estop();
    } else if (kind == 98 && rng() % 50 == 0) {
      f.reset_estop();
      f.engage();
    } else {
      f.engage();
    }
    // Where this tick's command starts from: a state change to disengaged freezes the follower's pose; an
    // engage from disengaged starts at the follower's pose, at rest.
    if (f.state() == BridgeState::kDisengaged && before != BridgeState::kDisengaged) hold = follower;
    if (f.state() == BridgeState::kEngaging &&
        (before == BridgeState::kDisengaged || before == BridgeState::kEstop)) {  // (reset, then engage)
      previous_cmd = follower;
      previous_v = Pose{};
    }
    if (f.state() == BridgeState::kEstop && before == BridgeState::kDisengaged) previous_v = Pose{};
    if (history.size() < 64)
      history.push_back(target);
    else
      history[rng() % 64] = target;
    const SafetyCommand& out = f.step(t, in);
    if (out.state == BridgeState::kDisengaged) {
      ++disengaged_ticks;
      for (int j = 0; j < 3; ++j) {
        const auto k = static_cast<std::size_t>(j);
        ASSERT_EQ(out.command_rad[k], hold[k]) << "tick " << i;  // unclamped, frozen: no motion command
        previous_cmd[k] = out.command_rad[k];
        previous_v[k] = 0.0;
      }
      continue;
    }
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const auto& l = c.joints[k];
      ASSERT_TRUE(std::isfinite(out.command_rad[k])) << "tick " << i;
      worst_outward = std::max(worst_outward, outside(j, out.command_rad[k]) - outside(j, previous_cmd[k]));
      if (outside(j, previous_cmd[k]) > 0.0 && out.command_rad[k] != previous_cmd[k]) ++ramps_from_outside;
      const double v = (out.command_rad[k] - previous_cmd[k]) / c.period_s;
      worst_v_excess = std::max(worst_v_excess, std::fabs(v) - l.max_velocity_rad_s);
      worst_a_excess =
          std::max(worst_a_excess, std::fabs(v - previous_v[k]) / c.period_s - l.max_acceleration_rad_s2);
      previous_v[k] = v;
      previous_cmd[k] = out.command_rad[k];
    }
  }
  EXPECT_LE(worst_outward, 0.0);
  EXPECT_LE(worst_v_excess, 1e-9);
  EXPECT_LE(worst_a_excess, 1e-6);
  EXPECT_GT(f.counters().rejected_targets, 10000u);
  EXPECT_GT(f.counters().stale_events, 0u);
  EXPECT_GT(disengaged_ticks, 1000u);
  EXPECT_GT(ramps_from_outside, 100u);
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
    // A burst is many frames with close but distinct stamps (a queue drained at once), as well as some in
    // the same nanosecond.
    const std::uint64_t dt = kind < 1   ? 0
                             : kind < 3 ? 1 + rng() % 2'000
                             : kind < 9 ? rng() % (2 * kTick_ns)
                                        : (rng() % 100) * kTick_ns;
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
