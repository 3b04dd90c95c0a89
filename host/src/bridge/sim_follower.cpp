#include "bridge/sim_follower.hpp"

#include <algorithm>
#include <cmath>

namespace airec::host::bridge {

SimFollowerConfig sim_follower_config_for(const BridgeConfig& c) {
  SimFollowerConfig s;
  s.state_period_ns = static_cast<std::uint64_t>(c.period_s * 1e9);
  for (std::size_t k = 0; k < 2; ++k) {
    s.arm_enabled[k] = c.arms[k].enabled;
    s.channel_count[k] = c.arms[k].mapping.joint_count + 1;
    for (int j = 0; j < s.channel_count[k]; ++j) {
      const auto& l = c.arms[k].safety.joints[static_cast<std::size_t>(j)];
      s.start_pose_rad[k][static_cast<std::size_t>(j)] = 0.5 * (l.lower_rad + l.upper_rad);
    }
  }
  return s;
}

SimFollowerChannel::SimFollowerChannel(const SimFollowerConfig& config, std::function<std::uint64_t()> now_ns,
                                       std::string name)
    : config_(config), now_ns_(std::move(now_ns)), name_(std::move(name)) {
  const std::uint64_t now = now_ns_();
  for (std::size_t i = 0; i < 2; ++i) {
    arms_[i].pose_rad = config.start_pose_rad[i];
    arms_[i].target_rad = config.start_pose_rad[i];
    arms_[i].next_state_ns = now;
    arms_[i].last_update_ns = now;
  }
}

void SimFollowerChannel::integrate(ArmSim& a, int channels, std::uint64_t now_ns) const {
  const double dt = static_cast<double>(now_ns - a.last_update_ns) * 1e-9;
  a.last_update_ns = now_ns;
  const double max_step = config_.servo_speed_rad_s * dt;
  for (int j = 0; j < channels; ++j) {
    const auto k = static_cast<std::size_t>(j);
    a.pose_rad[k] += std::clamp(a.target_rad[k] - a.pose_rad[k], -max_step, max_step);
  }
}

bool SimFollowerChannel::send(const hal::CanFrame& frame) {
  ++counters_.tx_frames;
  const std::uint64_t now = now_ns_();
  link::Estop estop;
  if (link::decode(frame, estop) == link::LinkStatus::kOk) {
    frozen_ = estop.latch;
    for (std::size_t i = 0; i < 2; ++i)
      if (frozen_ && config_.arm_enabled[i]) {
        integrate(arms_[i], config_.channel_count[i], now);
        arms_[i].target_rad = arms_[i].pose_rad;
      }
    return true;
  }
  for (std::size_t i = 0; i < 2; ++i) {
    link::FollowerCommand c;
    if (!config_.arm_enabled[i] || link::decode(static_cast<link::Arm>(i), frame, c) != link::LinkStatus::kOk)
      continue;
    if (c.channel_count != config_.channel_count[i]) return true;  // not a command this follower can take
    integrate(arms_[i], config_.channel_count[i], now);
    ++arms_[i].commands;
    // A follower controller moves only on commands it is meant to follow; disengaged and e-stop hold, and
    // so does a faulted one. Limp (torque off), it cannot move at all.
    if (!arms_[i].torque_on || arms_[i].fault) arms_[i].target_rad = arms_[i].pose_rad;
    if (!frozen_ && arms_[i].torque_on && !arms_[i].fault &&
        (c.state == link::FollowerCommandState::kEngaging ||
         c.state == link::FollowerCommandState::kEngaged ||
         c.state == link::FollowerCommandState::kStaleHold))
      for (int j = 0; j < c.channel_count; ++j)
        arms_[i].target_rad[static_cast<std::size_t>(j)] = c.target_rad[static_cast<std::size_t>(j)];
  }
  return true;
}

bool SimFollowerChannel::receive(ReceivedCanFrame& out) {
  const std::uint64_t now = now_ns_();
  for (int n = 0; n < 2; ++n) {
    const auto i = static_cast<std::size_t>((next_arm_ + n) % 2);
    ArmSim& a = arms_[i];
    if (!config_.arm_enabled[i] || a.silent || now < a.next_state_ns) continue;
    a.next_state_ns = now + config_.state_period_ns;
    integrate(a, config_.channel_count[i], now);
    link::FollowerState s;
    s.sequence = ++a.state_sequence;
    s.torque_on = a.torque_on;
    s.fault = a.fault;
    s.channel_count = config_.channel_count[i];
    s.position_rad = a.pose_rad;
    if (link::encode(static_cast<link::Arm>(i), s, out.frame) != link::LinkStatus::kOk) continue;
    out.rx_time_ns = now;
    next_arm_ = static_cast<int>(i) + 1;
    ++counters_.rx_frames;
    return true;
  }
  return false;
}

}  // namespace airec::host::bridge
