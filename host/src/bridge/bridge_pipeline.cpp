#include "bridge/bridge_pipeline.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>

namespace airec::host::bridge {
namespace {

constexpr std::uint64_t kTimeSyncPeriod_ns = 1'000'000'000;
constexpr double kHoldAfterPeriods = 1.5;

link::FollowerCommandState wire_state(BridgeState s) {
  switch (s) {
    case BridgeState::kDisengaged:
      return link::FollowerCommandState::kDisengaged;
    case BridgeState::kEngaging:
      return link::FollowerCommandState::kEngaging;
    case BridgeState::kEngaged:
      return link::FollowerCommandState::kEngaged;
    case BridgeState::kStaleHold:
      return link::FollowerCommandState::kStaleHold;
    case BridgeState::kEstop:
      return link::FollowerCommandState::kEstop;
  }
  return link::FollowerCommandState::kEstop;
}

std::string arm_key(int i) {
  return i == 0 ? "arm.left" : "arm.right";
}

// A value as the wire carries it: the decoder's arithmetic (lsb * per_lsb; + 0.0 turns a -0 into the +0 a
// decoder gives), so the typed output a sink takes is exactly what a CAN follower decodes from the frame.
double at_wire_resolution(double value, double per_lsb) {
  return std::round(value / per_lsb) * per_lsb + 0.0;
}

bool moving(BridgeState s) {
  return s == BridgeState::kEngaging || s == BridgeState::kEngaged || s == BridgeState::kStaleHold;
}

}  // namespace

const char* to_string(FollowerHealth h) {
  switch (h) {
    case FollowerHealth::kOk:
      return "ok";
    case FollowerHealth::kPoseUnknown:
      return "follower pose unknown";
    case FollowerHealth::kFault:
      return "follower reports a fault";
    case FollowerHealth::kTorqueOff:
      return "follower torque off";
    case FollowerHealth::kSilent:
      return "follower silent";
  }
  return "unknown";
}

BridgePipeline::BridgePipeline(const BridgeConfig& config) : config_(config) {
  // The configuration's rules (period, wire ranges, current limits, engage speed) are validate()'s, the
  // same the parser applies; what follows are the runtime's own structural checks.
  validate(config);
  period_ns_ = static_cast<std::uint64_t>(std::llround(config.period_s * 1e9));
  hold_delay_ns_ = static_cast<std::uint64_t>(std::llround(kHoldAfterPeriods * config.period_s * 1e9));
  bool any = false;
  for (int i = 0; i < 2; ++i) {
    const ArmBridgeConfig& c = config.arms[static_cast<std::size_t>(i)];
    ArmRuntime& a = arms_[static_cast<std::size_t>(i)];
    a.arm = static_cast<link::Arm>(i);
    if (!c.enabled) continue;
    any = true;
    a.enabled = true;
    if (c.arm != a.arm) throw BridgeConfigError(arm_key(i), "arm side does not match its table");
    if (a.map.configure(c.mapping) != core::Status::kOk)
      throw BridgeConfigError(arm_key(i) + ".joint", "the joint mapping is invalid");
    a.channels = c.mapping.joint_count + 1;
    SafetyConfig safety = c.safety;
    safety.period_s = config.period_s;
    if (safety.joint_count != a.channels)
      throw BridgeConfigError(arm_key(i) + ".safety", "needs one channel per joint plus the gripper");
    if (!a.safety.configure(safety))
      throw BridgeConfigError(arm_key(i) + ".safety", "the safety limits are invalid");
    a.validator = LeaderValidator(c.leader);
    for (int j = 0; j < a.channels; ++j) {
      a.current_limit_A[static_cast<std::size_t>(j)] = c.current_limit_A[static_cast<std::size_t>(j)];
    }
    a.engage_when_ready = config.engage_on_start;
    a.has_trigger = c.leader.has_trigger;
    a.gripper_leader_closed_rad = c.mapping.gripper.leader_closed;
    if (c.follower_state_timeout_ns == 0)
      throw BridgeConfigError(arm_key(i) + ".safety.follower_state_timeout_ms", "must be positive");
    a.follower_state_timeout_ns = c.follower_state_timeout_ns;
  }
  if (!any) throw BridgeConfigError("arm", "no arm is enabled");
}

void BridgePipeline::emit(Bus bus, const hal::CanFrame& frame, const FollowerOutput& follower) {
  if (output_count_ == kMaxOutputs) {
    ++stats_.output_overflows;
    return;
  }
  outputs_[output_count_++] = OutputFrame{bus, frame, follower};
}

void BridgePipeline::on_frame(Bus bus, const hal::CanFrame& frame, std::uint64_t t_ns) {
  for (ArmRuntime& a : arms_)
    if (a.enabled) start_clock(a, t_ns);
  if (bus == Bus::kFollower) {
    for (ArmRuntime& a : arms_)
      if (a.enabled && !frame.extended &&
          frame.id == link::follower_frame_id(a.arm, link::FollowerMessage::kState))
        return on_follower_state(a, frame, t_ns);
    ++stats_.ignored_frames;
    return;
  }
  if (bus != Bus::kLeader) return;
  if (!frame.extended && frame.id == link::kEstopId) {
    link::Estop e;
    if (link::decode(frame, e) == link::LinkStatus::kOk) return on_estop(e);
    ++stats_.ignored_frames;
    return;
  }
  if (!frame.extended && frame.id == link::kBridgeControlId) {
    link::BridgeControl c;
    if (link::decode(frame, c) == link::LinkStatus::kOk) return on_control(c, t_ns);
    ++stats_.ignored_frames;
    return;
  }
  for (ArmRuntime& a : arms_) {
    if (!a.enabled || frame.extended) continue;
    ArmPipelineStats& s = stats_.arms[index(a.arm)];
    if (frame.id == link::frame_id(a.arm, link::Message::kLeaderState))
      return on_leader_state(a, frame, t_ns);
    if (frame.id == link::frame_id(a.arm, link::Message::kClassicStateA) ||
        frame.id == link::frame_id(a.arm, link::Message::kClassicStateB) ||
        frame.id == link::frame_id(a.arm, link::Message::kClassicStateC)) {
      ++s.classic_state_frames;  // the classic-CAN fallback is not supported: counted for the report
      return;
    }
    if (frame.id == link::frame_id(a.arm, link::Message::kHeartbeat)) {
      ++s.heartbeats;
      return;
    }
    if (frame.id == link::frame_id(a.arm, link::Message::kFault)) {
      link::FaultReport r;
      if (link::decode(a.arm, frame, r) == link::LinkStatus::kOk) {
        ++s.fault_reports;
        s.last_leader_faults = r.fault_flags;
      }
      return;
    }
    if (frame.id == link::frame_id(a.arm, link::Message::kTimeSyncReply)) {
      link::TimeSyncReply r;
      if (link::decode(a.arm, frame, r) == link::LinkStatus::kOk) on_time_sync_reply(a, r, t_ns);
      return;
    }
  }
  ++stats_.ignored_frames;
}

void BridgePipeline::on_leader_state(ArmRuntime& a, const hal::CanFrame& frame, std::uint64_t t_ns) {
  ArmPipelineStats& s = stats_.arms[index(a.arm)];
  ++s.leader_frames;
  link::LeaderState state;
  const link::LinkStatus status = link::decode(a.arm, frame, state);
  if (status != link::LinkStatus::kOk) {
    ++s.leader_decode_errors;
    s.last_decode_error = status;
    return;
  }
  s.leader_state_known = true;
  a.have_leader_state = true;
  a.last_leader_state = state;
  s.leader_shc_enabled = state.shc_enabled;
  s.leader_shc_transitioning = state.shc_transitioning;
  if (!a.shc_settled) {
    a.shc_settled = true;
    if (config_.leader_shc != LeaderShc::kLeave) send_shc(a, config_.leader_shc == LeaderShc::kOn);
    if (const auto& limits = config_.arms[index(a.arm)].leader_limits) send_limits(a, *limits);
  }
  // The leader says it is e-stopped (or fault-stopped), whether or not the bridge saw its Estop frame (it
  // may have latched while the bridge was not running): engage_on_start no longer applies, and a moving arm
  // is disengaged, so that the leader's reset alone never moves the follower.
  if (state.fault_flags & (link::kFaultEstopLatched | link::kFaultStop)) {
    ++s.leader_estop_states;
    a.engage_when_ready = false;
    if (moving(a.safety.state())) {
      a.safety.disengage();
      ++s.leader_estop_disengages;
    }
  }
  if (a.validator.check(state) != LeaderVerdict::kAccepted) return;
  core::JointVec<double> leader = core::JointVec<double>::Zero();
  const int joints = a.channels - 1;
  for (int j = 0; j < joints; ++j)
    leader[j] = static_cast<double>(state.position_rad[static_cast<std::size_t>(j)]);
  core::FollowerTargets<double> mapped;
  const double trigger_rad = a.has_trigger ? static_cast<double>(state.position_rad[link::kLinkJoints - 1])
                                           : a.gripper_leader_closed_rad;
  a.map.map(leader, trigger_rad, mapped);
  if (mapped.invalid_mask != 0) {
    ++s.mapped_invalid;
    return;
  }
  if (a.engage_when_ready && a.safety.state() == BridgeState::kDisengaged &&
      follower_health(a, t_ns) == FollowerHealth::kOk) {
    a.safety.engage();
    a.engage_when_ready = false;
  }
  Target target{};
  for (int j = 0; j < joints; ++j) target[static_cast<std::size_t>(j)] = mapped.joint_rad[j];
  // A leader without a trigger: the follower's gripper holds where its command is (its own pose from the
  // engage on), never opened or closed by a reading that does not exist.
  target[static_cast<std::size_t>(joints)] = a.has_trigger ? mapped.gripper : a.safety.command_rad(joints);
  a.last_leader_time_us = state.leader_time_us;
  step(a, t_ns, target);
}

void BridgePipeline::on_follower_state(ArmRuntime& a, const hal::CanFrame& frame, std::uint64_t t_ns) {
  ArmPipelineStats& s = stats_.arms[index(a.arm)];
  link::FollowerState state;
  if (link::decode(a.arm, frame, state) != link::LinkStatus::kOk || state.channel_count != a.channels) {
    ++s.follower_decode_errors;
    return;
  }
  // Newer means less than half the 16-bit range ahead; a repeated or older state (a stuck or replaying
  // follower) is not a sign of life. A run of consecutive "old" sequences is a follower controller that
  // restarted its count (as the leader validator resynchronises).
  if (a.have_follower_sequence &&
      static_cast<std::int16_t>(static_cast<std::uint16_t>(state.sequence - a.follower_sequence)) <= 0) {
    const bool next_in_run =
        a.follower_old_run > 0 && state.sequence == static_cast<std::uint16_t>(a.follower_old_last + 1u);
    a.follower_old_run = next_in_run ? a.follower_old_run + 1 : 1;
    a.follower_old_last = state.sequence;
    if (a.follower_old_run < LeaderValidator::kResyncRun) {
      ++s.follower_states_old;
      return;
    }
  }
  a.follower_old_run = 0;
  a.have_follower_sequence = true;
  a.follower_sequence = state.sequence;
  a.last_follower_state_ns = t_ns;
  a.last_follower_state = state;
  ++s.follower_states;
  s.follower_fault = state.fault;
  s.follower_torque_on = state.torque_on;
  Target pose{};
  bool complete = true;
  for (int j = 0; j < a.channels; ++j) {
    pose[static_cast<std::size_t>(j)] = state.position_rad[static_cast<std::size_t>(j)];
    complete = complete && std::isfinite(state.position_rad[static_cast<std::size_t>(j)]);
  }
  // Only a complete pose makes it known; a partial one still updates the channels it has (the filter keeps
  // the others) once the pose is known.
  if (complete || s.follower_pose_known) {
    a.safety.set_follower_pose(pose);
    s.follower_pose_known = true;
  }
}

void BridgePipeline::on_estop(const link::Estop& e) {
  if (e.latch) {
    ++stats_.estops;
    for (ArmRuntime& a : arms_)
      if (a.enabled) {
        a.safety.estop();
        a.engage_when_ready = false;
      }
  } else {
    ++stats_.estop_resets;
    for (ArmRuntime& a : arms_)
      if (a.enabled) a.safety.reset_estop();
  }
  // The follower's controllers see the e-stop (and its reset) directly too, not only as a command state.
  hal::CanFrame f;
  FollowerOutput typed;
  typed.kind = FollowerOutputKind::kEstop;
  typed.estop = e;
  if (link::encode(e, f) == link::LinkStatus::kOk) emit(Bus::kFollower, f, typed);
}

void BridgePipeline::on_control(const link::BridgeControl& c, std::uint64_t t_ns) {
  for (ArmRuntime& a : arms_) {
    if (!a.enabled || !(c.arm_mask & (1u << index(a.arm)))) continue;
    ArmPipelineStats& s = stats_.arms[index(a.arm)];
    if (c.command == link::BridgeControlCommand::kShcOn || c.command == link::BridgeControlCommand::kShcOff) {
      a.shc_settled = true;  // the operator's choice stands; the start's setting is not sent after it
      send_shc(a, c.command == link::BridgeControlCommand::kShcOn);
      continue;
    }
    if (c.command == link::BridgeControlCommand::kDisengage) {
      a.safety.disengage();
      a.engage_when_ready = false;
      continue;
    }
    const FollowerHealth health = follower_health(a, t_ns);
    if (health != FollowerHealth::kOk) {
      ++s.engage_refused;
      count(s.engage_refused_by, health);
      s.last_health_problem = health;
    } else {
      a.safety.engage();
    }
  }
}

void BridgePipeline::send_shc(ArmRuntime& a, bool on) {
  ArmPipelineStats& s = stats_.arms[index(a.arm)];
  // Feed-forward unchanged; every joint's SHC enabled (the protocol's default mask: a per-joint choice is
  // not a bridge setting).
  const link::ShcCommand cmd{on, 0xFF, 0xFFFF};
  hal::CanFrame f;
  if (link::encode(a.arm, cmd, f) != link::LinkStatus::kOk) return;
  emit(Bus::kLeader, f);
  ++s.shc_commands;
  s.shc_requested = true;
  s.shc_requested_on = on;
}

void BridgePipeline::send_limits(ArmRuntime& a, const link::LimitsUpdate& limits) {
  hal::CanFrame f;
  // validate() checked every limit against the wire's range, so this encodes.
  if (link::encode(a.arm, limits, f) != link::LinkStatus::kOk) return;
  emit(Bus::kLeader, f);
  ++stats_.arms[index(a.arm)].limits_updates;
}

FollowerHealth BridgePipeline::follower_health(const ArmRuntime& a, std::uint64_t t_ns) const {
  const ArmPipelineStats& s = stats_.arms[index(a.arm)];
  if (!s.follower_pose_known) return FollowerHealth::kPoseUnknown;
  if (s.follower_fault) return FollowerHealth::kFault;
  if (!s.follower_torque_on) return FollowerHealth::kTorqueOff;
  if (t_ns > a.last_follower_state_ns && t_ns - a.last_follower_state_ns > a.follower_state_timeout_ns)
    return FollowerHealth::kSilent;
  return FollowerHealth::kOk;
}

void BridgePipeline::count(FollowerHealthCounts& counts, FollowerHealth h) {
  switch (h) {
    case FollowerHealth::kOk:
      return;
    case FollowerHealth::kPoseUnknown:
      ++counts.pose_unknown;
      return;
    case FollowerHealth::kFault:
      ++counts.fault;
      return;
    case FollowerHealth::kTorqueOff:
      ++counts.torque_off;
      return;
    case FollowerHealth::kSilent:
      ++counts.silent;
      return;
  }
}

void BridgePipeline::on_time_sync_reply(ArmRuntime& a, const link::TimeSyncReply& r, std::uint64_t t_ns) {
  ArmPipelineStats& s = stats_.arms[index(a.arm)];
  const auto now_us = static_cast<std::uint32_t>(t_ns / 1000);
  const auto round_trip_us = static_cast<std::uint32_t>(now_us - r.host_time_us);  // wrap-safe
  if (round_trip_us > 100'000) return;  // a stale or foreign reply says nothing about the offset
  const std::uint32_t midpoint_us = r.host_time_us + round_trip_us / 2;
  s.leader_minus_host_us = static_cast<std::int32_t>(r.leader_time_us - midpoint_us);
  s.time_sync_round_trip_us = round_trip_us;
  s.clock_offset_known = true;
}

void BridgePipeline::skip_time(std::uint64_t skipped_ns) {
  for (ArmRuntime& a : arms_) {
    if (!a.enabled || !a.started) continue;
    a.last_step_ns += skipped_ns;
    if (a.last_follower_state_ns != 0) a.last_follower_state_ns += skipped_ns;
    a.safety.skip_time(skipped_ns);
  }
}

void BridgePipeline::start_clock(ArmRuntime& a, std::uint64_t t_ns) {
  if (a.started) return;
  a.started = true;
  a.last_step_ns = t_ns;
  a.next_time_sync_ns = t_ns;
}

void BridgePipeline::on_time(std::uint64_t t_ns) {
  for (ArmRuntime& a : arms_) {
    if (!a.enabled || !a.started) continue;
    // No leader state for 1.5 periods: a step without a target (the hold, the ramp's progress, and the
    // staleness watchdog's clock).
    if (t_ns >= a.last_step_ns + hold_delay_ns_) {
      ++stats_.arms[index(a.arm)].hold_steps;
      step(a, t_ns, std::nullopt);
    }
    if (t_ns >= a.next_time_sync_ns) {
      a.next_time_sync_ns = t_ns + kTimeSyncPeriod_ns;
      hal::CanFrame f;
      const link::TimeSyncRequest req{static_cast<std::uint32_t>(t_ns / 1000), ++a.time_sync_sequence};
      if (link::encode(a.arm, req, f) == link::LinkStatus::kOk) emit(Bus::kLeader, f);
    }
  }
}

std::uint64_t BridgePipeline::next_deadline_ns() const {
  std::uint64_t next = std::numeric_limits<std::uint64_t>::max();
  for (const ArmRuntime& a : arms_) {
    if (!a.enabled) continue;
    if (!a.started) continue;  // nothing received for this arm yet: nothing to hold, nobody to sync with
    next = std::min({next, a.last_step_ns + hold_delay_ns_, a.next_time_sync_ns});
  }
  return next;
}

void BridgePipeline::step(ArmRuntime& a, std::uint64_t t_ns, const std::optional<Target>& target) {
  ArmPipelineStats& s = stats_.arms[index(a.arm)];
  a.last_step_ns = std::max(a.last_step_ns, t_ns);
  ++s.steps;
  // A follower that faults, goes limp or falls silent is not driven: the arm is disengaged (no motion
  // command), counted by reason, and waits for an explicit engage.
  if (moving(a.safety.state())) {
    const FollowerHealth health = follower_health(a, t_ns);
    if (health != FollowerHealth::kOk) {
      a.safety.disengage();
      a.engage_when_ready = false;
      count(s.disengaged_by, health);
      s.last_health_problem = health;
    }
  }
  const SafetyCommand& cmd = a.safety.step(t_ns, target);
  s.state = cmd.state;
  if (!s.follower_pose_known) return;  // never command a follower whose pose we have not seen

  link::FollowerCommand out;
  out.state = wire_state(cmd.state);
  out.sequence = ++a.command_sequence;
  out.leader_time_us = target ? a.last_leader_time_us : 0;
  out.channel_count = a.channels;
  out.clipped_mask = cmd.clipped_mask;
  link::RawTargetRecord raw;
  raw.state = out.state;
  raw.sequence = out.sequence;
  raw.channel_count = a.channels;
  raw.clipped_mask = cmd.clipped_mask;
  for (int j = 0; j < a.channels; ++j) {
    const auto k = static_cast<std::size_t>(j);
    out.target_rad[k] = cmd.command_rad[k];
    out.current_limit_A[k] = a.current_limit_A[k];
    raw.raw_rad[k] = static_cast<float>(cmd.raw_rad[k]);
  }
  hal::CanFrame f;
  // The limits were checked against the wire's range at construction (validate()), so encoding cannot fail:
  // debug builds assert it. If it ever did, nothing is sent (the follower's own watchdog then stops it)
  // rather than a wrapped value.
  const bool encoded = link::encode(a.arm, out, f) == link::LinkStatus::kOk;
  assert(encoded && "a validated config's command always fits the wire");
  if (encoded) {
    FollowerOutput typed;
    typed.kind = FollowerOutputKind::kCommand;
    typed.arm = a.arm;
    typed.command = out;
    for (int j = 0; j < a.channels; ++j) {
      const auto k = static_cast<std::size_t>(j);
      typed.command.target_rad[k] = at_wire_resolution(out.target_rad[k], link::kFollowerPositionPerLsb_rad);
      typed.command.current_limit_A[k] =
          at_wire_resolution(out.current_limit_A[k], link::kFollowerCurrentPerLsb_A);
    }
    // The actuators follow the command's joints (the gripper is the last channel), through the same map.
    const int joints = a.channels - 1;
    a.map.actuator_targets(
        std::span<const double>(typed.command.target_rad.data(), static_cast<std::size_t>(joints)),
        typed.command.target_rad[static_cast<std::size_t>(joints)], typed.actuator_target_rad);
    typed.actuator_count = a.map.config().actuator_count;
    emit(Bus::kFollower, f, typed);
    ++s.commands_sent;
    if (cmd.state == BridgeState::kEngaged && (cmd.clipped_mask != 0)) {
      // The acceleration limit smooths every encoder step of the leader (a tick, 1.5 mrad, in a 1 ms step is
      // 1500 rad/s^2), so a set bit alone is not news: clipped is a target held off by more than the engaged
      // tolerance, as `airec sim teleop` counts it.
      const double tolerance_rad = a.safety.config().engaged_tolerance_rad;
      for (int j = 0; j < a.channels; ++j)
        if (std::isfinite(cmd.raw_rad[static_cast<std::size_t>(j)]) &&
            std::fabs(cmd.command_rad[static_cast<std::size_t>(j)] -
                      cmd.raw_rad[static_cast<std::size_t>(j)]) > tolerance_rad) {
          ++s.clipped_commands;
          break;
        }
    }
    a.last_command = out;
    a.last_raw_targets = raw;
  }
  if (link::encode(a.arm, raw, f) == link::LinkStatus::kOk) emit(Bus::kLogOnly, f);
}

}  // namespace airec::host::bridge
