#include "airec/core/soft_homing.hpp"

#include <gtest/gtest.h>

#include "airec/core/leader_core.hpp"

namespace airec::core {
namespace {

ShcConfig<double> two_joint_config() {
  ShcConfig<double> c;
  c.joint_count = 2;
  for (auto& j : c.joints) {
    j.kp_Nm_per_rad = 2.0;
    j.kd_Nm_s_per_rad = 0.1;
    j.limit_Nm = 0.2;
  }
  c.neutral_rad[0] = 0.3;
  c.neutral_rad[1] = -0.2;
  c.min_ramp_time_s = 0.0;  // shortest ramps the step bound allows
  return c;
}

// Runs until no ramp is in progress.
void settle(SoftHomingController<double>& shc, const JointVec<double>& q, const JointVec<double>& dq,
            const JointVec<double>& tg, ShcOutput<double>& out) {
  for (int i = 0; i < 100000; ++i) {
    shc.step(q, dq, tg, out);
    if (!out.transitioning) return;
  }
  FAIL() << "ramp never finished";
}

TEST(SoftHoming, SaturatesAtTheLimitFarFromNeutral) {
  SoftHomingController<double> shc;
  ASSERT_EQ(shc.configure(two_joint_config(), JointVec<double>::Zero(), JointVec<double>::Zero()),
            Status::kOk);
  shc.set_enabled(true);
  JointVec<double> q = JointVec<double>::Zero(), dq = JointVec<double>::Zero(), tg = JointVec<double>::Zero();
  q[0] = 2.0;   // 1.7 rad past neutral: Kp e = -3.4 N.m, clamped to -0.2
  q[1] = -1.0;  // 0.8 rad below: +1.6, clamped to +0.2
  ShcOutput<double> out;
  settle(shc, q, dq, tg, out);
  EXPECT_DOUBLE_EQ(out.command_Nm[0], -0.2);
  EXPECT_DOUBLE_EQ(out.command_Nm[1], 0.2);
  EXPECT_EQ(out.saturated_mask, 0b11);
  // Inside the band it is a PD law.
  q[0] = 0.3 + 0.05;
  dq[0] = 0.2;
  shc.step(q, dq, tg, out);
  EXPECT_NEAR(out.command_Nm[0], 2.0 * -0.05 - 0.1 * 0.2, 1e-12);
  EXPECT_EQ(out.saturated_mask & 1, 0);
}

TEST(SoftHoming, AlphaShiftsTheBandByGravityAtNeutral) {
  ShcConfig<double> c = two_joint_config();
  c.limit_shift_alpha = 1.0;
  JointVec<double> tg_neutral = JointVec<double>::Zero();
  tg_neutral[0] = 0.5;
  SoftHomingController<double> shc;
  ASSERT_EQ(shc.configure(c, tg_neutral, JointVec<double>::Zero()), Status::kOk);
  EXPECT_DOUBLE_EQ(shc.upper_limit_Nm(0), 0.7);
  EXPECT_DOUBLE_EQ(shc.lower_limit_Nm(0), 0.3);
  shc.set_enabled(true);
  JointVec<double> q = JointVec<double>::Zero();
  q[0] = 5.0;
  ShcOutput<double> out;
  settle(shc, q, JointVec<double>::Zero(), JointVec<double>::Zero(), out);
  EXPECT_DOUBLE_EQ(out.command_Nm[0], 0.3);  // pushed back toward neutral, but never below the shifted floor
}

TEST(SoftHoming, SwitchingNeverStepsTheCommandByMoreThanTheLimit) {
  ShcConfig<double> c = two_joint_config();
  c.limit_shift_alpha = 1.0;
  c.gravity_feedforward = false;
  JointVec<double> tg_neutral = JointVec<double>::Zero(), bound = JointVec<double>::Zero();
  tg_neutral[0] = 0.9;  // a band far from zero: turning on naively would step by 1.1 N.m
  bound[0] = 3.0;
  bound[1] = 1.0;
  SoftHomingController<double> shc;
  ASSERT_EQ(shc.configure(c, tg_neutral, bound), Status::kOk);
  JointVec<double> q = JointVec<double>::Zero(), tg = JointVec<double>::Zero();
  q[0] = 3.0;
  q[1] = 3.0;
  tg[0] = 2.9;  // large gravity torque for the feed-forward toggle
  tg[1] = -0.9;
  ShcOutput<double> out, prev;
  shc.step(q, JointVec<double>::Zero(), tg, prev);
  int changes = 0;
  auto check_steps = [&](int ticks) {
    for (int t = 0; t < ticks; ++t) {
      shc.step(q, JointVec<double>::Zero(), tg, out);
      for (int i = 0; i < 2; ++i) {
        EXPECT_LE(std::fabs(out.command_Nm[i] - prev.command_Nm[i]), 0.2 + 1e-12)
            << "tick " << t << " joint " << i;
        if (out.command_Nm[i] != prev.command_Nm[i]) ++changes;
      }
      prev = out;
    }
  };
  shc.set_enabled(true);
  check_steps(200);
  shc.set_gravity_feedforward(true);
  check_steps(200);
  shc.set_joint_enabled(1, false);
  check_steps(200);
  shc.set_enabled(false);
  shc.set_gravity_feedforward(false);
  check_steps(200);
  EXPECT_GT(changes, 10);  // the toggles did change the output
  EXPECT_DOUBLE_EQ(out.command_Nm[0], 0.0);
  EXPECT_DOUBLE_EQ(out.command_Nm[1], 0.0);
}

// After a hold at zero output (the application's e-stop, configure(), fault stop), the way back ramps: from
// 0, no tick steps a joint's command by more than L, though the full command (|-0.2 + 2.9| = 2.7 N.m with the
// feed-forward) is 13 L; and it gets there, with the switches as they were.
TEST(SoftHoming, RestartingTheRampsFromZeroRampsTheWayBack) {
  ShcConfig<double> c = two_joint_config();
  c.gravity_feedforward = true;
  JointVec<double> bound = JointVec<double>::Constant(3.0);
  SoftHomingController<double> shc;
  ASSERT_EQ(shc.configure(c, JointVec<double>::Zero(), bound), Status::kOk);
  shc.set_enabled(true);
  JointVec<double> q = JointVec<double>::Zero(), tg = JointVec<double>::Zero();
  q[0] = 3.0;
  q[1] = -3.0;
  tg[0] = 2.9;
  tg[1] = -0.9;
  ShcOutput<double> out;
  settle(shc, q, JointVec<double>::Zero(), tg, out);
  const JointVec<double> full = out.command_Nm;
  ASSERT_NEAR(full[0], 2.7, 1e-12);
  shc.restart_ramps_from_zero();  // the caller wrote 0 meanwhile
  JointVec<double> prev = JointVec<double>::Zero();
  int ticks = 0;
  do {
    shc.step(q, JointVec<double>::Zero(), tg, out);
    for (int i = 0; i < 2; ++i)
      EXPECT_LE(std::fabs(out.command_Nm[i] - prev[i]), 0.2 + 1e-12) << "tick " << ticks << " joint " << i;
    prev = out.command_Nm;
    ++ticks;
  } while (out.transitioning && ticks < 100000);
  EXPECT_GT(ticks, 13);
  EXPECT_TRUE(shc.enabled());
  EXPECT_TRUE(shc.gravity_feedforward());
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(out.command_Nm[i], full[i], 1e-12);
}

TEST(SoftHoming, FeedForwardIsAddedOutsideTheClamp) {
  ShcConfig<double> c = two_joint_config();
  c.gravity_feedforward = true;
  JointVec<double> bound = JointVec<double>::Constant(1.0);
  SoftHomingController<double> shc;
  ASSERT_EQ(shc.configure(c, JointVec<double>::Zero(), bound), Status::kOk);
  shc.set_enabled(true);
  JointVec<double> q = JointVec<double>::Zero(), tg = JointVec<double>::Zero();
  q[0] = 3.0;
  tg[0] = 0.8;
  ShcOutput<double> out;
  settle(shc, q, JointVec<double>::Zero(), tg, out);
  EXPECT_DOUBLE_EQ(out.command_Nm[0], -0.2 + 0.8);
}

TEST(SoftHoming, NonFiniteReadingsGiveNoHomingTorque) {
  SoftHomingController<double> shc;
  ASSERT_EQ(shc.configure(two_joint_config(), JointVec<double>::Zero(), JointVec<double>::Zero()),
            Status::kOk);
  shc.set_enabled(true);
  JointVec<double> q = JointVec<double>::Zero();
  q[0] = NAN;
  ShcOutput<double> out;
  settle(shc, q, JointVec<double>::Zero(), JointVec<double>::Zero(), out);
  EXPECT_EQ(out.command_Nm[0], 0.0);
  EXPECT_TRUE(std::isfinite(out.command_Nm[1]));
}

TEST(SoftHoming, RejectsBadConfiguration) {
  SoftHomingController<double> shc;
  const JointVec<double> z = JointVec<double>::Zero();
  ShcConfig<double> c = two_joint_config();
  c.joints[1].limit_Nm = 0.0;
  EXPECT_EQ(shc.configure(c, z, z), Status::kBadParameter);
  c = two_joint_config();
  c.joints[0].kp_Nm_per_rad = -1;
  EXPECT_EQ(shc.configure(c, z, z), Status::kBadParameter);
  c = two_joint_config();
  c.limit_shift_alpha = 1.5;
  EXPECT_EQ(shc.configure(c, z, z), Status::kBadParameter);
  c = two_joint_config();
  c.joint_count = 9;
  EXPECT_EQ(shc.configure(c, z, z), Status::kBadJointCount);
  c = two_joint_config();
  c.neutral_rad[0] = NAN;
  EXPECT_EQ(shc.configure(c, z, z), Status::kNotFinite);
}

TEST(SoftHoming, ARefusedReconfigurationLeavesTheControllerAsItWas) {
  SoftHomingController<double> shc;
  const JointVec<double> z = JointVec<double>::Zero();
  ASSERT_EQ(shc.configure(two_joint_config(), z, z), Status::kOk);
  shc.set_enabled(true);
  ShcOutput<double> before, after;
  JointVec<double> q = JointVec<double>::Zero();
  q[0] = 2.0;
  settle(shc, q, z, z, before);
  ShcConfig<double> bad = two_joint_config();
  bad.joints[0].limit_Nm = 0.5;  // joint 0 would change...
  bad.joints[1].limit_Nm = -1;   // ...but joint 1 makes the whole configuration invalid
  EXPECT_EQ(shc.configure(bad, z, z), Status::kBadParameter);
  EXPECT_DOUBLE_EQ(shc.upper_limit_Nm(0), 0.2);
  shc.step(q, z, z, after);
  EXPECT_DOUBLE_EQ(after.command_Nm[0], before.command_Nm[0]);
  // A valid reconfiguration keeps the ramps: no step, SHC still on.
  ShcConfig<double> wider = two_joint_config();
  wider.joints[0].limit_Nm = 0.3;
  ASSERT_EQ(shc.configure(wider, z, z), Status::kOk);
  EXPECT_TRUE(shc.enabled());
  shc.step(q, z, z, after);
  EXPECT_DOUBLE_EQ(after.command_Nm[0], -0.3);
}

TEST(SoftHoming, DefaultLimitIsFivePercentOfStallTorque) {
  std::array<ActuatorSpec, kMaxJoints> act{};
  act.fill(kXm430W350);
  act[0] = kXm540W150;
  const auto c = default_shc_config<double>(8, act, JointVec<double>::Zero());
  EXPECT_NEAR(c.joints[0].limit_Nm, 0.05 * 7.3, 1e-6);
  EXPECT_NEAR(c.joints[5].limit_Nm, 0.05 * 4.1, 1e-6);
}

TEST(SoftHoming, NativeModeSettings) {
  ShcJointConfig<double> j;
  j.limit_Nm = 0.205;      // 5 % of 4.1 N.m
  j.kp_Nm_per_rad = 2.05;  // saturates 0.1 rad from neutral
  ServoAngleMap servo;     // 2048 = 0 rad
  const NativeShcSettings s = native_shc_settings(kXm430W350, servo, j, 0.5, 0.0, false);
  EXPECT_EQ(s.operating_mode, 5);
  EXPECT_EQ(s.goal_position_ticks, 2048 + 326);  // 0.5 rad * 4096 / 2pi = 325.9
  // 0.205 N.m / (4.1/2.3 N.m/A) = 115 mA = 42.75 LSB
  EXPECT_EQ(s.goal_current_lsb, 43);
  // Kp: 2.05 / 1.7826 = 1.15 A/rad = 427.5 LSB/rad = 0.6558 LSB/tick, * 128 = 83.9
  EXPECT_EQ(s.position_p_gain, 84);
  EXPECT_TRUE(s.native_form_exact);
  EXPECT_FALSE(native_shc_settings(kXm430W350, servo, j, 0.5, 0.1, false).native_form_exact);
  EXPECT_FALSE(native_shc_settings(kXm430W350, servo, j, 0.5, 0.0, true).native_form_exact);
}

}  // namespace
}  // namespace airec::core
