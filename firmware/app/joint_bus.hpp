// What the leader application needs from its servos, joint by joint: one read of every joint and one write of
// every Goal Current per tick. DxlJointBus (dxl_joint_bus.hpp) is the real one, over the Dynamixel arm bus of
// common/dxl: ticks to rad with core::ServoAngleMap, and a servo without a usable reply passed on as NaN,
// which LeaderApp rejects for that joint alone; it also reads the gripper trigger, validated on its own. The
// in-image plant (firmware/test) is the self-test's. This is the layer above hal::ServoBus; if host code
// comes to need the same joint-level interface, it moves to hal/ unchanged.
#pragma once

#include <array>
#include <concepts>
#include <cstdint>
#include <limits>

#include "airec/core/types.hpp"

namespace airec::firmware {

enum class BusStatus : std::uint8_t {
  kOk = 0,
  kTimeout,    // no (complete) answer within the tick's budget
  kCorrupt,    // an answer failed its CRC or framing
  kServoError  // a servo answered with its error bit set
};

// The gripper trigger's reading this tick. The trigger is a servo on the leader bus but not a joint of the
// loop: no homing current, no fault stop on its account. The host link sends it in the LeaderState's last
// slot (link::kLinkJoints - 1, docs/protocol.md): the bridge maps the follower's gripper from it.
enum class TriggerReading : std::uint8_t {
  kNone = 0,  // this leader has no trigger servo (or the bus was not told of one): NaN on the link
  kOk,        // read and within what the trigger can reach
  kNoReply,   // its servo gave no usable reply this tick: NaN, flagged as a rejected reading
  kRejected,  // a reply, but not finite, beyond the trigger's reach or too fast: NaN, flagged
};

// What the trigger's reading may be, as LeaderApp bounds a joint's (AppSettings): its travel widened by the
// reach margin, and a speed bound.
struct TriggerBounds {
  float lower_rad = 0.0f;
  float upper_rad = 0.0f;
  float max_speed_rad_s = 0.0f;
};

struct JointReadings {
  core::JointVec<float> position_rad = core::JointVec<float>::Zero();
  core::JointVec<float> velocity_rad_s = core::JointVec<float>::Zero();
  // The trigger: NaN (and kNotAvailable for the current) unless trigger == kOk.
  TriggerReading trigger = TriggerReading::kNone;
  float trigger_position_rad = std::numeric_limits<float>::quiet_NaN();
  float trigger_velocity_rad_s = std::numeric_limits<float>::quiet_NaN();
  std::int16_t trigger_current_lsb = INT16_MIN;  // Present Current, LSB; INT16_MIN: not available
};

using GoalCurrents = std::array<std::int16_t, core::kMaxJoints>;  // Dynamixel Goal Current, LSB

template <typename B>
concept JointBus = requires(B& bus, JointReadings& readings, const GoalCurrents& currents) {
  { bus.read_joints(readings) } -> std::same_as<BusStatus>;
  { bus.write_goal_currents(currents) } -> std::same_as<BusStatus>;
};

}  // namespace airec::firmware
