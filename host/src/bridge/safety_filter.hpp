// The bridge's safety stage: what stands between a mapped leader target and the follower's command, per tick.
// All on by default; preallocated; no allocation per frame.
//
//  - position limits per joint (the follower's, not the leader's);
//  - velocity and acceleration limits per joint, braking-aware: the command never overshoots a target or runs
//    into a position limit faster than it can stop; they hold in wall time: a step moves for the time since
//    the previous step, at most one period (so early or bunched frames cannot speed the follower up);
//  - bumpless engage: on engage (and after every stale period) the command starts from the follower's own
//  pose
//    and ramps toward the leader at engage_speed, never jumping;
//  - staleness watchdog: no valid target for longer than stale_timeout -> hold, report, re-engage only
//  through
//    the ramp;
//  - latched e-stop: only reset_estop() clears it, and the follower then waits for an explicit engage.
// Every command carries the raw (unclipped) and the clipped value; clip events are counted per joint.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "airec/core/types.hpp"

namespace airec::host::bridge {

inline constexpr int kMaxBridgeJoints = core::kMaxActuators;

struct JointSafetyLimits {
  double lower_rad = -3.0;
  double upper_rad = 3.0;
  double max_velocity_rad_s = 2.0;
  double max_acceleration_rad_s2 = 20.0;
};

struct SafetyConfig {
  int joint_count = 0;
  std::array<JointSafetyLimits, kMaxBridgeJoints> joints{};
  double period_s = 0.001;
  double engage_speed_rad_s = 0.3;              // bumpless ramp speed, below every joint's max velocity
  double engaged_tolerance_rad = 0.01;          // the ramp ends when every joint is this close to the target
  std::uint64_t stale_timeout_ns = 20'000'000;  // 20 ms
};

enum class BridgeState : std::uint8_t { kDisengaged, kEngaging, kEngaged, kStaleHold, kEstop };
const char* to_string(BridgeState s);

struct SafetyCommand {
  BridgeState state = BridgeState::kDisengaged;
  std::array<double, kMaxBridgeJoints> raw_rad{};      // the target as it came (NaN if none this tick)
  std::array<double, kMaxBridgeJoints> command_rad{};  // what is sent
  std::uint16_t clipped_mask = 0;                      // bit i: command differs from the raw target
};

struct SafetyCounters {
  std::array<std::uint64_t, kMaxBridgeJoints> clip_events{};  // ticks with a clipped joint
  std::uint64_t stale_events = 0;                             // transitions into stale hold
  std::uint64_t rejected_targets = 0;                         // non-finite targets
  std::uint64_t estops = 0;
};

class SafetyFilter {
 public:
  // False if the configuration is invalid (limits inverted or non-finite, speeds not positive, ramp speed
  // above a joint's max velocity).
  bool configure(const SafetyConfig& config);

  // The follower's measured pose: what a disengaged arm's command tracks, so that an engage starts from it.
  // Ignored in every other state (engaging, engaged, stale hold, e-stop: the command holds or is ours).
  void set_follower_pose(const std::array<double, kMaxBridgeJoints>& pose_rad);
  void engage();     // start the bumpless ramp toward the leader
  void disengage();  // hold the current command
  void estop();
  bool reset_estop();  // true if it was latched; the filter is then disengaged
  BridgeState state() const { return state_; }

  // One tick at now_ns; target = the mapped leader target if a valid frame arrived this tick.
  const SafetyCommand& step(std::uint64_t now_ns,
                            const std::optional<std::array<double, kMaxBridgeJoints>>& target);

  const SafetyCounters& counters() const { return counters_; }
  const SafetyConfig& config() const { return config_; }

 private:
  double limited_step(int j, double goal_rad, double max_speed_rad_s, double dt_s);

  SafetyConfig config_{};
  BridgeState state_ = BridgeState::kDisengaged;
  std::array<double, kMaxBridgeJoints> command_{};
  std::array<double, kMaxBridgeJoints> velocity_{};
  std::array<double, kMaxBridgeJoints> last_target_{};
  bool have_target_ = false;
  std::uint64_t last_target_ns_ = 0;
  bool have_step_ = false;
  std::uint64_t last_step_ns_ = 0;
  SafetyCommand out_{};
  SafetyCounters counters_{};
};

}  // namespace airec::host::bridge
