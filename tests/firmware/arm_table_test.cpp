// The firmware's hand-copied leader arm table (firmware/test/leader_arm_table.hpp, and the trigger's row in
// firmware/app/leader_trigger.hpp) against the URDF it was copied from, read by the host's loader: same
// joints, same numbers (to float rounding), same gravity torques; and the reference torques the image checks
// itself against are those of the URDF.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "airec/core/gravity_model.hpp"
#include "leader_arm_table.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec {
namespace {

// A float keeps ~7 significant digits: the copy may differ from the URDF's double by its rounding only.
void expect_float_copy(double table, double urdf, const char* what, int joint) {
  EXPECT_NEAR(table, urdf, 1e-6 * std::fabs(urdf) + 1e-9) << what << " of joint " << joint + 1;
}

class LeaderArmTable : public ::testing::Test {
 protected:
  void SetUp() override {
    const host::UrdfLoadResult r =
        host::load_urdf_arm_file(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf");
    ASSERT_TRUE(r.ok) << r.error;
    urdf_ = r.arm.model;
    urdf_arm_ = r.arm;
    firmware::fill_leader_arm_model(table_);
    ASSERT_EQ(urdf_gravity_.configure(urdf_), core::Status::kOk);
    ASSERT_EQ(table_gravity_.configure(table_), core::Status::kOk);
  }
  core::ArmModel<double> urdf_;
  host::UrdfArm urdf_arm_;
  core::ArmModel<double> table_;
  core::GravityModel<double> urdf_gravity_;
  core::GravityModel<double> table_gravity_;
};

TEST_F(LeaderArmTable, SameJointsAndNumbersAsTheUrdf) {
  ASSERT_EQ(table_.joint_count, urdf_.joint_count);
  for (int i = 0; i < urdf_.joint_count; ++i) {
    const auto& t = table_.joints[static_cast<std::size_t>(i)];
    const auto& u = urdf_.joints[static_cast<std::size_t>(i)];
    EXPECT_STREQ(t.name.c_str(), u.name.c_str());
    EXPECT_STREQ(t.child_link.c_str(), u.child_link.c_str());
    for (int k = 0; k < 3; ++k) {
      expect_float_copy(t.origin_xyz_m[k], u.origin_xyz_m[k], "origin", i);
      expect_float_copy(t.axis[k], u.axis[k], "axis", i);
      expect_float_copy(t.link_com_m[k], u.link_com_m[k], "centre of mass", i);
    }
    EXPECT_TRUE(u.origin_rotation.isIdentity(1e-12)) << "the table assumes rpy = 0 at joint " << i + 1;
    expect_float_copy(t.lower_rad, u.lower_rad, "lower limit", i);
    expect_float_copy(t.upper_rad, u.upper_rad, "upper limit", i);
    expect_float_copy(t.max_velocity_rad_s, u.max_velocity_rad_s, "velocity limit", i);
    expect_float_copy(t.max_effort_Nm, u.max_effort_Nm, "effort limit", i);
    expect_float_copy(t.link_mass_kg, u.link_mass_kg, "link mass", i);
  }
}

// The gripper trigger's row: the URDF's joint below the arm's last (the loader's "gripper"), its range as the
// firmware bounds a trigger reading with. (The loader keeps no velocity for it; the URDF gives the trigger
// the joints' 4.817 rad/s, checked against joint8's.)
TEST_F(LeaderArmTable, TheTriggerRowIsTheUrdfsGripperTrigger) {
  ASSERT_TRUE(urdf_arm_.has_gripper);
  EXPECT_EQ(urdf_arm_.gripper.name, firmware::kLeaderTrigger.name);
  EXPECT_EQ(urdf_arm_.gripper.type, "revolute");
  expect_float_copy(firmware::kLeaderTrigger.lower_rad, urdf_arm_.gripper.lower, "trigger lower limit", 8);
  expect_float_copy(firmware::kLeaderTrigger.upper_rad, urdf_arm_.gripper.upper, "trigger upper limit", 8);
  expect_float_copy(firmware::kLeaderTrigger.max_velocity_rad_s, urdf_.joints[7].max_velocity_rad_s,
                    "trigger velocity limit", 8);
  constexpr firmware::TriggerBounds b = firmware::leader_trigger_bounds(0.35f, 4.0f);
  EXPECT_FLOAT_EQ(b.lower_rad, -0.35f);
  EXPECT_FLOAT_EQ(b.upper_rad, 0.95f);
  EXPECT_FLOAT_EQ(b.max_speed_rad_s, 4.817f * 4.0f);
}

TEST_F(LeaderArmTable, SameGravityTorquesAsTheUrdf) {
  std::mt19937_64 rng(20261212);
  for (int n = 0; n < 200; ++n) {
    core::JointVec<double> q = core::JointVec<double>::Zero();
    for (int i = 0; i < urdf_.joint_count; ++i) {
      const auto& j = urdf_.joints[static_cast<std::size_t>(i)];
      q[i] = std::uniform_real_distribution<double>(j.lower_rad, j.upper_rad)(rng);
    }
    core::JointVec<double> a, b;
    urdf_gravity_.torques_Nm(q, a);
    table_gravity_.torques_Nm(q, b);
    for (int i = 0; i < urdf_.joint_count; ++i) EXPECT_NEAR(a[i], b[i], 2e-7) << "joint " << i + 1;
  }
}

TEST_F(LeaderArmTable, ReferenceTorquesAreTheUrdfs) {
  core::JointVec<double> q = core::JointVec<double>::Zero();
  for (int i = 0; i < firmware::kLeaderJointCount; ++i)
    q[i] = firmware::kReferencePosture_rad[static_cast<std::size_t>(i)];
  core::JointVec<double> tau;
  urdf_gravity_.torques_Nm(q, tau);
  for (int i = 0; i < firmware::kLeaderJointCount; ++i) {
    EXPECT_NEAR(firmware::kReferenceGravity_Nm[static_cast<std::size_t>(i)], tau[i], 1e-7)
        << "joint " << i + 1;
  }
}

TEST_F(LeaderArmTable, ControllerSettingsConfigureTheCore) {
  core::LeaderCoreConfig<double> config;
  firmware::fill_leader_core_config(config);
  core::LeaderCore<double> leader;
  EXPECT_EQ(leader.configure(table_, config), core::Status::kOk);
  EXPECT_TRUE(config.shc.gravity_feedforward);
  for (int i = 0; i < firmware::kLeaderJointCount; ++i) {
    EXPECT_NEAR(config.shc.joints[static_cast<std::size_t>(i)].limit_Nm, 0.05 * 4.1, 1e-6);
  }
}

}  // namespace
}  // namespace airec
