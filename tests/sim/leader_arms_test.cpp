// The two leader arms: leader_arm.xml (left) and leader_arm_right.xml (its mirror image) each load as a
// MujocoArmPlant with the same ports, and the same joint angles put the right hand at the mirror image of the
// left's, which is what lets one joint map serve both sides.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "airec/sim/mujoco_plant.hpp"

namespace airec::sim {
namespace {

MujocoPlantConfig right_leader() {
  MujocoPlantConfig config;
  config.mjcf_path = std::string(AIREC_MODELS_DIR) + "/leader_arm_right.xml";
  return config;
}

TEST(LeaderArms, RightLeaderLoadsWithTheLeftsPorts) {
  MujocoArmPlant left;
  MujocoArmPlant right(right_leader());
  ASSERT_EQ(right.motors().size(), left.motors().size());
  EXPECT_EQ(right.dof_count(), left.dof_count());
  EXPECT_EQ(right.dof_of_joint("gripper_trigger"), left.dof_of_joint("gripper_trigger"));
}

TEST(LeaderArms, SameAnglesGiveMirrorImagePostures) {
  MujocoArmPlant left;
  MujocoArmPlant right(right_leader());
  const std::vector<JointAngle> posture = {{"joint1", -0.8}, {"joint2", 0.4}, {"joint3", 0.5},
                                           {"joint4", -1.1}, {"joint5", 0.3}, {"joint6", -0.5},
                                           {"joint7", 0.2},  {"joint8", 0.6}, {"gripper_trigger", 0.3}};
  left.set_posture(posture);
  right.set_posture(posture);
  const Eigen::Vector3d l = left.end_effector_position_m(), r = right.end_effector_position_m();
  EXPECT_NEAR(l.x(), r.x(), 1e-12);
  EXPECT_NEAR(l.y(), -r.y(), 1e-12);
  EXPECT_NEAR(l.z(), r.z(), 1e-12);
  EXPECT_GT(std::abs(l.y()), 0.01) << "a posture off the x-z plane, so the mirror is visible";
  // Gravity torques are equal joint by joint: the mirror flips a roll or yaw joint's torque and its axis
  // alike, so the soft homing settings and neutral postures of the left leader serve the right one unchanged.
  const Eigen::VectorXd gl = left.gravity_torque_Nm(), gr = right.gravity_torque_Nm();
  for (int j = 0; j < gl.size(); ++j) EXPECT_NEAR(gl[j], gr[j], 1e-12) << "dof " << j;
}

}  // namespace
}  // namespace airec::sim
