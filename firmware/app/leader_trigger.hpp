// The leader's gripper trigger: a ninth servo on the leader bus, the URDF's joint "gripper_trigger" (0
// released, 0.6 rad squeezed), not a joint of the loop and not in the calibration blob (format v1,
// docs/calibration.md), so the real board needs it from here. Hand-copied from models/leader_arm.urdf like
// the test images' arm table (firmware/test/leader_arm_table.hpp); tests/firmware/arm_table_test.cpp checks
// it against the URDF. Its servo: ID 9, after the joints, an XM430-W350 at the factory angle map (2048 ticks
// = 0 rad, counter-clockwise positive), as the simulated leader has it.
#pragma once

#include <cstdint>

#include "airec/core/actuator.hpp"
#include "joint_bus.hpp"

namespace airec::firmware {

struct TriggerRow {
  const char* name;
  float lower_rad;
  float upper_rad;
  float max_velocity_rad_s;
  std::uint8_t servo_id;
  std::uint16_t model_number;
  core::ServoAngleMap angle_map;
};
inline constexpr TriggerRow kLeaderTrigger = {
    "gripper_trigger", 0.0f, 0.6f, 4.817f, 9, core::kXm430W350.model_number, core::ServoAngleMap{}};

// What a trigger reading may be: its travel widened by the joints' reach margin, its speed bounded by the
// same factor of its no-load speed (AppSettings::reach_margin_rad, velocity_bound_factor).
constexpr TriggerBounds leader_trigger_bounds(float reach_margin_rad, float velocity_bound_factor) {
  return {kLeaderTrigger.lower_rad - reach_margin_rad, kLeaderTrigger.upper_rad + reach_margin_rad,
          kLeaderTrigger.max_velocity_rad_s * velocity_bound_factor};
}

}  // namespace airec::firmware
