#include "airec/sim/follower.hpp"

#include <algorithm>

namespace airec::sim {

SimFollower::SimFollower(const SimFollowerConfig& config, std::uint64_t now_ns) : config_(config) {
  for (std::size_t i = 0; i < 2; ++i) {
    arms_[i].pose_rad = config.start_pose_rad[i];
    arms_[i].target_rad = config.start_pose_rad[i];
    arms_[i].next_state_ns = now_ns;
    arms_[i].last_update_ns = now_ns;
  }
}

void SimFollower::integrate(ArmSim& a, int channels, std::uint64_t now_ns) const {
  const double dt = static_cast<double>(now_ns - a.last_update_ns) * 1e-9;
  a.last_update_ns = now_ns;
  const double max_step = config_.servo_speed_rad_s * dt;
  for (int j = 0; j < channels; ++j) {
    const auto k = static_cast<std::size_t>(j);
    a.pose_rad[k] += std::clamp(a.target_rad[k] - a.pose_rad[k], -max_step, max_step);
  }
}

void SimFollower::estop(bool latch, std::uint64_t now_ns) {
  frozen_ = latch;
  for (std::size_t i = 0; i < 2; ++i)
    if (frozen_ && config_.arm_enabled[i]) {
      integrate(arms_[i], config_.channel_count[i], now_ns);
      arms_[i].target_rad = arms_[i].pose_rad;
    }
}

void SimFollower::command(link::Arm arm, const link::FollowerCommand& c, std::uint64_t now_ns) {
  const auto i = static_cast<std::size_t>(arm);
  if (i >= 2 || !config_.arm_enabled[i] || c.channel_count != config_.channel_count[i]) return;
  ArmSim& a = arms_[i];
  integrate(a, config_.channel_count[i], now_ns);
  ++a.commands;
  // A follower controller moves only on commands it is meant to follow; disengaged and e-stop hold, and so
  // does a faulted one. Limp (torque off), it cannot move at all.
  if (!a.torque_on || a.fault) a.target_rad = a.pose_rad;
  if (!frozen_ && a.torque_on && !a.fault &&
      (c.state == link::FollowerCommandState::kEngaging || c.state == link::FollowerCommandState::kEngaged ||
       c.state == link::FollowerCommandState::kStaleHold))
    for (int j = 0; j < c.channel_count; ++j)
      a.target_rad[static_cast<std::size_t>(j)] = c.target_rad[static_cast<std::size_t>(j)];
}

bool SimFollower::next_state(std::uint64_t now_ns, hal::CanFrame& state_frame) {
  for (int n = 0; n < 2; ++n) {
    const auto i = static_cast<std::size_t>((next_arm_ + n) % 2);
    ArmSim& a = arms_[i];
    if (!config_.arm_enabled[i] || a.silent || now_ns < a.next_state_ns) continue;
    a.next_state_ns = now_ns + config_.state_period_ns;
    integrate(a, config_.channel_count[i], now_ns);
    link::FollowerState s;
    s.sequence = ++a.state_sequence;
    s.torque_on = a.torque_on;
    s.fault = a.fault;
    s.channel_count = config_.channel_count[i];
    s.position_rad = a.pose_rad;
    if (link::encode(static_cast<link::Arm>(i), s, state_frame) != link::LinkStatus::kOk) continue;
    next_arm_ = static_cast<int>(i) + 1;
    return true;
  }
  return false;
}

}  // namespace airec::sim
