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

}  // namespace airec::host::bridge::testing
