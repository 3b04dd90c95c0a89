#include "calibration/gravity_capture.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <numbers>

#include "airec/dxl/arm_bus.hpp"
#include "airec/dxl/control_table.hpp"
#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/dxl/servo_setup.hpp"

namespace airec::host {
namespace {

constexpr int kRuntimeFailure = 1;
constexpr int kBadInput = 2;
// A joint may read this far past its URDF limit at bring-up (a limit stop's give, a limp arm resting on it)
// before the reading is taken for a wrong calibration. 2026-12-22: MuJoCo's soft limits let the resting
// leader sink ~0.01 rad past them.
constexpr double kLimitReadingTolerance_rad = 0.05;
// Two servos of one joint (a tandem) that read further apart than this do not drive the same joint.
constexpr double kTandemAgreement_rad = 0.05;
constexpr int kReadAttempts = 3;  // a lost reply is retried; three in a row is a silent servo

std::uint64_t ns_of(double s) {
  return static_cast<std::uint64_t>(std::llround(s * 1e9));
}

std::string hardware_error_text(std::uint8_t bits) {
  static constexpr std::array<const char*, 8> kNames = {
      "input voltage",    "bit 1",    "overheating", "motor encoder",
      "electrical shock", "overload", "bit 6",       "bit 7"};
  std::string text;
  for (int b = 0; b < 8; ++b)
    if (bits & (1u << b))
      text += (text.empty() ? "" : ", ") + std::string(kNames[static_cast<std::size_t>(b)]);
  return text.empty() ? "none" : text;
}

}  // namespace

std::vector<CaptureServo> sim_capture_servos(bool follower) {
  std::vector<CaptureServo> servos;
  if (follower) {  // joint1_a, joint1_b (gear -1: mirrored), joint2..joint8, gripper_finger
    servos.push_back({1, 0, {2048, 1}});
    servos.push_back({2, 0, {2048, -1}});
    for (int j = 1; j < 8; ++j) servos.push_back({static_cast<std::uint8_t>(j + 2), j, {2048, 1}});
    servos.push_back({10, kCalibrationGripper, {2048, 1}});
  } else {  // joint1..joint8, gripper_trigger
    for (int j = 0; j < 8; ++j) servos.push_back({static_cast<std::uint8_t>(j + 1), j, {2048, 1}});
    servos.push_back({9, kCalibrationGripper, {2048, 1}});
  }
  return servos;
}

std::vector<CaptureServo> capture_servos_from_calibration(const JointCalibration& calibration,
                                                          int joint_count) {
  std::vector<CaptureServo> servos;
  for (const ServoCalibration& s : calibration.servos) {
    if (s.joint != kCalibrationGripper && (s.joint < 0 || s.joint >= joint_count))
      throw CaptureError("servo ID " + std::to_string(s.id) + " drives joint " + std::to_string(s.joint + 1) +
                             ", but the URDF's chain has " + std::to_string(joint_count) + " joints",
                         kBadInput);
    servos.push_back({s.id, s.joint, s.map});
  }
  for (int j = 0; j < joint_count; ++j)
    if (std::none_of(servos.begin(), servos.end(), [j](const CaptureServo& s) { return s.joint == j; }))
      throw CaptureError("the joint calibration has no servo for joint " + std::to_string(j + 1), kBadInput);
  return servos;
}

// The arm's servos on the transport: the leader loop's Sync Read of current, velocity and position
// (dxl::ArmBus), bring-up (dxl::ServoConfigurator), single writes, a Sync Write of Goal Position and a Sync
// Read of any one register.
class GravityCapture::Bus {
 public:
  Bus(ServoTransport& transport, std::vector<std::uint8_t> ids, std::uint32_t reply_timeout_ns)
      : bus_{transport},
        clock_{transport},
        ids_(std::move(ids)),
        arm_(bus_, clock_),
        setup_(bus_, clock_, reply_timeout_ns),
        timeout_ns_(reply_timeout_ns) {
    dxl::ArmBusConfig c;
    c.ids = ids_;
    c.read_mode = dxl::ReadMode::kSyncRead;
    c.reply_timeout_ns = reply_timeout_ns;
    if (arm_.configure(c) != dxl::Result::kOk)
      throw CaptureError("cannot build the Sync Read for " + std::to_string(ids_.size()) +
                             " servos (at most " + std::to_string(dxl::kMaxArmServos) + ", each ID once)",
                         kBadInput);
  }

  dxl::SetupResult configure(const dxl::ServoSetup& s) { return setup_.configure(s); }
  bool read(dxl::ArmFeedback& out) { return arm_.read_feedback(out); }

  bool write_one(std::uint8_t id, dxl::xm::Field field, std::uint32_t value) {
    std::array<std::uint8_t, 4> data{};
    dxl::write_le(data, 0, field.size_bytes, value);
    const dxl::EncodeResult e = dxl::encode_write(
        id, field.address, std::span<const std::uint8_t>(data.data(), field.size_bytes), tx_);
    return e.ok() && transact(std::span<const std::uint8_t>(tx_.data(), e.size_bytes), {id}, 0, nullptr);
  }

  bool write_goal_positions(const std::vector<std::int32_t>& ticks) {
    std::vector<std::array<std::uint8_t, 4>> data(ids_.size());
    std::vector<dxl::SyncWriteEntry> entries;
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      dxl::write_le(data[i], 0, 4, static_cast<std::uint32_t>(ticks[i]));
      entries.push_back({ids_[i], std::span<const std::uint8_t>(data[i].data(), 4)});
    }
    const dxl::EncodeResult e = dxl::encode_sync_write(dxl::xm::kGoalPosition.address, 4, entries, tx_);
    return e.ok() && bus_.send(std::span<const std::uint8_t>(tx_.data(), e.size_bytes));
  }

  // One register of every servo in `ids`; values[k] is servo k's, or -1 if it did not answer.
  std::vector<std::int64_t> sync_read(dxl::xm::Field field, const std::vector<std::uint8_t>& ids) {
    std::vector<std::int64_t> values(ids.size(), -1);
    const dxl::EncodeResult e = dxl::encode_sync_read(field.address, field.size_bytes, ids, tx_);
    if (e.ok())
      transact(std::span<const std::uint8_t>(tx_.data(), e.size_bytes), ids, field.size_bytes, &values);
    return values;
  }

 private:
  // Sends the request and collects a good status of every servo in ids (the params into values, when given).
  bool transact(std::span<const std::uint8_t> request, const std::vector<std::uint8_t>& ids,
                std::size_t bytes, std::vector<std::int64_t>* values) {
    rx_.reset();
    if (!bus_.send(request)) return false;
    const std::uint64_t deadline = clock_.now_ns() + timeout_ns_;
    std::vector<bool> answered(ids.size(), false);
    std::size_t got = 0;
    std::array<std::uint8_t, 1> byte{};
    while (got < ids.size() && bus_.receive(byte, deadline) == 1) {
      for (dxl::RxEvent ev = rx_.push_byte(byte[0]); ev != dxl::RxEvent::kNone; ev = rx_.poll()) {
        dxl::StatusPacket status;
        if (ev != dxl::RxEvent::kPacketReady ||
            dxl::decode_status(rx_.packet(), params_, status) != dxl::Result::kOk ||
            dxl::error_number(status.error) != dxl::ErrorNumber::kNone)
          continue;
        for (std::size_t k = 0; k < ids.size(); ++k) {
          if (ids[k] != status.id || answered[k]) continue;
          if (values != nullptr) {
            std::uint32_t raw = 0;
            if (status.params.size() != bytes || !dxl::read_le(status.params, 0, bytes, raw)) continue;
            (*values)[k] = raw;
          }
          answered[k] = true;
          ++got;
        }
      }
    }
    return got == ids.size();
  }

  TransportBus bus_;
  TransportClock clock_;
  std::vector<std::uint8_t> ids_;
  dxl::ArmBus<TransportBus, TransportClock> arm_;
  dxl::ServoConfigurator<TransportBus, TransportClock> setup_;
  std::uint64_t timeout_ns_;
  std::array<std::uint8_t, dxl::kMaxPacketBytes> tx_{};
  std::array<std::uint8_t, dxl::kMaxPacketBytes> params_{};
  dxl::Receiver rx_{};
};

struct GravityCapture::Reading {
  dxl::ArmFeedback feedback;
};

GravityCapture::GravityCapture(ServoTransport& transport, CaptureArm arm, CaptureSettings settings)
    : transport_(transport), arm_(std::move(arm)), settings_(settings) {
  const std::size_t joints = arm_.joint_names.size();
  if (arm_.lower_rad.size() != joints || arm_.upper_rad.size() != joints || joints == 0)
    throw CaptureError("the arm's joints and limits do not match", kBadInput);
  std::vector<std::uint8_t> ids;
  for (const CaptureServo& s : arm_.servos) {
    if (s.joint != kCalibrationGripper && (s.joint < 0 || static_cast<std::size_t>(s.joint) >= joints))
      throw CaptureError("servo ID " + std::to_string(s.id) + " names joint " + std::to_string(s.joint + 1) +
                             " of a " + std::to_string(joints) + "-joint chain",
                         kBadInput);
    if (std::find(ids.begin(), ids.end(), s.id) != ids.end())
      throw CaptureError("servo ID " + std::to_string(s.id) + " is given twice", kBadInput);
    ids.push_back(s.id);
  }
  if (!(settings_.speed_rad_s > 0.0) || !(settings_.approach_speed_rad_s > 0.0) ||
      !(settings_.window_s > 0.0) || !(settings_.read_period_s > 0.0) ||
      !(settings_.command_period_s > 0.0) || !(settings_.delta_rad >= 0.0))
    throw CaptureError("speeds, window and periods must be > 0, delta >= 0", kBadInput);
  bus_ = std::make_unique<Bus>(transport_, ids, settings_.reply_timeout_ns);
}

GravityCapture::~GravityCapture() = default;

static std::string servo_name(const CaptureArm& arm, const CaptureServo& s) {
  return "servo ID " + std::to_string(s.id) + " (" +
         (s.joint == kCalibrationGripper ? std::string("gripper")
                                         : arm.joint_names[static_cast<std::size_t>(s.joint)]) +
         ")";
}

GravityCapture::Reading GravityCapture::read_once(const char* during) {
  Reading r;
  for (int attempt = 0; attempt < kReadAttempts; ++attempt)
    if (bus_->read(r.feedback)) break;
  for (std::size_t i = 0; i < arm_.servos.size(); ++i)
    if (!r.feedback.servos[i].valid)
      throw CaptureError(servo_name(arm_, arm_.servos[i]) + " did not answer " +
                             std::to_string(kReadAttempts) + " reads in a row while " + during +
                             " (power, wiring, baud rate: `airec dxl scan --baud all`)",
                         kRuntimeFailure);
  if (r.feedback.alert_mask != 0) {
    for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
      if (!(r.feedback.alert_mask & (1u << i))) continue;
      const std::vector<std::int64_t> status =
          bus_->sync_read(dxl::xm::kHardwareErrorStatus, {arm_.servos[i].id});
      char bits[8];
      std::snprintf(bits, sizeof bits, "0x%02x", status[0] < 0 ? 0u : static_cast<unsigned>(status[0]));
      throw CaptureError(servo_name(arm_, arm_.servos[i]) + " reports a hardware error while " + during +
                             ": Hardware Error Status " + bits + " (" +
                             hardware_error_text(static_cast<std::uint8_t>(status[0] < 0 ? 0 : status[0])) +
                             "); it has switched its torque off. Find the cause, then power-cycle it",
                         kRuntimeFailure);
    }
  }
  return r;
}

void GravityCapture::bring_up() {
  specs_.assign(arm_.servos.size(), nullptr);
  for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
    dxl::ServoSetup s;
    s.id = arm_.servos[i].id;
    s.mode = dxl::xm::OperatingMode::kExtendedPosition;
    s.bus_watchdog_20ms = 0;  // off: the servos hold their goal if the host stops (a leader would fall)
    s.torque_on = false;
    const dxl::SetupResult r = bus_->configure(s);
    if (!r.ok)
      throw CaptureError(
          servo_name(arm_, arm_.servos[i]) + " failed at " + dxl::to_string(r.failed_step) +
              (r.no_reply ? " (no reply: power, wiring, baud rate, ID? `airec dxl scan --baud all`)"
                          : " (error reply)"),
          kRuntimeFailure);
    specs_[i] = core::find_actuator_spec(r.model_number);
    if (specs_[i] == nullptr)
      throw CaptureError(servo_name(arm_, arm_.servos[i]) + " is Model Number " +
                             std::to_string(r.model_number) +
                             ", which the core has no torque constant for (core/actuator.hpp)",
                         kBadInput);
  }
  const Reading r = read_once("bringing the servos up");
  const std::size_t joints = arm_.joint_names.size();
  commanded_.assign(joints, 0.0);
  std::vector<int> seen(joints, 0);
  held_ticks_.assign(arm_.servos.size(), 0);
  for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
    CaptureServo& s = arm_.servos[i];
    const std::int32_t ticks = r.feedback.servos[i].position_ticks;
    held_ticks_[i] = ticks;
    if (s.joint == kCalibrationGripper) continue;
    const auto j = static_cast<std::size_t>(s.joint);
    // Multi-turn servos come back from a power cycle within one turn: the calibration's turn is found again
    // around the middle of the joint's range, as the bridge does.
    s.map = core::resolve_turn(s.map, ticks, 0.5 * (arm_.lower_rad[j] + arm_.upper_rad[j]));
    const double q = core::ticks_to_rad<double>(s.map, ticks);
    char text[160];
    if (q < arm_.lower_rad[j] - kLimitReadingTolerance_rad ||
        q > arm_.upper_rad[j] + kLimitReadingTolerance_rad) {
      std::snprintf(text, sizeof text, " reads %+.3f rad, outside the URDF's limits [%+.3f, %+.3f]", q,
                    arm_.lower_rad[j], arm_.upper_rad[j]);
      throw CaptureError(
          servo_name(arm_, s) + text +
              ": a joint calibration (--joints) that does not fit this arm, or the arm is past its "
              "range (move it inside by hand; torque is off)",
          kBadInput);
    }
    if (seen[j] > 0 && std::fabs(q - commanded_[j]) > kTandemAgreement_rad) {
      std::snprintf(text, sizeof text, " reads %+.3f rad, its joint's other servo %+.3f", q, commanded_[j]);
      throw CaptureError(servo_name(arm_, s) + text + ": the joint calibration does not fit", kBadInput);
    }
    if (seen[j]++ == 0) commanded_[j] = std::clamp(q, arm_.lower_rad[j], arm_.upper_rad[j]);
  }
  // Goal := Present, then torque on: switching on moves nothing.
  for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
    const std::uint8_t id = arm_.servos[i].id;
    if (!bus_->write_one(id, dxl::xm::kGoalPosition, static_cast<std::uint32_t>(held_ticks_[i])) ||
        !bus_->write_one(id, dxl::xm::kTorqueEnable, 1))
      throw CaptureError(servo_name(arm_, arm_.servos[i]) + " refused torque-on", kRuntimeFailure);
  }
  brought_up_ = true;
}

std::vector<double> GravityCapture::clamped(std::vector<double> q_rad) const {
  for (std::size_t j = 0; j < q_rad.size(); ++j)
    q_rad[j] = std::clamp(q_rad[j], arm_.lower_rad[j], arm_.upper_rad[j]);
  return q_rad;
}

void GravityCapture::write_goals(const std::vector<double>& q_rad) {
  std::vector<std::int32_t> ticks(arm_.servos.size());
  for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
    const CaptureServo& s = arm_.servos[i];
    if (s.joint == kCalibrationGripper) {
      ticks[i] = held_ticks_[i];
      continue;
    }
    const auto j = static_cast<std::size_t>(s.joint);
    // The last guard: no goal leaves the URDF's limits, whatever asked for it.
    if (!(q_rad[j] >= arm_.lower_rad[j] && q_rad[j] <= arm_.upper_rad[j]))
      throw CaptureError("refused a goal outside joint " + arm_.joint_names[j] + "'s limits", kBadInput);
    ticks[i] = core::rad_to_ticks(s.map, q_rad[j]);
  }
  if (!bus_->write_goal_positions(ticks))
    throw CaptureError("the Goal Position write could not be sent", kRuntimeFailure);
}

void GravityCapture::move_to(const std::vector<double>& q_rad, const std::atomic<bool>* stop) {
  move_at(q_rad, settings_.speed_rad_s, stop);
}

void GravityCapture::move_at(const std::vector<double>& q_rad, double speed_rad_s,
                             const std::atomic<bool>* stop) {
  if (q_rad.size() != commanded_.size()) throw CaptureError("a pose has one angle per joint", kBadInput);
  const std::vector<double> target = clamped(q_rad);
  const std::vector<double> start = commanded_;
  double largest = 0.0;
  for (std::size_t j = 0; j < target.size(); ++j)
    largest = std::max(largest, std::fabs(target[j] - start[j]));
  if (largest < 1e-9) return;
  // (1 - cos(pi t / T)) / 2: zero speed at both ends, peak (pi / 2) * largest / T = speed_rad_s.
  const double duration_s = 0.5 * std::numbers::pi * largest / speed_rad_s;
  const auto steps = static_cast<int>(std::ceil(duration_s / settings_.command_period_s));
  const std::uint64_t t0 = transport_.now_ns();
  for (int k = 1; k <= steps; ++k) {
    if (stop != nullptr && stop->load()) return;  // holds at the last goal written
    const double s = 0.5 * (1.0 - std::cos(std::numbers::pi * k / steps));
    std::vector<double> q(target.size());
    for (std::size_t j = 0; j < q.size(); ++j) q[j] = start[j] + s * (target[j] - start[j]);
    write_goals(q);
    commanded_ = q;
    if (k % 10 == 0) read_once("moving");
    const std::uint64_t next = t0 + ns_of(k * settings_.command_period_s);
    const std::uint64_t now = transport_.now_ns();
    if (next > now) transport_.sleep_ns(next - now);
  }
  commanded_ = target;
}

void GravityCapture::settle(const std::atomic<bool>* stop) {
  const auto window =
      static_cast<std::size_t>(std::max(2.0, std::ceil(settings_.settle_window_s / settings_.read_period_s)));
  std::deque<Reading> recent;
  const std::uint64_t t0 = transport_.now_ns();
  while (stop == nullptr || !stop->load()) {
    recent.push_back(read_once("settling"));
    if (recent.size() > window) recent.pop_front();
    std::string moving;
    for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
      if (arm_.servos[i].joint == kCalibrationGripper) continue;
      std::int32_t lo = INT32_MAX, hi = INT32_MIN, fastest = 0;
      for (const Reading& r : recent) {
        lo = std::min(lo, r.feedback.servos[i].position_ticks);
        hi = std::max(hi, r.feedback.servos[i].position_ticks);
        fastest = std::max(fastest, std::abs(r.feedback.servos[i].velocity_lsb));
      }
      if (hi - lo > settings_.settle_spread_ticks || fastest > settings_.settle_velocity_lsb)
        moving += (moving.empty() ? "" : ", ") + servo_name(arm_, arm_.servos[i]) + " (" +
                  std::to_string(hi - lo) + " ticks, " + std::to_string(fastest) + " x 0.229 rpm)";
    }
    if (recent.size() == window && moving.empty()) return;
    if (transport_.now_ns() - t0 > ns_of(settings_.settle_timeout_s)) {
      char limit[32];
      std::snprintf(limit, sizeof limit, "%g", settings_.settle_timeout_s);
      throw CaptureError("not still within " + std::string(limit) + " s: " + moving +
                             " (a joint oscillating or pushed: check the arm is free to move)",
                         kRuntimeFailure);
    }
    transport_.sleep_ns(ns_of(settings_.read_period_s));
  }
}

GravitySample GravityCapture::measure() {
  const auto count =
      static_cast<int>(std::max(1.0, std::round(settings_.window_s / settings_.read_period_s)));
  std::vector<double> current_sum(arm_.servos.size(), 0.0), ticks_sum(arm_.servos.size(), 0.0);
  for (int n = 0; n < count; ++n) {
    if (n > 0) transport_.sleep_ns(ns_of(settings_.read_period_s));
    const Reading r = read_once("measuring");
    for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
      current_sum[i] += r.feedback.servos[i].current_lsb;
      ticks_sum[i] += r.feedback.servos[i].position_ticks;
    }
  }
  const std::size_t joints = arm_.joint_names.size();
  GravitySample sample;
  sample.q_rad.assign(joints, 0.0);
  sample.tau_Nm.assign(joints, 0.0);
  sample.temperature_degC.assign(joints, -1e9);
  std::vector<int> servos_of(joints, 0);
  std::vector<std::uint8_t> measured_ids;
  for (const CaptureServo& s : arm_.servos)
    if (s.joint != kCalibrationGripper) measured_ids.push_back(s.id);
  const std::vector<std::int64_t> temperature = bus_->sync_read(dxl::xm::kPresentTemperature, measured_ids);
  std::size_t m = 0;
  for (std::size_t i = 0; i < arm_.servos.size(); ++i) {
    const CaptureServo& s = arm_.servos[i];
    if (s.joint == kCalibrationGripper) continue;
    if (temperature[m] < 0)
      throw CaptureError(servo_name(arm_, s) + " did not answer the Present Temperature read",
                         kRuntimeFailure);
    const auto j = static_cast<std::size_t>(s.joint);
    const double mean_ticks = ticks_sum[i] / count;
    // The mean position through the servo's map (ticks_to_rad's formula on a fractional tick count).
    sample.q_rad[j] +=
        s.map.direction * (mean_ticks - s.map.zero_ticks) * 2.0 * std::numbers::pi / s.map.ticks_per_rev;
    const double current_A = current_sum[i] / count * static_cast<double>(specs_[i]->current_lsb_mA) / 1000.0;
    sample.tau_Nm[j] +=
        s.map.direction * current_A * static_cast<double>(specs_[i]->torque_constant_Nm_per_A);
    sample.temperature_degC[j] = std::max(sample.temperature_degC[j], static_cast<double>(temperature[m]));
    ++servos_of[j];
    ++m;
  }
  for (std::size_t j = 0; j < joints; ++j) sample.q_rad[j] /= servos_of[j];
  return sample;
}

CaptureOutcome GravityCapture::run(const std::vector<std::vector<double>>& poses,
                                   const std::set<std::pair<int, int>>& done,
                                   const std::function<void(const GravitySample&)>& on_row,
                                   const std::function<void(const CaptureProgress&)>& on_progress,
                                   const std::atomic<bool>* stop) {
  CaptureOutcome outcome;
  CaptureProgress progress;
  progress.rows_total = static_cast<int>(2 * poses.size());
  for (const auto& [pose, direction] : done)
    if (pose >= 0 && static_cast<std::size_t>(pose) < poses.size()) ++progress.rows_done;
  auto stopped = [&] { return stop != nullptr && stop->load(); };
  for (std::size_t p = 0; p < poses.size(); ++p) {
    for (const int direction : {1, -1}) {
      if (done.count({static_cast<int>(p), direction}) != 0) continue;
      if (stopped() || (settings_.max_rows >= 0 && outcome.rows_measured >= settings_.max_rows)) {
        outcome.stopped = true;
        return outcome;
      }
      const std::vector<double>& q = poses[p];
      std::vector<double> via(q.size());
      for (std::size_t j = 0; j < q.size(); ++j) via[j] = q[j] - direction * settings_.delta_rad;
      move_to(via, stop);
      if (!stopped()) move_at(q, std::min(settings_.speed_rad_s, settings_.approach_speed_rad_s), stop);
      if (!stopped()) settle(stop);
      if (stopped()) {  // the row under way is dropped; a resumed run measures it again
        outcome.stopped = true;
        return outcome;
      }
      GravitySample sample = measure();
      sample.pose = static_cast<int>(p);
      sample.direction = direction;
      on_row(sample);
      ++outcome.rows_measured;
      ++progress.rows_done;
      ++progress.rows_this_run;
      if (on_progress) on_progress(progress);
    }
  }
  return outcome;
}

void GravityCapture::torque_off() {
  for (const CaptureServo& s : arm_.servos)
    if (!bus_->write_one(s.id, dxl::xm::kTorqueEnable, 0))
      throw CaptureError(servo_name(arm_, s) + " did not confirm torque off", kRuntimeFailure);
}

}  // namespace airec::host
