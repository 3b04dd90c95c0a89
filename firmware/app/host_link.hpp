// The leader's side of the host link (docs/protocol.md): after every control tick, publish the leader state
// and apply what the host sent — e-stop, SHC on/off, feed-forward, per-joint enables, limit and neutral
// updates, time sync. Written against hal::CanPort, so the STM32G474's FDCAN, the emulated board's UART
// carrier and the simulator's in-memory bus run the same code.
//
// Limit and neutral updates reconfigure the core, which would step the output if SHC were on; they are
// applied only while SHC is off and settled (the host turns SHC off, updates, turns it on: each switch
// ramps), otherwise refused with kFaultCommandRejected. Invalid values (a neutral outside the joint limits, a
// limit of 0) are refused the same way: the core's own validation decides.
#pragma once

#include <cmath>
#include <cstdint>

#include "airec/hal/can_port.hpp"
#include "airec/link/leader_link.hpp"
#include "airec/link/leader_state_parts.hpp"
#include "boot.hpp"
#include "leader_app.hpp"

namespace airec::firmware {

struct HostLinkConfig {
  link::Arm arm = link::Arm::kLeft;
  bool classic_can = false;                   // classic-CAN fallback: positions only, every 3rd tick
  std::uint32_t heartbeat_every_ticks = 100;  // 10 Hz at 1 kHz
};

struct HostLinkStatistics {
  std::uint32_t frames_received = 0;
  std::uint32_t frames_ignored = 0;    // not for us (other arm, other ids)
  std::uint32_t frames_rejected = 0;   // ours, but malformed (decode error)
  std::uint32_t commands_refused = 0;  // well-formed, but not applicable now or invalid
  std::uint32_t send_failures = 0;
  std::uint32_t states_sent = 0;
  // Ticks in which the gripper trigger's reading was missing or refused (NaN sent in its slot).
  std::uint32_t trigger_readings_rejected = 0;
};

// now_ns / (2^kShift * kOdd) modulo 2^32 (the link's microsecond and millisecond fields wrap), exactly, in
// 32-bit operations: the M4 divides a uint64 in a libgcc call (~50 instructions), this takes ~15.
// With n = ns >> kShift = h * 2^32 + l, the quotient is n / kOdd, and modulo 2^32 that is
// (h % kOdd * 2^32 + l) / kOdd (below 2^32), where 2^32 = kOdd * kQuot + kRem and
// l = kOdd * (l / kOdd) + l % kOdd (tests/hil/host_link_hil_test.cpp compares both uses with the division).
template <unsigned kShift, std::uint32_t kOdd>
constexpr std::uint32_t divide_mod_2p32(std::uint64_t ns) {
  constexpr std::uint64_t k2p32 = 1ull << 32;
  constexpr auto kQuot = static_cast<std::uint32_t>(k2p32 / kOdd);
  constexpr auto kRem = static_cast<std::uint32_t>(k2p32 % kOdd);
  // h % kOdd * kRem + l % kOdd must not overflow.
  static_assert(static_cast<std::uint64_t>(kOdd - 1) * kRem + (kOdd - 1) < k2p32);
  const std::uint64_t n = ns >> kShift;
  const auto h_rem = static_cast<std::uint32_t>(n >> 32) % kOdd;
  const auto l = static_cast<std::uint32_t>(n);
  const std::uint32_t l_quot = l / kOdd;
  const std::uint32_t l_rem = l - kOdd * l_quot;
  return h_rem * kQuot + l_quot + (h_rem * kRem + l_rem) / kOdd;
}
// now_ns / 1000 modulo 2^32: 1000 = 2^3 * 125.
constexpr std::uint32_t microseconds_mod_2p32(std::uint64_t ns) {
  return divide_mod_2p32<3, 125>(ns);
}
// now_ns / 10^6 modulo 2^32: 10^6 = 2^6 * 15625 (the heartbeat's milliseconds, ~50 instructions less on the
// 10 Hz heartbeat's tick, which is the tick bench's max; 2026-12-21).
constexpr std::uint32_t milliseconds_mod_2p32(std::uint64_t ns) {
  return divide_mod_2p32<6, 15625>(ns);
}

template <hal::CanPort Port, typename App>
class HostLink {
 public:
  HostLink(Port& port, App& app, const HostLinkConfig& config = {})
      : port_(port), app_(app), config_(config) {
    link::encode(config_.arm, link::Heartbeat{}, heartbeat_frame_);
  }

  // Call once per control tick, after app.tick(), with a reading of the same clock (ns): LeaderMain passes
  // the tick's end, app.tick_finished_ns(), which stamps the state and the heartbeat.
  void after_tick(std::uint64_t now_ns) {
    hal::ReceivedCanFrame rx;
    while (port_.receive(rx)) handle(rx.frame, now_ns);
    publish(now_ns);
  }

  const HostLinkStatistics& statistics() const { return stats_; }

  // What boot() decided: the Fault frame carries it (boot fault, detail, joint) while the application is in
  // the safe state, so the host sees why the leader does not run (docs/protocol.md).
  void set_boot_report(const BootDecision& d) { boot_ = d; }
  // Which arm's identifiers to use (the STM32 board reads it from a strap pin at boot, after construction).
  void set_arm(link::Arm arm) {
    config_.arm = arm;
    link::encode(config_.arm, link::Heartbeat{}, heartbeat_frame_);
  }

 private:
  void handle(const hal::CanFrame& f, std::uint64_t now_ns) {
    ++stats_.frames_received;
    const link::Arm arm = config_.arm;
    if (f.id == link::kEstopId) {
      link::Estop e;
      if (link::decode(f, e) != link::LinkStatus::kOk) return reject();
      // A reset is honoured only when nothing else is wrong: the app is running (not in fault stop).
      if (e.latch) {
        app_.set_estop(true);
      } else if (app_.state() == AppState::kRunning) {
        app_.set_estop(false);
      } else {
        refuse();
      }
      return;
    }
    if (f.id == link::frame_id(arm, link::Message::kShcCommand)) {
      link::ShcCommand c;
      if (link::decode(arm, f, c) != link::LinkStatus::kOk) return reject();
      auto& shc = app_.leader_core().shc();
      for (int j = 0; j < app_.joint_count(); ++j) shc.set_joint_enabled(j, (c.joint_enable_mask >> j) & 1u);
      if (c.gravity_feedforward != 0xFF) shc.set_gravity_feedforward(c.gravity_feedforward == 1);
      app_.set_shc_enabled(c.enable);
      return;
    }
    if (f.id == link::frame_id(arm, link::Message::kLimitsUpdate) ||
        f.id == link::frame_id(arm, link::Message::kNeutralUpdate)) {
      return update_configuration(f);
    }
    if (f.id == link::frame_id(arm, link::Message::kTimeSyncRequest)) {
      link::TimeSyncRequest r;
      if (link::decode(arm, f, r) != link::LinkStatus::kOk) return reject();
      hal::CanFrame reply;
      link::encode(arm, link::TimeSyncReply{r.host_time_us, static_cast<std::uint32_t>(now_ns / 1000)},
                   reply);
      send(reply);
      return;
    }
    ++stats_.frames_ignored;
  }

  void update_configuration(const hal::CanFrame& f) {
    const link::Arm arm = config_.arm;
    auto& core = app_.leader_core();
    core::LeaderCoreConfig<float> next = core.config();
    if (f.id == link::frame_id(arm, link::Message::kLimitsUpdate)) {
      link::LimitsUpdate u;
      if (link::decode(arm, f, u) != link::LinkStatus::kOk) return reject();
      for (int j = 0; j < app_.joint_count(); ++j)
        next.shc.joints[static_cast<std::size_t>(j)].limit_Nm = u.limit_Nm[static_cast<std::size_t>(j)];
    } else {
      link::NeutralUpdate u;
      if (link::decode(arm, f, u) != link::LinkStatus::kOk) return reject();
      for (int j = 0; j < app_.joint_count(); ++j)
        next.shc.neutral_rad[j] = u.neutral_rad[static_cast<std::size_t>(j)];
    }
    const bool settled = !core.shc().enabled() && !app_.last_command().shc.transitioning;
    if (!settled) return refuse();
    // Keep the feed-forward and per-joint enables as switched since configure().
    next.shc.gravity_feedforward = core.shc().gravity_feedforward();
    for (int j = 0; j < app_.joint_count(); ++j)
      next.shc.joints[static_cast<std::size_t>(j)].enabled =
          core.shc().config().joints[static_cast<std::size_t>(j)].enabled;
    // LeaderCore::configure checks everything before it changes anything (the model is the one it already
    // holds; the SHC configuration is taken whole or not at all), so a refused update leaves the core as it
    // was.
    if (core.configure(core.gravity().model(), next) != core::Status::kOk) return refuse();
  }

  void publish(std::uint64_t now_ns) {
    const auto& raw = app_.raw_readings();
    const bool safe_state = app_.state() == AppState::kSafeState;
    // A missing or refused trigger reading is flagged as a joint's is (latched, bit 8 of the Fault frame's
    // mask), in the state of the same tick.
    static_assert(TriggerReading::kNoReply > TriggerReading::kOk &&
                  TriggerReading::kRejected > TriggerReading::kOk);
    if (raw.trigger > TriggerReading::kOk && !safe_state) {
      ++stats_.trigger_readings_rejected;
      trigger_rejected_ = true;
    }
    // Members, not locals: a fresh LeaderState and CanFrame are zeroed on construction (two memsets of ~100
    // bytes a tick) and every field that changes is written below anyway.
    link::LeaderState& s = state_;
    s.sequence = sequence_++;
    s.leader_time_us = microseconds_mod_2p32(now_ns);
    const auto& cmd = app_.last_command();
    auto& core = app_.leader_core();
    s.shc_enabled = core.shc().enabled();
    s.shc_transitioning = cmd.shc.transitioning;
    s.gravity_feedforward = core.shc().gravity_feedforward();
    s.app_state = to_link_state(app_.state());
    s.fault_flags = fault_flags();
    // The last slot is the gripper trigger's, whatever the joint count (docs/protocol.md): its reading as the
    // joint bus validated it, NaN when this leader has none or it was missing or refused this tick. Not in
    // the safe state, where no calibration says what the servos are.
    static_assert(core::kMaxJoints == link::kLinkJoints - 1, "joints, then the trigger's slot");
    constexpr int kTrigger = link::kLinkJoints - 1;
    const bool trigger = raw.trigger == TriggerReading::kOk && !safe_state;
    const int joints = app_.joint_count();
    hal::CanFrame& frame = frame_;
    if (!config_.classic_can) {
      // The frame written in parts (link/leader_state_parts.hpp): the same bytes as filling the state's slots
      // below and link::encode(), without the second pass over them (~190 instructions a tick on the M4).
      namespace parts = link::leader_state_parts;
      parts::encode_header(config_.arm, s, frame);
      // A local reference: the byte stores into the frame would otherwise make GCC reload it per joint.
      const GoalCurrents& currents = app_.last_currents();
      // Two loops, not one with a test of j per joint.
      int j = 0;
      for (; j < joints; ++j)
        parts::put_bounded(frame, j, raw.position_rad[j], raw.velocity_rad_s[j],
                           currents[static_cast<std::size_t>(j)]);
      for (; j < core::kMaxJoints; ++j) parts::put_unavailable(frame, j);
      // (DxlJointBus keeps the trigger's bounds within the wire's range: no clamp needed.)
      bool encoded = true;
      if (trigger) {
        encoded = parts::put(frame, kTrigger, raw.trigger_position_rad, raw.trigger_velocity_rad_s,
                             raw.trigger_current_lsb);
      } else {
        parts::put_unavailable(frame, kTrigger);
      }
      if (encoded && send(frame)) ++stats_.states_sent;
    } else {
      for (int j = 0; j < core::kMaxJoints; ++j) {
        const auto k = static_cast<std::size_t>(j);
        const bool joint = j < joints;
        s.position_rad[k] =
            joint ? clamp_nan(raw.position_rad[j], link::kLeaderSentMaxPosition_rad) : std::nanf("");
        s.velocity_rad_s[k] =
            joint ? clamp_nan(raw.velocity_rad_s[j], link::kLeaderSentMaxVelocity_rad_s) : std::nanf("");
        s.current_lsb[k] = joint ? app_.last_currents()[k] : link::kNotAvailable;
      }
      constexpr auto kTriggerSlot = static_cast<std::size_t>(kTrigger);
      s.position_rad[kTriggerSlot] = trigger ? raw.trigger_position_rad : std::nanf("");
      s.velocity_rad_s[kTriggerSlot] = trigger ? raw.trigger_velocity_rad_s : std::nanf("");
      s.current_lsb[kTriggerSlot] = trigger ? raw.trigger_current_lsb : link::kNotAvailable;
      if (s.sequence % 3 == 0) {
        std::array<hal::CanFrame, 3> frames;
        if (link::encode_classic(config_.arm, s, frames) == link::LinkStatus::kOk) {
          bool ok = true;
          for (const auto& f : frames) ok = send(f) && ok;
          if (ok) ++stats_.states_sent;
        }
      }
    }
    if (config_.heartbeat_every_ticks != 0 && s.sequence % config_.heartbeat_every_ticks == 0) {
      // Its own frame, encoded for this arm at construction and set_arm(): only the fields change.
      link::update_heartbeat(link::Heartbeat{s.app_state, s.sequence, milliseconds_mod_2p32(now_ns)},
                             heartbeat_frame_);
      send(heartbeat_frame_);
    }
    const std::uint16_t fresh = static_cast<std::uint16_t>(s.fault_flags & ~reported_faults_);
    if (fresh != 0) {
      link::FaultReport r{s.fault_flags, rejected_mask(), s.leader_time_us};
      if ((s.fault_flags & link::kFaultCalibrationInvalid) != 0) {
        r.joint_mask = 0;  // no joint is read in the safe state; the field carries the boot report
        r.boot_fault = static_cast<std::uint8_t>(boot_.fault);
        r.boot_detail = boot_.fault_detail;
        r.boot_joint = static_cast<std::int8_t>(
            boot_.fault_joint >= -1 && boot_.fault_joint <= 14 ? boot_.fault_joint : -1);
      }
      if (link::encode(config_.arm, r, frame) == link::LinkStatus::kOk) send(frame);
    }
    reported_faults_ = s.fault_flags;
  }

  std::uint16_t fault_flags() const {
    const AppFaults& f = app_.faults();
    std::uint16_t flags = 0;
    if (rejected_mask() != 0) flags |= link::kFaultJointReadingRejected;
    if (f.bus_read_errors) flags |= link::kFaultBusRead;
    if (app_.no_servos()) flags |= link::kFaultServoVanished;  // the bus stopped answering (latched)
    if (app_.loop_statistics().overruns) flags |= link::kFaultLoopOverrun;
    if (app_.estop_latched()) flags |= link::kFaultEstopLatched;
    if (app_.state() == AppState::kFaultStop) flags |= link::kFaultStop;
    if (app_.state() == AppState::kSafeState) flags |= link::kFaultCalibrationInvalid;
    if (stats_.commands_refused) flags |= link::kFaultCommandRejected;
    return flags;
  }

  // The joints' rejected readings since LeaderApp::clear_faults() or configure(), and bit 8 the trigger's
  // since this link started (the Fault frame's joint mask, bits 0-8).
  std::uint16_t rejected_mask() const {
    return static_cast<std::uint16_t>(app_.faults().rejected_joint_mask |
                                      (trigger_rejected_ ? 1u << (link::kLinkJoints - 1) : 0u));
  }

  // NaN unless finite and within the bound: NaN and +-inf fail the comparison (one test, not two, per value).
  static float clamp_nan(float v, float bound) { return std::fabs(v) < bound ? v : std::nanf(""); }

  static link::LeaderAppState to_link_state(AppState s) {
    switch (s) {
      case AppState::kUnconfigured:
        return link::LeaderAppState::kUnconfigured;
      case AppState::kWaitingForReadings:
        return link::LeaderAppState::kWaitingForReadings;
      case AppState::kRunning:
        return link::LeaderAppState::kRunning;
      case AppState::kFaultStop:
        return link::LeaderAppState::kFaultStop;
      case AppState::kSafeState:
        return link::LeaderAppState::kSafeState;
    }
    return link::LeaderAppState::kUnconfigured;
  }

  void reject() { ++stats_.frames_rejected; }
  void refuse() { ++stats_.commands_refused; }
  bool send(const hal::CanFrame& f) {
    if (port_.send(f)) return true;
    ++stats_.send_failures;
    return false;
  }

  Port& port_;
  App& app_;
  HostLinkConfig config_;
  HostLinkStatistics stats_{};
  std::uint16_t sequence_ = 0;
  std::uint16_t reported_faults_ = 0;
  bool trigger_rejected_ = false;
  BootDecision boot_{};
  link::LeaderState state_{};  // publish()'s, see there
  hal::CanFrame frame_{};
  hal::CanFrame heartbeat_frame_{};  // a Heartbeat of config_.arm, see publish()
};

}  // namespace airec::firmware
