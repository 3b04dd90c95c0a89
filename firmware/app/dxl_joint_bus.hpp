// The leader's JointBus over real Dynamixel bytes: dxl::ArmBus (one Fast Sync Read / Sync Read of Present
// Current, Velocity and Position, one Sync Write of Goal Current per tick) on any hal::ServoBus, with the
// unit conversions (ticks -> rad through each servo's ServoAngleMap, 0.229 rpm -> rad/s). A servo without a
// usable reply this tick is passed on as NaN, which LeaderApp rejects for that joint alone; only a read in
// which no servo answered is a bus error. Servos beyond the joints (the gripper trigger) are read in the same
// transaction and kept for the host link.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>

#include "airec/core/actuator.hpp"
#include "airec/dxl/arm_bus.hpp"
#include "bench_markers.hpp"
#include "joint_bus.hpp"

namespace airec::firmware {

struct DxlJointBusConfig {
  int joint_count = 8;
  std::span<const std::uint8_t>
      ids;  // joints first (joint1..jointN), then any extra servos (gripper trigger)
  std::array<core::ServoAngleMap, dxl::kMaxArmServos> angle_maps{};  // per servo, same order as ids
  dxl::ReadMode read_mode = dxl::ReadMode::kFastSyncRead;
  std::uint32_t reply_timeout_ns = 0;  // 0: from the baud rate and return delay (dxl::ArmBusConfig)
  std::uint32_t return_delay_us = 0;
  std::uint32_t vanish_after_ticks = 5;
};

template <hal::ServoBus Bus, hal::MonotonicClock Clock>
class DxlJointBus {
 public:
  DxlJointBus(Bus& bus, Clock& clock) : arm_(bus, clock) {}

  dxl::Result configure(const DxlJointBusConfig& config) {
    if (config.joint_count < 1 || config.joint_count > core::kMaxJoints ||
        config.ids.size() < static_cast<std::size_t>(config.joint_count))
      return dxl::Result::kBadArgument;
    joint_count_ = config.joint_count;
    servo_count_ = config.ids.size();
    angle_maps_ = config.angle_maps;
    return arm_.configure({config.ids, config.read_mode, config.reply_timeout_ns, config.return_delay_us,
                           config.vanish_after_ticks});
  }

  BusStatus read_joints(JointReadings& readings) {
    bench_codec_begin();
    arm_.read_feedback(feedback_);
    constexpr float kRadPerSecondPerLsb = 0.229f * 2.0f * std::numbers::pi_v<float> / 60.0f;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    int answered = 0;
    for (int i = 0; i < joint_count_; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const dxl::ServoFeedback& s = feedback_.servos[k];
      if (!s.valid) {
        readings.position_rad[i] = nan;
        readings.velocity_rad_s[i] = nan;
        continue;
      }
      ++answered;
      readings.position_rad[i] = core::ticks_to_rad<float>(angle_maps_[k], s.position_ticks);
      readings.velocity_rad_s[i] = static_cast<float>(angle_maps_[k].direction) *
                                   static_cast<float>(s.velocity_lsb) * kRadPerSecondPerLsb;
    }
    // A hardware alert (overload, overheating) leaves the reading itself valid; it is reported through
    // last_feedback().alert_mask rather than by throwing away the whole tick.
    bench_codec_pause();
    return answered == 0 ? BusStatus::kTimeout : BusStatus::kOk;
  }

  BusStatus write_goal_currents(const GoalCurrents& currents) {
    bench_codec_resume();
    std::array<std::int16_t, dxl::kMaxArmServos> all{};
    for (std::size_t i = 0; i < static_cast<std::size_t>(joint_count_); ++i) all[i] = currents[i];
    // Extra servos (the gripper trigger) get no homing current from the joint loop.
    const bool sent = arm_.write_goal_currents(std::span<const std::int16_t>(all.data(), servo_count_));
    bench_codec_end();
    return sent ? BusStatus::kOk : BusStatus::kTimeout;
  }

  const dxl::ArmFeedback& last_feedback() const { return feedback_; }
  const dxl::ArmBus<Bus, Clock>& arm_bus() const { return arm_; }

 private:
  dxl::ArmBus<Bus, Clock> arm_;
  dxl::ArmFeedback feedback_{};
  std::array<core::ServoAngleMap, dxl::kMaxArmServos> angle_maps_{};
  int joint_count_ = 0;
  std::size_t servo_count_ = 0;
};

}  // namespace airec::firmware
