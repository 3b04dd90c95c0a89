// A bridge configuration for tests and benchmarks: both arms, 8 joints + gripper, identity mapping with
// follower limits +-2.5 rad, 2 rad/s, 20 rad/s^2. Built in code so the pipeline's tests do not depend on
// the TOML parser.
#pragma once

#include "bridge/bridge_config.hpp"

namespace airec::host::bridge::testing {

inline ArmBridgeConfig test_arm_config(link::Arm arm) {
  ArmBridgeConfig c;
  c.enabled = true;
  c.arm = arm;
  c.leader.joint_count = 8;
  for (int j = 0; j < link::kLinkJoints; ++j) {
    c.leader.lower_rad[static_cast<std::size_t>(j)] = -3.0;
    c.leader.upper_rad[static_cast<std::size_t>(j)] = 3.0;
  }
  c.mapping.joint_count = 8;
  for (int j = 0; j < 8; ++j) {
    auto& e = c.mapping.joints[static_cast<std::size_t>(j)];
    e.follower_lower_rad = -2.5;
    e.follower_upper_rad = 2.5;
  }
  c.mapping.gripper = {0.0, 1.0, 0.0, 0.8};
  c.safety.joint_count = 9;
  for (int j = 0; j < 9; ++j) {
    auto& l = c.safety.joints[static_cast<std::size_t>(j)];
    l.lower_rad = j == 8 ? 0.0 : -2.5;
    l.upper_rad = j == 8 ? 0.8 : 2.5;
    l.max_velocity_rad_s = 2.0;
    l.max_acceleration_rad_s2 = 20.0;
    c.current_limit_A[static_cast<std::size_t>(j)] = 1.5;
  }
  c.safety.engage_speed_rad_s = 0.3;
  return c;
}

inline BridgeConfig test_bridge_config() {
  BridgeConfig c;
  c.period_s = 0.001;
  c.follower = FollowerKind::kCan;
  c.arms[0] = test_arm_config(link::Arm::kLeft);
  c.arms[1] = test_arm_config(link::Arm::kRight);
  return c;
}

// A Dynamixel follower arm of two joints and the gripper on four servos: joint 0 on ids 1 and 2 in tandem
// (mirrored), joint 1 on id 3 with a 0.1 rad offset, the gripper on id 4 (the sim_hal follower tests).
inline ArmBridgeConfig dynamixel_follower_arm_config() {
  ArmBridgeConfig c = test_arm_config(link::Arm::kLeft);
  c.mapping.joint_count = 2;
  c.safety.joint_count = 3;
  c.mapping.actuator_count = 4;
  c.mapping.actuators[0] = {0, 1.0, 0.0};
  c.mapping.actuators[1] = {0, -1.0, 0.0};
  c.mapping.actuators[2] = {1, 1.0, 0.1};
  c.mapping.actuators[3] = {core::kGripperJoint, 1.0, 0.0};
  c.dynamixel.actuator_count = 4;
  c.dynamixel.ids = {1, 2, 3, 4};
  c.dynamixel.bus_watchdog_ms = 100;
  return c;
}

}  // namespace airec::host::bridge::testing
