#include "bridge/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace airec::host::bridge {

const char* to_string(BridgeState s) {
  switch (s) {
    case BridgeState::kDisengaged:
      return "disengaged";
    case BridgeState::kEngaging:
      return "engaging";
    case BridgeState::kEngaged:
      return "engaged";
    case BridgeState::kStaleHold:
      return "stale hold";
    case BridgeState::kEstop:
      return "e-stop";
  }
  return "unknown";
}

bool SafetyFilter::configure(const SafetyConfig& c) {
  if (c.joint_count < 1 || c.joint_count > kMaxBridgeJoints) return false;
  if (!(c.period_s > 0) || !std::isfinite(c.period_s) || !(c.engage_speed_rad_s > 0) ||
      !(c.engaged_tolerance_rad > 0) || c.stale_timeout_ns == 0)
    return false;
  for (int j = 0; j < c.joint_count; ++j) {
    const auto& l = c.joints[static_cast<std::size_t>(j)];
    if (!std::isfinite(l.lower_rad) || !std::isfinite(l.upper_rad) || l.lower_rad >= l.upper_rad)
      return false;
    if (!(l.max_velocity_rad_s > 0) || !(l.max_acceleration_rad_s2 > 0) ||
        !std::isfinite(l.max_velocity_rad_s) || !std::isfinite(l.max_acceleration_rad_s2))
      return false;
    if (c.engage_speed_rad_s > l.max_velocity_rad_s) return false;
  }
  config_ = c;
  state_ = BridgeState::kDisengaged;
  velocity_.fill(0.0);
  have_target_ = false;
  have_step_ = false;
  return true;
}

void SafetyFilter::set_follower_pose(const std::array<double, kMaxBridgeJoints>& pose) {
  // Only a disengaged arm's command follows the follower (so an engage starts from where it is). Engaged or
  // engaging the command is ours; in stale hold and e-stop it holds the last safe command: taking a lagging
  // follower's pose there would make the command jump.
  if (state_ != BridgeState::kDisengaged) return;
  for (int j = 0; j < config_.joint_count; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const auto& l = config_.joints[k];
    command_[k] = std::isfinite(pose[k]) ? std::clamp(pose[k], l.lower_rad, l.upper_rad) : command_[k];
    velocity_[k] = 0.0;
  }
}

void SafetyFilter::engage() {
  if (state_ == BridgeState::kDisengaged || state_ == BridgeState::kStaleHold)
    state_ = BridgeState::kEngaging;
}
void SafetyFilter::disengage() {
  if (state_ != BridgeState::kEstop) state_ = BridgeState::kDisengaged;
}
void SafetyFilter::estop() {
  if (state_ != BridgeState::kEstop) ++counters_.estops;
  state_ = BridgeState::kEstop;
}
bool SafetyFilter::reset_estop() {
  if (state_ != BridgeState::kEstop) return false;
  state_ = BridgeState::kDisengaged;
  return true;
}

// One tick of motion toward goal: speed capped at max_speed, acceleration at the joint's limit, and the speed
// also capped so that the joint can still stop at the goal (and at the position limits) within its
// acceleration: v <= sqrt(2 a d). The result stays within the position limits.
double SafetyFilter::limited_step(int j, double goal, double max_speed, double dt) {
  const auto k = static_cast<std::size_t>(j);
  const auto& l = config_.joints[k];
  const double a = l.max_acceleration_rad_s2;
  goal = std::clamp(goal, l.lower_rad, l.upper_rad);
  const double distance = goal - command_[k];
  // Braking-aware speed toward the goal: the fastest speed from which slowing by a*dt per tick still stops
  // within the distance (the discrete form of v = sqrt(2 a d): n(n+1)/2 * a dt^2 <= d for v = n a dt), so
  // neither the goal nor a position limit is ever reached faster than the joint can stop.
  const double unit = a * dt;
  const double v_stop = unit * (std::sqrt(0.25 + 2.0 * std::fabs(distance) / (unit * dt)) - 0.5);
  double v_wanted = std::copysign(std::min(max_speed, v_stop), distance);
  if (std::fabs(distance) < unit * dt) v_wanted = distance / dt;
  double v = std::clamp(v_wanted, velocity_[k] - a * dt, velocity_[k] + a * dt);
  v = std::clamp(v, -l.max_velocity_rad_s, l.max_velocity_rad_s);
  double next = std::clamp(command_[k] + v * dt, l.lower_rad, l.upper_rad);
  velocity_[k] = (next - command_[k]) / dt;
  command_[k] = next;
  return next;
}

const SafetyCommand& SafetyFilter::step(std::uint64_t now_ns,
                                        const std::optional<std::array<double, kMaxBridgeJoints>>& target) {
  const int n = config_.joint_count;
  // The time this step may move for: what passed since the last step, at most one period. Frames that come
  // early (or several at once) therefore move the command less, never faster than the limits in wall time;
  // a late one moves it one period's worth, never more. No time at all: the command stays.
  double dt = config_.period_s;
  if (have_step_)
    dt = now_ns > last_step_ns_
             ? std::min(config_.period_s, static_cast<double>(now_ns - last_step_ns_) * 1e-9)
             : 0.0;
  if (!have_step_ || now_ns > last_step_ns_) last_step_ns_ = now_ns;
  have_step_ = true;
  bool valid = target.has_value();
  for (int j = 0; valid && j < n; ++j) valid = std::isfinite((*target)[static_cast<std::size_t>(j)]);
  if (target.has_value() && !valid) ++counters_.rejected_targets;
  for (int j = 0; j < n; ++j)
    out_.raw_rad[static_cast<std::size_t>(j)] = target.has_value() ? (*target)[static_cast<std::size_t>(j)]
                                                                   : std::numeric_limits<double>::quiet_NaN();
  if (valid) {
    last_target_ = *target;
    have_target_ = true;
    last_target_ns_ = now_ns;
    if (state_ == BridgeState::kStaleHold)
      state_ = BridgeState::kEngaging;  // back, but only through the ramp
  } else if (have_target_ && (state_ == BridgeState::kEngaged || state_ == BridgeState::kEngaging) &&
             now_ns - last_target_ns_ > config_.stale_timeout_ns) {
    state_ = BridgeState::kStaleHold;
    ++counters_.stale_events;
  }

  const bool moving = (state_ == BridgeState::kEngaged || state_ == BridgeState::kEngaging) && have_target_;
  bool all_close = true;
  for (int j = 0; j < n; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (moving) {
      const double speed = state_ == BridgeState::kEngaging ? config_.engage_speed_rad_s
                                                            : config_.joints[k].max_velocity_rad_s;
      if (dt > 0.0) limited_step(j, last_target_[k], speed, dt);
      all_close =
          all_close &&
          std::fabs(command_[k] - std::clamp(last_target_[k], config_.joints[k].lower_rad,
                                             config_.joints[k].upper_rad)) <= config_.engaged_tolerance_rad;
    } else if (dt > 0.0) {
      // Hold: come to rest at the acceleration limit rather than freezing a moving command.
      const auto& l = config_.joints[k];
      const double dv = std::min(std::fabs(velocity_[k]), l.max_acceleration_rad_s2 * dt);
      const double v = velocity_[k] - std::copysign(dv, velocity_[k]);
      const double next = std::clamp(command_[k] + v * dt, l.lower_rad, l.upper_rad);
      velocity_[k] = (next - command_[k]) / dt;
      command_[k] = next;
    }
    out_.command_rad[k] = command_[k];
  }
  if (state_ == BridgeState::kEngaging && have_target_ && all_close) state_ = BridgeState::kEngaged;

  out_.clipped_mask = 0;
  for (int j = 0; j < n; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (valid && std::fabs(out_.command_rad[k] - out_.raw_rad[k]) > 1e-12) {
      out_.clipped_mask = static_cast<std::uint16_t>(out_.clipped_mask | (1u << j));
      ++counters_.clip_events[k];
    }
  }
  out_.state = state_;
  return out_;
}

}  // namespace airec::host::bridge
