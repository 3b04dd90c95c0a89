#include "bridge/safety_filter.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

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

int first_channel_slower_than_engage(const SafetyConfig& c) {
  const int channels = std::clamp(c.joint_count, 0, kMaxBridgeJoints);
  for (int j = 0; j < channels; ++j)
    if (!(c.engage_speed_rad_s <= c.joints[static_cast<std::size_t>(j)].max_velocity_rad_s)) return j;
  return -1;
}

bool SafetyFilter::configure(const SafetyConfig& c) {
  if (c.joint_count < 1 || c.joint_count > kMaxBridgeJoints) return false;
  if (!(c.period_s > 0) || !std::isfinite(c.period_s) || !(c.engage_speed_rad_s > 0) ||
      !(c.engaged_tolerance_rad > 0) || !(c.engaged_tolerance_rad <= kMaxEngagedTolerance_rad) ||
      c.stale_timeout_ns == 0)
    return false;
  for (int j = 0; j < c.joint_count; ++j) {
    const auto& l = c.joints[static_cast<std::size_t>(j)];
    if (!std::isfinite(l.lower_rad) || !std::isfinite(l.upper_rad) || l.lower_rad >= l.upper_rad)
      return false;
    if (!(l.max_velocity_rad_s > 0) || !(l.max_acceleration_rad_s2 > 0) ||
        !std::isfinite(l.max_velocity_rad_s) || !std::isfinite(l.max_acceleration_rad_s2))
      return false;
  }
  if (first_channel_slower_than_engage(c) >= 0) return false;
  config_ = c;
  configured_ = true;
  state_ = BridgeState::kDisengaged;
  velocity_.fill(0.0);
  have_target_ = false;
  have_step_ = false;
  have_follower_pose_ = false;
  disengaged_hold_set_ = false;
  return true;
}

void SafetyFilter::set_follower_pose(const std::array<double, kMaxBridgeJoints>& pose) {
  for (int j = 0; j < config_.joint_count; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (std::isfinite(pose[k])) follower_pose_[k] = pose[k];
  }
  have_follower_pose_ = true;
  // Only a disengaged arm's command takes the follower's pose, and only once per disengaged period: engaged
  // or engaging the command is ours; in stale hold and e-stop it holds the last safe command (taking a
  // lagging follower's pose there would make the command jump); disengaged it stays frozen, so that a
  // follower reading it literally is never walked down by its own sag.
  if (state_ == BridgeState::kDisengaged && !disengaged_hold_set_) hold_follower_pose();
}

void SafetyFilter::hold_follower_pose() {
  if (have_follower_pose_) {
    command_ = follower_pose_;
    disengaged_hold_set_ = true;
  }
  velocity_.fill(0.0);
}

void SafetyFilter::engage() {
  if (state_ == BridgeState::kDisengaged) {
    // Bumpless: from where the follower is now (the frozen disengaged command may be older), at rest.
    if (have_follower_pose_) command_ = follower_pose_;
    velocity_.fill(0.0);
    state_ = BridgeState::kEngaging;
  } else if (state_ == BridgeState::kStaleHold) {
    state_ = BridgeState::kEngaging;
  }
}
void SafetyFilter::disengage() {
  if (state_ == BridgeState::kEstop || state_ == BridgeState::kDisengaged) return;
  state_ = BridgeState::kDisengaged;
  disengaged_hold_set_ = false;
  hold_follower_pose();
}
void SafetyFilter::estop() {
  if (state_ != BridgeState::kEstop) ++counters_.estops;
  state_ = BridgeState::kEstop;
}
bool SafetyFilter::reset_estop() {
  if (state_ != BridgeState::kEstop) return false;
  state_ = BridgeState::kDisengaged;
  disengaged_hold_set_ = false;
  hold_follower_pose();
  return true;
}

// The range a command may move in: the position limits, widened to include a command that is outside them
// (a follower that started there) so that it is walked in by the limiter, never clamped in one step, and
// never pushed further out.
static std::pair<double, double> allowed_range(const JointSafetyLimits& l, double command) {
  return {std::min(l.lower_rad, command), std::max(l.upper_rad, command)};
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
  // within the distance (the discrete form of v = sqrt(2 a d)), so neither the goal nor a position limit is
  // ever reached faster than the joint can stop. A speed v = (m + r) a dt (m whole, 0 <= r < 1) brakes as
  // v, v - a dt, ..., r a dt and covers (m(m+1)/2 + (m+1) r) a dt^2; the largest v that covers at most
  // the distance follows. (Until 2026-12 this was v = n a dt with n(n+1)/2 a dt^2 = d for a fractional n,
  // which covers more than d: arriving at a limit the last tick then braked up to 12 % harder than the
  // acceleration limit; found by the property test once it engaged and disengaged mid-run.)
  const double unit = a * dt;
  const double ticks_of_distance = std::fabs(distance) / (unit * dt);
  const double whole = std::max(0.0, std::floor(std::sqrt(0.25 + 2.0 * ticks_of_distance) - 0.5));
  const double fraction =
      std::clamp((ticks_of_distance - 0.5 * whole * (whole + 1.0)) / (whole + 1.0), 0.0, 1.0);
  const double v_stop = unit * (whole + fraction);
  double v_wanted = std::copysign(std::min(max_speed, v_stop), distance);
  if (std::fabs(distance) < unit * dt) v_wanted = distance / dt;
  double v = std::clamp(v_wanted, velocity_[k] - a * dt, velocity_[k] + a * dt);
  v = std::clamp(v, -l.max_velocity_rad_s, l.max_velocity_rad_s);
  const auto [lo, hi] = allowed_range(l, command_[k]);
  double next = std::clamp(command_[k] + v * dt, lo, hi);
  velocity_[k] = (next - command_[k]) / dt;
  command_[k] = next;
  return next;
}

const SafetyCommand& SafetyFilter::step(std::uint64_t now_ns,
                                        const std::optional<std::array<double, kMaxBridgeJoints>>& target) {
  // The filter assumes a config it accepted (and, in the bridge, one validate(BridgeConfig) passed): it has
  // no refusal of its own at run time.
  assert(configured_ && "SafetyFilter::step before configure() accepted a config");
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
    } else if (dt > 0.0 && state_ != BridgeState::kDisengaged) {
      // Hold: come to rest at the acceleration limit rather than freezing a moving command. (Disengaged
      // the command is the follower's frozen pose and already at rest.)
      const auto& l = config_.joints[k];
      const double dv = std::min(std::fabs(velocity_[k]), l.max_acceleration_rad_s2 * dt);
      const double v = velocity_[k] - std::copysign(dv, velocity_[k]);
      const auto [lo, hi] = allowed_range(l, command_[k]);
      const double next = std::clamp(command_[k] + v * dt, lo, hi);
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
