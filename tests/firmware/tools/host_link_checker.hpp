// The host's side of the emulated board's host link, for the QEMU closed loop: the firmware's UART1 is a
// second QEMU chardev socket, and sim_servo_peer plays the host on it with this class. Bytes both ways are
// the COBS carrier (common/link/uart_carrier.hpp) of the CAN frames of docs/protocol.md, decoded and encoded
// with the project's own link::decode / link::encode.
//
// The host's script, keyed to the sequence numbers the firmware publishes (sequence k = control tick k):
//   - a TimeSyncRequest every time_sync_every ticks;
//   - SHC off at shc_off_at, on again at shc_on_at (ShcCommand);
//   - e-stop latch at estop_at, reset at estop_release_at.
// What it checks on every LeaderState: the sequence rises by exactly 1 with nothing lost, the app state is
// running, every joint's position equals the plant's at that tick's Sync Read (within an encoder tick and the
// arm's motion during the reply) and so does the gripper trigger's (the LeaderState's last slot, its servo
// the ninth on the bus), the leader's clock runs forward; that each command takes effect within
// response_ticks (SHC flag, e-stop flag and a Fault frame for it, currents 0 in every state of a latched
// tick), that each time-sync reply echoes its request and carries the leader time of the state published
// with it, and that heartbeats come at 10 Hz. The servo side (sim_servo_peer) adds what only the bus shows:
// the Goal Currents written in e-stop ticks are 0 (latched_before_tick()).
#pragma once

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "airec/link/leader_link.hpp"
#include "airec/link/uart_carrier.hpp"

namespace airec::test {

struct HostScript {
  link::Arm arm = link::Arm::kLeft;
  int time_sync_every = 250;
  int shc_off_at = 1000;
  int shc_on_at = 1300;
  int estop_at = 1600;
  int estop_release_at = 1700;
  int response_ticks = 20;  // a command must show in a state within this many ticks of being sent
  // One encoder tick (2 pi / 4096 = 1.53 mrad), the wire's 0.1 mrad, and the arm's motion during the ~0.6 ms
  // of one tick's replies.
  double position_tolerance_rad = 3e-3;
};

class HostLinkChecker {
 public:
  static constexpr int kJoints = 8;

  explicit HostLinkChecker(const HostScript& script) : script_(script) {}

  // The plant's joint angles and its trigger's when the servos answered Sync Read k.
  void record_plant(int tick, const std::array<double, kJoints>& q_rad, double trigger_rad) {
    if (static_cast<int>(plant_q_.size()) <= tick) {
      plant_q_.resize(static_cast<std::size_t>(tick) + 1);
      plant_trigger_rad_.resize(static_cast<std::size_t>(tick) + 1);
    }
    plant_q_[static_cast<std::size_t>(tick)] = q_rad;
    plant_trigger_rad_[static_cast<std::size_t>(tick)] = trigger_rad;
  }

  // Bytes from the firmware's UART1; the host's frames for it are appended to `out`.
  void hear(std::span<const std::uint8_t> bytes, std::vector<std::uint8_t>& out) {
    for (const std::uint8_t b : bytes) {
      const link::CarrierEvent e = rx_.push_byte(b);
      if (e == link::CarrierEvent::kFrame) {
        on_frame(rx_.frame(), out);
      } else if (e != link::CarrierEvent::kNone) {
        fail(std::string("carrier: ") + link::to_string(e));
      }
    }
  }

  // True if the firmware's state k published the e-stop latched: then every Goal Current of tick k + 1 is 0.
  bool latched_after_tick(int k) const {
    return k >= 0 && k < static_cast<int>(latched_.size()) && latched_[static_cast<std::size_t>(k)] != 0;
  }
  int states() const { return states_; }

  bool report(int expected_ticks, std::vector<std::string>& failures) const {
    std::printf(
        "PEER host link: states=%d (last sequence %d) heartbeats=%d faults=%d time_syncs=%u/%u "
        "positions compared=%d not_available=%d worst |q_link - q_plant|=%.5f rad; trigger compared=%d "
        "not_available=%d worst %.5f rad\n",
        states_, last_sequence_, heartbeats_, fault_frames_, time_sync_replies_, time_sync_requests_,
        positions_compared_, positions_not_available_, worst_position_error_rad_, triggers_compared_,
        triggers_not_available_, worst_trigger_error_rad_);
    std::printf(
        "PEER host link: SHC off seen at %d (sent %d), on at %d (sent %d); e-stop latched at %d (sent %d, "
        "fault frame %s), released at %d (sent %d); %d latched states with all currents 0\n",
        shc_off_seen_, shc_off_sent_, shc_on_seen_, shc_on_sent_, estop_seen_, estop_sent_,
        estop_fault_frame_ ? "yes" : "no", release_seen_, release_sent_, zero_current_states_);
    for (const std::string& f : failures_) failures.push_back("host link: " + f);
    if (expected_ticks >= 0 && states_ != expected_ticks)
      failures.push_back("host link: expected " + std::to_string(expected_ticks) + " LeaderState frames");
    const auto within = [&](int seen, int sent) {
      return sent >= 0 && seen >= sent && seen <= sent + script_.response_ticks;
    };
    if (!within(shc_off_seen_, shc_off_sent_)) failures.push_back("host link: SHC off did not take effect");
    if (!within(shc_on_seen_, shc_on_sent_)) failures.push_back("host link: SHC on did not take effect");
    if (!within(estop_seen_, estop_sent_) || !estop_fault_frame_)
      failures.push_back("host link: the e-stop latch was not reported (flag and Fault frame)");
    if (!within(release_seen_, release_sent_)) failures.push_back("host link: the e-stop reset did not");
    if (zero_current_states_ < script_.estop_release_at - script_.estop_at - script_.response_ticks)
      failures.push_back("host link: too few e-stop states with zero currents");
    if (time_sync_requests_ == 0 || time_sync_replies_ != time_sync_requests_)
      failures.push_back("host link: not every time-sync request was answered");
    if (positions_compared_ < (states_ - 10) * kJoints * 9 / 10)
      failures.push_back("host link: too few positions compared with the plant");
    // The trigger is lost only with its tick's reply (the corrupted ones), as the joints are.
    if (triggers_compared_ < (states_ - 10) * 9 / 10 ||
        triggers_not_available_ * kJoints > positions_not_available_)
      failures.push_back("host link: the gripper trigger missing from more states than the joints");
    if (heartbeats_ < states_ / 100 - 1) failures.push_back("host link: heartbeats missing");
    return failures.empty();
  }

 private:
  void fail(const std::string& why) {
    if (failures_.size() < 20) failures_.push_back(why);
    if (failures_.size() == 20) failures_.push_back("(further failures not listed)");
  }

  void on_frame(const hal::CanFrame& f, std::vector<std::uint8_t>& out) {
    const link::Arm arm = script_.arm;
    if (f.id == link::frame_id(arm, link::Message::kLeaderState)) {
      link::LeaderState s;
      const link::LinkStatus st = link::decode(arm, f, s);
      if (st != link::LinkStatus::kOk) return fail(std::string("LeaderState: ") + link::to_string(st));
      return on_state(s, out);
    }
    if (f.id == link::frame_id(arm, link::Message::kHeartbeat)) {
      link::Heartbeat hb;
      if (link::decode(arm, f, hb) != link::LinkStatus::kOk) return fail("undecodable heartbeat");
      ++heartbeats_;
      return;
    }
    if (f.id == link::frame_id(arm, link::Message::kFault)) {
      link::FaultReport r;
      if (link::decode(arm, f, r) != link::LinkStatus::kOk) return fail("undecodable Fault frame");
      ++fault_frames_;
      if (estop_sent_ >= 0 && (r.fault_flags & link::kFaultEstopLatched)) estop_fault_frame_ = true;
      return;
    }
    if (f.id == link::frame_id(arm, link::Message::kTimeSyncReply)) {
      link::TimeSyncReply r;
      if (link::decode(arm, f, r) != link::LinkStatus::kOk) return fail("undecodable TimeSyncReply");
      if (r.host_time_us != pending_sync_host_us_) fail("a time-sync reply did not echo its request");
      ++time_sync_replies_;
      expect_leader_time_us_ = r.leader_time_us;  // the state that follows was published at the same time
      return;
    }
    fail("unexpected frame id " + std::to_string(f.id));
  }

  void on_state(const link::LeaderState& s, std::vector<std::uint8_t>& out) {
    const int k = states_ == 0 ? s.sequence : static_cast<std::uint16_t>(last_sequence_ + 1);
    if (states_ == 0 && s.sequence != 0) fail("the first LeaderState's sequence is not 0");
    if (states_ > 0 && s.sequence != static_cast<std::uint16_t>(last_sequence_ + 1))
      fail("sequence jumped from " + std::to_string(last_sequence_) + " to " + std::to_string(s.sequence));
    if (states_ > 0 && s.leader_time_us <= last_leader_time_us_) fail("the leader's clock did not advance");
    if (expect_leader_time_us_ && s.leader_time_us != *expect_leader_time_us_)
      fail("a time-sync reply's leader time is not that of the state published with it");
    expect_leader_time_us_.reset();
    last_sequence_ = k;
    last_leader_time_us_ = s.leader_time_us;
    ++states_;
    // waiting for readings in the first tick or two; never a fault stop or the safe state
    if (k >= 5 && s.app_state != link::LeaderAppState::kRunning)
      fail("app state " + std::to_string(static_cast<int>(s.app_state)) + " at tick " + std::to_string(k));
    compare_positions(k, s);

    const bool latched = (s.fault_flags & link::kFaultEstopLatched) != 0;
    if (static_cast<int>(latched_.size()) <= k) latched_.resize(static_cast<std::size_t>(k) + 1);
    latched_[static_cast<std::size_t>(k)] = latched ? 1 : 0;
    if (latched_after_tick(k - 1)) {  // tick k ran latched: its currents are all 0
      bool zero = true;
      for (int j = 0; j < kJoints; ++j) zero = zero && s.current_lsb[static_cast<std::size_t>(j)] == 0;
      if (zero)
        ++zero_current_states_;
      else
        fail("a current was not 0 in e-stop tick " + std::to_string(k));
    }
    if (latched && estop_seen_ < 0 && estop_sent_ >= 0) estop_seen_ = k;
    if (!latched && release_sent_ >= 0 && release_seen_ < 0) release_seen_ = k;
    if (latched && (estop_sent_ < 0 || release_seen_ >= 0)) fail("e-stop flag without a latch");
    if (!s.shc_enabled && shc_off_sent_ >= 0 && shc_off_seen_ < 0) shc_off_seen_ = k;
    if (s.shc_enabled && shc_on_sent_ >= 0 && shc_on_seen_ < 0) shc_on_seen_ = k;
    if (!s.shc_enabled && (shc_off_sent_ < 0 || shc_on_seen_ >= 0)) fail("SHC off without a command");
    if (s.shc_enabled && shc_off_seen_ >= 0 && shc_on_sent_ < 0) fail("SHC on while commanded off");

    // The host's script.
    const link::Arm arm = script_.arm;
    hal::CanFrame f;
    if (k > 0 && k % script_.time_sync_every == 0) {
      pending_sync_host_us_ =
          static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                         std::chrono::steady_clock::now().time_since_epoch())
                                         .count());
      link::encode(arm, link::TimeSyncRequest{pending_sync_host_us_, ++time_sync_requests_}, f);
      send(f, out);
    }
    if (k == script_.shc_off_at || k == script_.shc_on_at) {
      link::ShcCommand c;
      c.enable = k == script_.shc_on_at;
      (c.enable ? shc_on_sent_ : shc_off_sent_) = k;
      link::encode(arm, c, f);
      send(f, out);
    }
    if (k == script_.estop_at || k == script_.estop_release_at) {
      const bool latch = k == script_.estop_at;
      (latch ? estop_sent_ : release_sent_) = k;
      link::encode(link::Estop{latch, static_cast<std::uint16_t>(k)}, f);
      send(f, out);
    }
  }

  void compare_positions(int k, const link::LeaderState& s) {
    if (k >= static_cast<int>(plant_q_.size())) return fail("a state for a tick the servos never read");
    const auto& q = plant_q_[static_cast<std::size_t>(k)];
    for (int j = 0; j < kJoints; ++j) {
      const float p = s.position_rad[static_cast<std::size_t>(j)];
      if (std::isnan(p)) {  // that servo's reply was lost this tick (the corrupted ones)
        ++positions_not_available_;
        continue;
      }
      const double e = std::fabs(static_cast<double>(p) - q[static_cast<std::size_t>(j)]);
      worst_position_error_rad_ = std::fmax(worst_position_error_rad_, e);
      ++positions_compared_;
      if (e > script_.position_tolerance_rad)
        fail("joint " + std::to_string(j + 1) + " at tick " + std::to_string(k) + ": link " +
             std::to_string(p) + " rad, plant " + std::to_string(q[static_cast<std::size_t>(j)]) + " rad");
    }
    constexpr auto kTrigger = static_cast<std::size_t>(link::kLinkJoints - 1);
    const float trigger = s.position_rad[kTrigger];
    if (std::isnan(trigger)) {
      ++triggers_not_available_;
      return;
    }
    const double e =
        std::fabs(static_cast<double>(trigger) - plant_trigger_rad_[static_cast<std::size_t>(k)]);
    worst_trigger_error_rad_ = std::fmax(worst_trigger_error_rad_, e);
    ++triggers_compared_;
    if (e > script_.position_tolerance_rad)
      fail("gripper trigger at tick " + std::to_string(k) + ": link " + std::to_string(trigger) +
           " rad, plant " + std::to_string(plant_trigger_rad_[static_cast<std::size_t>(k)]) + " rad");
  }

  static void send(const hal::CanFrame& f, std::vector<std::uint8_t>& out) {
    std::array<std::uint8_t, link::kCarrierFrameMaxBytes> bytes{};
    const std::size_t n = link::encode_carrier_frame(f, bytes);
    out.insert(out.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
  }

  HostScript script_;
  link::CarrierReceiver rx_{};
  std::vector<std::array<double, kJoints>> plant_q_;
  std::vector<double> plant_trigger_rad_;
  std::vector<std::uint8_t> latched_;
  std::vector<std::string> failures_;
  int states_ = 0;
  int last_sequence_ = -1;
  std::uint32_t last_leader_time_us_ = 0;
  std::optional<std::uint32_t> expect_leader_time_us_;
  int heartbeats_ = 0;
  int fault_frames_ = 0;
  std::uint32_t pending_sync_host_us_ = 0;
  std::uint32_t time_sync_requests_ = 0;
  std::uint32_t time_sync_replies_ = 0;
  int positions_compared_ = 0;
  int positions_not_available_ = 0;
  double worst_position_error_rad_ = 0.0;
  int triggers_compared_ = 0;
  int triggers_not_available_ = 0;
  double worst_trigger_error_rad_ = 0.0;
  int zero_current_states_ = 0;
  int shc_off_sent_ = -1, shc_off_seen_ = -1, shc_on_sent_ = -1, shc_on_seen_ = -1;
  int estop_sent_ = -1, estop_seen_ = -1, release_sent_ = -1, release_seen_ = -1;
  bool estop_fault_frame_ = false;
};

}  // namespace airec::test
