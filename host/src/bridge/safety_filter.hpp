// The bridge's safety stage: what stands between a mapped leader target and the follower's command, per tick.
// All on by default; preallocated; no allocation per frame.
//
//  - position limits per joint (the follower's, not the leader's);
//  - velocity and acceleration limits per joint, braking-aware: the command never overshoots a target or runs
//    into a position limit faster than it can stop; they hold in wall time: a step moves for the time since
//    the previous step, at most one period (so early or bunched frames cannot speed the follower up);
//  - disengaged means no motion command (docs/protocol.md, "FollowerCommand"): the command is the follower's
//    own reported pose as it was when the arm became disengaged, unclamped (a follower at 2.9 rad with an
//    upper limit of 2.5 is told 2.9, never 2.5) and frozen while disengaged (a follower that sags under
//    gravity and followed it literally would otherwise creep down by re-commanding its own sagged pose);
//  - bumpless engage: on engage (and after every stale period) the command starts from the follower's own
//    latest pose and ramps toward the leader at engage_speed, never jumping; a command outside the position
//    limits (a follower that started outside them) is moved toward them at the engage speed and within the
//    velocity and acceleration limits, never clamped into them in one step, and never further out;
//  - staleness watchdog: no valid target for longer than stale_timeout -> hold, report, re-engage only
//    through the ramp;
//  - latched e-stop: only reset_estop() clears it, and the follower then waits for an explicit engage.
// Every command carries the raw (unclipped) and the clipped value; clip events are counted per joint.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "airec/core/types.hpp"

namespace airec::host::bridge {

inline constexpr int kMaxBridgeJoints = core::kMaxActuators;
// The ramp ends when every channel is within engaged_tolerance_rad of the target; what is left is then
// closed at the joints' full velocity. Bounded (2026-12, issue 9: 10 rad skipped the ramp entirely) to
// 0.05 rad: at the 2 rad/s of the shipped arm that remainder is covered in 25 ms, a step an operator
// holding the leader does not feel as a jump.
inline constexpr double kMaxEngagedTolerance_rad = 0.05;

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

// The engage-speed rule (the bumpless ramp is never faster than a channel may move): the first channel whose
// max velocity is below the engage speed, -1 if there is none. Its one definition: configure() refuses by
// it, and validate(BridgeConfig) reports by it with the arm's key.
int first_channel_slower_than_engage(const SafetyConfig& config);

class SafetyFilter {
 public:
  // False if the configuration is invalid (limits inverted or non-finite, speeds not positive, ramp speed
  // above a joint's max velocity, engaged tolerance not in (0, kMaxEngagedTolerance_rad]).
  bool configure(const SafetyConfig& config);

  // The follower's measured pose (non-finite channels keep their last value). Always recorded: an engage
  // starts from the latest. The command takes it only while disengaged and only once per disengaged period
  // (the first pose after start-up, or the latest when the arm became disengaged): see the header comment.
  void set_follower_pose(const std::array<double, kMaxBridgeJoints>& pose_rad);
  void engage();     // start the bumpless ramp toward the leader from the follower's latest pose
  void disengage();  // no motion command: the command becomes the follower's latest pose, frozen
  // The bridge itself was away for skipped_ns (its thread stalled): the staleness clock and the time of the
  // last step move on by it, so the bridge's own absence is neither taken for the leader's silence nor
  // released as motion by the next step. A leader that really stopped is still held stale_timeout after the
  // bridge is back.
  void skip_time(std::uint64_t skipped_ns) {
    if (have_target_) last_target_ns_ += skipped_ns;
    if (have_step_) last_step_ns_ += skipped_ns;
  }
  void estop();
  bool reset_estop();  // true if it was latched; the filter is then disengaged
  BridgeState state() const { return state_; }
  double command_rad(int channel) const { return command_[static_cast<std::size_t>(channel)]; }

  // One tick at now_ns; target = the mapped leader target if a valid frame arrived this tick.
  const SafetyCommand& step(std::uint64_t now_ns,
                            const std::optional<std::array<double, kMaxBridgeJoints>>& target);

  const SafetyCounters& counters() const { return counters_; }
  const SafetyConfig& config() const { return config_; }

 private:
  bool configured_ = false;  // configure() accepted a config
  double limited_step(int j, double goal_rad, double max_speed_rad_s, double dt_s);
  void hold_follower_pose();  // disengaged: command := the follower's latest pose, at rest

  SafetyConfig config_{};
  BridgeState state_ = BridgeState::kDisengaged;
  std::array<double, kMaxBridgeJoints> command_{};
  std::array<double, kMaxBridgeJoints> velocity_{};
  std::array<double, kMaxBridgeJoints> last_target_{};
  std::array<double, kMaxBridgeJoints> follower_pose_{};
  bool have_follower_pose_ = false;
  bool disengaged_hold_set_ = false;  // the disengaged command took a follower pose
  bool have_target_ = false;
  std::uint64_t last_target_ns_ = 0;
  bool have_step_ = false;
  std::uint64_t last_step_ns_ = 0;
  SafetyCommand out_{};
  SafetyCounters counters_{};
};

}  // namespace airec::host::bridge
