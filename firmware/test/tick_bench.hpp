// The whole control tick, measured: what one 1 kHz tick of the real leader does, between the markers
// bench_full_tick_begin() / bench_full_tick_end() (firmware/app/bench_markers.hpp), in the tick-bench image
// (tick_bench_main.cpp; a second LeaderApp with its Dynamixel bus does not fit the self-test image's 16 KiB
// next to its own, by 2.9 KiB):
//   - the Dynamixel codec's input side: ArmBus::read_feedback() sends the Fast Sync Read request and decodes
//     the nine servos' combined reply (real Protocol 2.0 bytes, CRC-checked as dxl::Receiver checks them;
//     kReadMode below selects the Sync Read's nine status replies instead), DxlJointBus converts them to rad
//     and rad/s;
//   - LeaderApp's validation, LeaderCore<float>::step (gravity + SHC + Goal Current; inside it the core-only
//     markers bench_tick_begin/end), the stage watchdog, LoopAccounting;
//   - the codec's output side: the Sync Write of nine Goal Currents;
//   - the host link: HostLink::after_tick() encodes LeaderState (and the 10 Hz heartbeat) to a port that
//     drops the frames, so what is counted is the link codec, not a transport (FDCAN on the STM32).
// The replies are made outside the bracket, each tick, from the in-image plant's state (the bytes a servo
// would send: position ticks, velocity, present current), and the written currents step the plant, so the
// loop is closed and the core takes the same branches as on the arm (SHC saturated while homing, then
// linear).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <span>

#include "airec/dxl/control_table.hpp"
#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/hal/can_frame.hpp"
#include "app/bench_markers.hpp"
#include "app/dxl_joint_bus.hpp"
#include "app/host_link.hpp"
#include "app/leader_app.hpp"
#include "in_image_plant.hpp"
#include "leader_arm_table.hpp"

namespace airec::firmware::test {

// A hal::ServoBus that answers every read with the replies loaded for this tick, at once (the bytes, not the
// timing, are what is measured).
class ReplayServoBus {
 public:
  static constexpr std::size_t kCapacity =
      256;  // nine 21-byte status packets with room for stuffing, or one of 134

  bool send(std::span<const std::uint8_t> tx) {
    bytes_sent_ += tx.size();
    return true;
  }
  std::size_t receive(std::span<std::uint8_t> rx, std::uint64_t /*deadline_ns*/) {
    const std::size_t n = std::min(rx.size(), size_ - read_);
    std::memcpy(rx.data(), replies_.data() + read_, n);
    read_ += n;
    return n;
  }
  std::uint32_t baud_rate() const { return 4'000'000; }

  void clear() { size_ = read_ = 0; }
  bool append(std::span<const std::uint8_t> packet) {
    if (size_ + packet.size() > kCapacity) return false;
    std::memcpy(replies_.data() + size_, packet.data(), packet.size());
    size_ += packet.size();
    return true;
  }
  std::uint64_t bytes_sent() const { return bytes_sent_; }

 private:
  std::array<std::uint8_t, kCapacity> replies_{};
  std::size_t size_ = 0;
  std::size_t read_ = 0;
  std::uint64_t bytes_sent_ = 0;
};

// A hal::CanPort that takes every frame and delivers none.
struct DiscardingCanPort {
  bool send(const hal::CanFrame&) {
    ++frames;
    return true;
  }
  bool receive(hal::ReceivedCanFrame&) { return false; }
  std::uint32_t frames = 0;
};

template <typename Clock, typename Watchdog>
class TickBench {
 public:
  using JointBus = DxlJointBus<ReplayServoBus, Clock>;
  using App = LeaderApp<Clock, Watchdog, JointBus>;
  static constexpr std::size_t kServos = 9;  // joints 1..8, then the gripper trigger
  // The leader's read (firmware/boards/*, LeaderSession): one combined reply for the nine servos.
  static constexpr dxl::ReadMode kReadMode = dxl::ReadMode::kFastSyncRead;

  TickBench(Clock& clock, Watchdog& watchdog)
      : clock_(clock), joint_bus_(bus_, clock), app_(clock, watchdog, joint_bus_), link_(port_, app_) {}

  core::Status configure(const core::ArmModel<float>& arm, const core::LeaderCoreConfig<float>& config) {
    DxlJointBusConfig jb;
    jb.joint_count = arm.joint_count;
    jb.ids = kIds;
    jb.read_mode = kReadMode;
    jb.reply_timeout_ns = 2'000'000;
    // The ninth servo is the gripper trigger, converted, validated and published as on the leader (its reply
    // says 0 rad, released).
    jb.has_trigger = true;
    jb.trigger_bounds =
        leader_trigger_bounds(AppSettings{}.reach_margin_rad, AppSettings{}.velocity_bound_factor);
    if (joint_bus_.configure(jb) != dxl::Result::kOk) return core::Status::kBadParameter;
    const core::Status s = app_.configure(arm, config);
    if (s == core::Status::kOk) app_.set_shc_enabled(true);
    return s;
  }

  // One tick: replies from the plant (outside the bracket), the tick (inside), the plant stepped (outside).
  bool tick(InImagePlant& plant) {
    if (!load_replies(plant)) return false;
    bench_full_tick_begin();
    app_.tick();
    link_.after_tick(app_.tick_finished_ns());  // as LeaderMain::control_period() does
    bench_full_tick_end();
    // The plant steps on the currents the Sync Write carried (LeaderApp wrote them to the bus above).
    return plant.write_goal_currents(app_.last_currents()) == BusStatus::kOk;
  }

  // Largest |position read over the bus - plant position| over the joints, this tick (an encoder tick at
  // most: the reply carries whole ticks).
  float read_error_rad() const {
    float worst = 0.0f;
    for (int i = 0; i < app_.joint_count(); ++i)
      worst = std::fmax(worst, std::fabs(app_.raw_readings().position_rad[i] - last_q_rad_[i]));
    return worst;
  }

  const App& app() const { return app_; }
  App& app() { return app_; }
  const JointBus& joint_bus() const { return joint_bus_; }
  std::uint32_t frames_published() const { return port_.frames; }
  const HostLinkStatistics& link_statistics() const { return link_.statistics(); }
  std::uint64_t bytes_to_servos() const { return bus_.bytes_sent(); }

 private:
  static constexpr std::array<std::uint8_t, kServos> kIds = {1, 2, 3, 4, 5, 6, 7, 8, 9};

  bool load_replies(InImagePlant& plant) {
    JointReadings r;
    if (plant.read_joints(r) != BusStatus::kOk) return false;
    constexpr float kRadPerSecondPerLsb = 0.229f * 2.0f * std::numbers::pi_v<float> / 60.0f;
    bus_.clear();
    std::array<std::array<std::uint8_t, dxl::xm::kPresentFeedbackBlock.size_bytes>, kServos> data{};
    std::array<dxl::FastReadSegment, kServos> segments{};
    for (std::size_t i = 0; i < kServos; ++i) {
      const bool joint = static_cast<int>(i) < app_.joint_count();
      const float q = joint ? r.position_rad[static_cast<int>(i)] : 0.0f;
      const float dq = joint ? r.velocity_rad_s[static_cast<int>(i)] : 0.0f;
      if (joint) last_q_rad_[static_cast<int>(i)] = q;
      const std::int32_t ticks = core::rad_to_ticks<float>(core::ServoAngleMap{}, q);
      const auto velocity = static_cast<std::int32_t>(std::lround(dq / kRadPerSecondPerLsb));
      const std::int16_t current = joint ? app_.last_currents()[i] : std::int16_t{0};
      std::uint8_t* d = data[i].data();
      dxl::store_u16_le(std::span<std::uint8_t, 2>(d, 2), static_cast<std::uint16_t>(current));
      dxl::store_u32_le(std::span<std::uint8_t, 4>(d + 2, 4), static_cast<std::uint32_t>(velocity));
      dxl::store_u32_le(std::span<std::uint8_t, 4>(d + 6, 4), static_cast<std::uint32_t>(ticks));
      segments[i] = {kIds[i], 0, data[i]};
      if constexpr (kReadMode == dxl::ReadMode::kSyncRead) {
        std::array<std::uint8_t, 64> packet{};
        const dxl::EncodeResult e = dxl::encode_status(kIds[i], 0, data[i], packet);
        if (!e.ok() || !bus_.append(std::span<const std::uint8_t>(packet.data(), e.size_bytes))) return false;
      }
    }
    if constexpr (kReadMode == dxl::ReadMode::kFastSyncRead) {
      // The combined reply the nine servos put on the line, each appending its part and running CRC.
      std::array<std::uint8_t, ReplayServoBus::kCapacity> packet{};
      const dxl::EncodeResult e = dxl::encode_fast_read_reply(segments, packet);
      if (!e.ok() || !bus_.append(std::span<const std::uint8_t>(packet.data(), e.size_bytes))) return false;
    }
    return true;
  }

  Clock& clock_;
  ReplayServoBus bus_;
  JointBus joint_bus_;
  App app_;
  DiscardingCanPort port_;
  HostLink<DiscardingCanPort, App> link_;
  core::JointVec<float> last_q_rad_ = core::JointVec<float>::Zero();
};

}  // namespace airec::firmware::test
