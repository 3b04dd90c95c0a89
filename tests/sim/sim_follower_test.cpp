// sim_hal's simulated follower controller (airec/sim/follower.hpp), on a virtual clock: it moves each
// channel toward a followed command's target at servo speed (and reaches a close one within a tick), holds
// on commands it is not meant to follow, freezes on the e-stop, and reports its pose as FollowerState frames
// at its state period, with an increasing sequence and its torque and fault flags as they are.
#include "airec/sim/follower.hpp"

#include <gtest/gtest.h>

namespace airec::sim {
namespace {

using link::Arm;
constexpr std::uint64_t kMs = 1'000'000;

SimFollowerConfig one_arm() {
  SimFollowerConfig c;
  c.arm_enabled = {true, false};
  c.channel_count = {3, 0};
  c.start_pose_rad[0] = {0.5, -0.2, 0.1};
  c.servo_speed_rad_s = 4.0;
  c.state_period_ns = kMs;
  return c;
}

link::FollowerCommand command(link::FollowerCommandState state, double j0, double j1, double g) {
  link::FollowerCommand c;
  c.state = state;
  c.channel_count = 3;
  c.target_rad = {j0, j1, g};
  return c;
}

link::FollowerState next(SimFollower& f, std::uint64_t t) {
  hal::CanFrame frame;
  EXPECT_TRUE(f.next_state(t, frame));
  link::FollowerState s;
  EXPECT_EQ(link::decode(Arm::kLeft, frame, s), link::LinkStatus::kOk);
  return s;
}

TEST(SimFollower, MovesTowardAFollowedTargetAtServoSpeedAndReachesItWhenClose) {
  SimFollower f(one_arm(), 0);
  std::uint64_t t = 0;
  const auto engaged = command(link::FollowerCommandState::kEngaged, 1.5, -0.2, 0.1);
  for (int ms = 1; ms <= 100; ++ms) {
    t = static_cast<std::uint64_t>(ms) * kMs;
    f.command(Arm::kLeft, engaged, t);
    // 4 rad/s: 4 mrad per millisecond tick, never more, from 0.5 toward 1.5.
    EXPECT_NEAR(f.pose(Arm::kLeft)[0], 0.5 + 0.004 * (ms - 1), 1e-9) << ms;
  }
  for (int ms = 101; ms <= 400; ++ms) f.command(Arm::kLeft, engaged, static_cast<std::uint64_t>(ms) * kMs);
  f.command(Arm::kLeft, engaged, 401 * kMs);
  EXPECT_DOUBLE_EQ(f.pose(Arm::kLeft)[0], 1.5);  // reached, not overshot
  EXPECT_DOUBLE_EQ(f.pose(Arm::kLeft)[1], -0.2);
  EXPECT_EQ(f.commands_taken(Arm::kLeft), 401u);
  const link::FollowerState s = next(f, 401 * kMs);
  EXPECT_NEAR(s.position_rad[0], 1.5, 1e-4);
  EXPECT_TRUE(s.torque_on);
  EXPECT_FALSE(s.fault);
}

TEST(SimFollower, HoldsOnDisengagedCommandsFreezesOnTheEstopAndIgnoresCommandsNotForIt) {
  SimFollower f(one_arm(), 0);
  f.command(Arm::kLeft, command(link::FollowerCommandState::kDisengaged, 1.5, 1.0, 0.5), kMs);
  f.command(Arm::kLeft, command(link::FollowerCommandState::kDisengaged, 1.5, 1.0, 0.5), 100 * kMs);
  EXPECT_DOUBLE_EQ(f.pose(Arm::kLeft)[0], 0.5);
  f.command(Arm::kLeft, command(link::FollowerCommandState::kEngaging, 1.5, 1.0, 0.5), 101 * kMs);
  f.command(Arm::kLeft, command(link::FollowerCommandState::kEngaging, 1.5, 1.0, 0.5), 151 * kMs);
  const double moved = f.pose(Arm::kLeft)[0];
  EXPECT_NEAR(moved, 0.5 + 4.0 * 0.05, 1e-9);
  f.estop(true, 151 * kMs);
  f.command(Arm::kLeft, command(link::FollowerCommandState::kEngaged, 1.5, 1.0, 0.5), 300 * kMs);
  EXPECT_DOUBLE_EQ(f.pose(Arm::kLeft)[0], moved);  // frozen where the e-stop found it
  f.estop(false, 300 * kMs);
  // The other arm (disabled) and a command of the wrong width are not for this follower.
  f.command(Arm::kRight, command(link::FollowerCommandState::kEngaged, 1.5, 1.0, 0.5), 301 * kMs);
  link::FollowerCommand wide = command(link::FollowerCommandState::kEngaged, 1.5, 1.0, 0.5);
  wide.channel_count = 4;
  f.command(Arm::kLeft, wide, 302 * kMs);
  EXPECT_EQ(f.commands_taken(Arm::kRight), 0u);
  EXPECT_EQ(f.commands_taken(Arm::kLeft), 5u);
}

TEST(SimFollower, ReportsEachPeriodWithAnIncreasingSequenceAndItsInjectedHealth) {
  SimFollower f(one_arm(), 0);
  hal::CanFrame frame;
  const link::FollowerState first = next(f, 0);
  EXPECT_FALSE(f.next_state(kMs / 2, frame));  // not yet a period later
  const link::FollowerState second = next(f, kMs);
  EXPECT_EQ(static_cast<std::uint16_t>(second.sequence - first.sequence), 1u);
  EXPECT_EQ(second.channel_count, 3);
  f.set_torque_on(Arm::kLeft, false);
  f.command(Arm::kLeft, command(link::FollowerCommandState::kEngaged, 1.5, 1.0, 0.5), 2 * kMs);
  f.command(Arm::kLeft, command(link::FollowerCommandState::kEngaged, 1.5, 1.0, 0.5), 50 * kMs);
  EXPECT_DOUBLE_EQ(f.pose(Arm::kLeft)[0], 0.5);  // limp: it cannot follow
  EXPECT_FALSE(next(f, 50 * kMs).torque_on);
  f.set_fault(Arm::kLeft, true);
  EXPECT_TRUE(next(f, 51 * kMs).fault);
  f.set_silent(Arm::kLeft, true);
  EXPECT_FALSE(f.next_state(60 * kMs, frame));
}

}  // namespace
}  // namespace airec::sim
