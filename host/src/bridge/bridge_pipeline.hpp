// The bridge's pipeline, as a deterministic function of its inputs: received frames (leader bus, follower
// bus) and the passing of time, each with a timestamp, in; frames to send (and to log) out. The real-time
// loop (bridge_loop) feeds it kernel receive timestamps; `airec bridge --replay` feeds it a log's. Same
// inputs, same outputs, bit for bit — which is what makes a replay a test.
//
// Per arm: receive -> decode (link::decode) -> validate (LeaderValidator) -> map (core::JointMap: offsets,
// signs, tandem actuators, gripper) -> safety (SafetyFilter: limits, slew, bumpless engage, staleness hold,
// latched e-stop) -> encode (link::FollowerCommand) -> send. A follower-bus output carries, next to its
// frame, the typed command and its actuator targets (FollowerOutput): what the follower sinks take. Each
// accepted state is stepped at once (no added latency); the safety stage moves each step for the time since
// the previous one (at most a period), so however the frames come — early, late, bunched — the velocity and
// acceleration limits hold in wall time. With no leader state for 1.5 periods the arm steps without a target
// (the hold, the ramp's progress, and the staleness watchdog's clock).
//
// SHC: when an arm's leader first reports (its first decoded LeaderState), a ShcCommand with
// config.leader_shc goes to it (nothing for "leave"); a BridgeControl SHC on/off sends one to each leader of
// its mask at once. The leader's own report (LeaderState flags) is kept in the stats.
//
// Nothing is commanded to an arm whose follower pose is unknown (no FollowerState yet): its first command
// would otherwise be a jump to zero. Engaging such an arm is refused and counted.
//
// Follower health (docs/bridge.md, "Safety case"): each FollowerState's fault and torque-on flags and its
// sequence are read; a state whose sequence is not newer than the last is counted and otherwise ignored
// (it does not count as a sign of life). Engage is refused, and an engaged (engaging, stale-hold) arm is
// disengaged, when its follower reports a fault, reports torque off (limp), or has sent no newer state for
// follower_state_timeout; each with its own counter. After such a disengage, and after any e-stop (an
// Estop frame, the bridge's own, or a LeaderState carrying the e-stop or fault-stop flag), the arm moves
// again only after an explicit engage, whatever engage_on_start says.
//
// No allocation after construction; outputs go to a fixed-capacity buffer the caller drains.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "airec/core/joint_map.hpp"
#include "airec/hal/can_frame.hpp"
#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/follower_sink.hpp"
#include "bridge/leader_validator.hpp"
#include "bridge/safety_filter.hpp"

namespace airec::host::bridge {

enum class Bus : std::uint8_t { kLeader = 0, kFollower = 1, kLogOnly = 2 };

struct OutputFrame {
  Bus bus = Bus::kFollower;
  hal::CanFrame frame{};
  // Bus::kFollower: what the frame says, typed, for the follower sinks (follower_sink.hpp), which take it
  // with the frame and never decode the frame.
  FollowerOutput follower{};
};

// Why an engage was refused or an engaged arm was disengaged by the follower's health.
struct FollowerHealthCounts {
  std::uint64_t pose_unknown = 0;  // no complete FollowerState yet (engage only)
  std::uint64_t fault = 0;         // the follower reports a fault
  std::uint64_t torque_off = 0;    // the follower reports torque off (limp)
  std::uint64_t silent = 0;        // no newer FollowerState for follower_state_timeout
};
enum class FollowerHealth : std::uint8_t { kOk, kPoseUnknown, kFault, kTorqueOff, kSilent };
const char* to_string(FollowerHealth h);

struct ArmPipelineStats {
  std::uint64_t leader_frames = 0;  // LeaderState frames for this arm
  std::uint64_t leader_decode_errors = 0;
  link::LinkStatus last_decode_error = link::LinkStatus::kOk;
  std::uint64_t mapped_invalid = 0;  // accepted by the validator but a mapped target was not finite
  std::uint64_t steps = 0;
  std::uint64_t hold_steps = 0;  // steps without a new target
  std::uint64_t commands_sent = 0;
  // Commands sent while engaged in which the safety stage held a target off its raw value by more than the
  // engaged tolerance (limits, velocity or acceleration; the engage ramp, which moves every target by
  // design, is not counted).
  std::uint64_t clipped_commands = 0;
  std::uint64_t engage_refused = 0;  // engage asked and refused (all reasons; by reason below)
  std::uint64_t follower_states = 0;
  std::uint64_t follower_decode_errors = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t fault_reports = 0;
  std::uint16_t last_leader_faults = 0;
  bool follower_pose_known = false;
  BridgeState state = BridgeState::kDisengaged;
  // Follower health (D3): the last FollowerState's flags, states that were not newer, and the reasons.
  bool follower_fault = false;
  bool follower_torque_on = false;
  std::uint64_t follower_states_old = 0;  // sequence not newer than the last: ignored
  FollowerHealthCounts engage_refused_by{};
  FollowerHealthCounts disengaged_by{};  // engaged/engaging/stale-hold arms disengaged by follower health
  FollowerHealth last_health_problem = FollowerHealth::kOk;
  // LeaderStates carrying the leader's e-stop or fault-stop flag; each cancels engage_on_start, and the first
  // of a run disengages a moving arm (counted in leader_estop_disengages).
  std::uint64_t leader_estop_states = 0;
  std::uint64_t leader_estop_disengages = 0;
  // Classic-CAN ClassicState A/B/C frames from this arm's leader: not supported (the bridge decodes only the
  // CAN FD LeaderState); the report says "classic CAN leader frames: unsupported, configure the leader for
  // CAN FD".
  std::uint64_t classic_state_frames = 0;
  // SHC (docs/bridge.md, "SHC"): what the last decoded LeaderState reports, and what the bridge asked for
  // (config leader_shc when the leader first reported, BridgeControl SHC on/off since) in ShcCommand frames.
  bool leader_state_known = false;
  bool leader_shc_enabled = false;
  bool leader_shc_transitioning = false;
  bool shc_requested = false;  // a ShcCommand was sent; shc_requested_on says which
  bool shc_requested_on = false;
  std::uint64_t shc_commands = 0;
  std::uint64_t limits_updates = 0;  // LimitsUpdate frames sent (config leader_limits, at the first report)
  // Leader clock offset from the time sync (leader_us - host_us), valid once a reply arrived.
  bool clock_offset_known = false;
  std::int64_t leader_minus_host_us = 0;
  std::int64_t time_sync_round_trip_us = 0;
};

struct PipelineStats {
  std::array<ArmPipelineStats, 2> arms{};
  std::uint64_t estops = 0;  // latch frames taken (leader bus, local)
  std::uint64_t estop_resets = 0;
  std::uint64_t ignored_frames = 0;    // frames on our buses that are not ours (other nodes)
  std::uint64_t output_overflows = 0;  // outputs dropped because the caller did not drain (a bug)
  // advance_to calls that found their first due deadline more than max_lag_ns behind and took one step at
  // the new time instead of the missed ones (a stalled or suspended loop; each is a time-jump record in the
  // log).
  std::uint64_t time_jumps = 0;
};

// The time-jump record: log-only (the raw interface), never on a bus. Classic, 8 bytes: the time skipped
// (new time - the first deadline that was due) in ns, little-endian. A replay meeting one jumps at its time
// too, which is what keeps a replay exact across a stall.
inline constexpr std::uint32_t kTimeJumpRecordId = 0x7F1;  // 0x7F0 is the session record (bridge_replay.hpp)
inline hal::CanFrame time_jump_record(std::uint64_t skipped_ns) {
  hal::CanFrame f{};
  f.id = kTimeJumpRecordId;
  f.length_bytes = 8;
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(skipped_ns >> (8 * i));
  return f;
}
inline bool is_time_jump_record(const hal::CanFrame& f) {
  return !f.extended && !f.fd && f.id == kTimeJumpRecordId && f.length_bytes == 8;
}
inline std::uint64_t time_jump_skipped_ns(const hal::CanFrame& record) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(record.data[i]) << (8 * i);
  return v;
}

class BridgePipeline {
 public:
  static constexpr std::size_t kMaxOutputs = 32;

  // Throws BridgeConfigError if the configuration cannot be run (parse_bridge_config already checks this;
  // the pipeline checks again so a hand-built configuration is held to the same rules).
  explicit BridgePipeline(const BridgeConfig& config);

  // A frame received on bus at t_ns (its receive timestamp). Leader bus: LeaderState, e-stop,
  // BridgeControl, heartbeat, fault, time sync reply. Follower bus: FollowerState.
  void on_frame(Bus bus, const hal::CanFrame& frame, std::uint64_t t_ns);
  // Time has reached t_ns: steps that are due run now (hold steps, time sync requests).
  void on_time(std::uint64_t t_ns);
  // When on_time() next has something to do (ns, same clock as the inputs; max when nothing is due).
  std::uint64_t next_deadline_ns() const;
  // on_time() at every deadline up to and including t_ns, in order, handing each one's outputs to
  // sink(const OutputFrame&, std::uint64_t deadline_ns) and clearing them: what the loop and the replay call
  // before each input and when they wake, so both take the same steps at the same times. (The outputs of the
  // frames before must have been drained.)
  //
  // Bounded: when the first due deadline is more than max_lag_ns behind t_ns, the missed deadlines are not
  // stepped back to back (a burst of commands, each moving up to a period's worth, sent in no time; after a
  // wrong clock, 10^12 of them). Instead one step is taken at t_ns, counted in time_jumps and preceded by a
  // time-jump record (log-only output). The live loop passes a period; the replay passes kNoTimeJump and,
  // where the log holds a time-jump record, walks to just before the deadline the live run skipped from, then
  // passes 0 — so it jumps exactly where the live run did.
  static constexpr std::uint64_t kNoTimeJump = ~std::uint64_t{0};
  template <typename Sink>
  void advance_to(std::uint64_t t_ns, Sink&& sink, std::uint64_t max_lag_ns = kNoTimeJump) {
    std::uint64_t d = next_deadline_ns();
    if (d > t_ns) return;
    if (t_ns - d > max_lag_ns) {
      ++stats_.time_jumps;
      emit(Bus::kLogOnly, time_jump_record(t_ns - d));
      skip_time(t_ns - d);
      d = t_ns;
    }
    for (;;) {
      on_time(d);
      for (const OutputFrame& o : outputs()) sink(o, d);
      clear_outputs();
      const std::uint64_t next = next_deadline_ns();
      if (next <= d || next > t_ns) break;  // no progress: never spin (deadlines always move forward)
      d = next;
    }
  }

  std::span<const OutputFrame> outputs() const { return {outputs_.data(), output_count_}; }
  void clear_outputs() { output_count_ = 0; }

  const PipelineStats& stats() const { return stats_; }
  const SafetyCounters& safety_counters(link::Arm arm) const { return arms_[index(arm)].safety.counters(); }
  const LeaderValidatorCounters& validator_counters(link::Arm arm) const {
    return arms_[index(arm)].validator.counters();
  }
  bool arm_enabled(link::Arm arm) const { return arms_[index(arm)].enabled; }
  // The arm's safety state now (the stats' state is the one of the last step).
  BridgeState safety_state(link::Arm arm) const { return arms_[index(arm)].safety.state(); }
  // The command last sent to an arm (for tests and the stats report).
  const link::FollowerCommand& last_command(link::Arm arm) const { return arms_[index(arm)].last_command; }
  // What the recorder samples (bridge/episode_sampler.hpp), as the pipeline took it: the last decoded
  // LeaderState (nullptr before the first), the last accepted FollowerState and its input time (nullptr
  // before the first), the raw targets of the last command (the RawTargetRecord it logged; nullptr before
  // the first command).
  const link::LeaderState* last_leader_state(link::Arm arm) const {
    return arms_[index(arm)].have_leader_state ? &arms_[index(arm)].last_leader_state : nullptr;
  }
  const link::FollowerState* last_follower_state(link::Arm arm, std::uint64_t& t_ns) const {
    const ArmRuntime& a = arms_[index(arm)];
    t_ns = a.last_follower_state_ns;
    return a.have_follower_sequence ? &a.last_follower_state : nullptr;
  }
  const link::RawTargetRecord* last_raw_targets(link::Arm arm) const {
    return arms_[index(arm)].last_command.channel_count > 0 ? &arms_[index(arm)].last_raw_targets : nullptr;
  }

 private:
  using Target = std::array<double, kMaxBridgeJoints>;
  struct ArmRuntime {
    bool enabled = false;
    link::Arm arm = link::Arm::kLeft;
    int channels = 0;  // mapping joints + the gripper
    LeaderValidator validator{LeaderValidatorConfig{}};
    core::JointMap<double> map{};
    SafetyFilter safety{};
    std::array<double, link::kFollowerChannels> current_limit_A{};
    std::uint64_t last_step_ns = 0;
    bool started = false;  // first input seen: the clocks are set
    std::uint32_t last_leader_time_us = 0;
    std::uint16_t command_sequence = 0;
    link::FollowerCommand last_command{};
    link::RawTargetRecord last_raw_targets{};
    bool have_leader_state = false;
    link::LeaderState last_leader_state{};
    link::FollowerState last_follower_state{};
    std::uint64_t next_time_sync_ns = 0;
    std::uint32_t time_sync_sequence = 0;
    bool engage_when_ready = false;
    bool has_trigger = true;
    double gripper_leader_closed_rad = 0.0;  // what the map is given for a leader without a trigger
    std::uint64_t follower_state_timeout_ns = 0;
    bool have_follower_sequence = false;
    std::uint16_t follower_sequence = 0;
    std::uint64_t last_follower_state_ns = 0;
    int follower_old_run = 0;  // consecutive sequences that looked old (a restarted follower count)
    std::uint16_t follower_old_last = 0;
    bool shc_settled = false;  // the start's ShcCommand was sent, was not needed, or a control overrode it
  };
  static std::size_t index(link::Arm arm) { return static_cast<std::size_t>(arm); }

  void on_leader_state(ArmRuntime& a, const hal::CanFrame& frame, std::uint64_t t_ns);
  void on_follower_state(ArmRuntime& a, const hal::CanFrame& frame, std::uint64_t t_ns);
  void on_estop(const link::Estop& estop);
  void on_control(const link::BridgeControl& control, std::uint64_t t_ns);
  FollowerHealth follower_health(const ArmRuntime& a, std::uint64_t t_ns) const;
  static void count(FollowerHealthCounts& counts, FollowerHealth h);
  void send_shc(ArmRuntime& a, bool on);
  void send_limits(ArmRuntime& a, const link::LimitsUpdate& limits);
  void on_time_sync_reply(ArmRuntime& a, const link::TimeSyncReply& reply, std::uint64_t t_ns);
  // A time jump (advance_to): the bridge was away for skipped_ns. Every clock that judges the leader or the
  // follower by their silence, and the safety stage's step clock, move on by it (SafetyFilter::skip_time).
  void skip_time(std::uint64_t skipped_ns);
  static void start_clock(ArmRuntime& a, std::uint64_t t_ns);
  void step(ArmRuntime& a, std::uint64_t t_ns, const std::optional<Target>& target);
  void emit(Bus bus, const hal::CanFrame& frame, const FollowerOutput& follower = {});

  BridgeConfig config_;
  std::uint64_t period_ns_ = 1'000'000;
  std::uint64_t hold_delay_ns_ = 1'500'000;
  std::array<ArmRuntime, 2> arms_{};
  std::array<OutputFrame, kMaxOutputs> outputs_{};
  std::size_t output_count_ = 0;
  PipelineStats stats_{};
};

}  // namespace airec::host::bridge
