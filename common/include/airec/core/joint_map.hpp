// Leader -> follower joint mapping, per joint:  q_f = s * wrap(q_l - o_l) * k + o_f, then the follower's
// limits.
//
// wrap() folds the leader's reading into (-pi, pi] around its offset, so a multi-turn reading (a servo in
// extended position mode that came back from a power cycle one turn off) maps to the same follower angle.
// Choose o_l so that the leader joint's physical range stays within +-pi of it (true for any joint whose
// range is under one turn); a joint that truly turns further sets wrap = false. A follower joint may be
// driven by several actuators (the tandem shoulder): each actuator has its own joint, sign and offset. The
// gripper maps the leader's range linearly onto the follower's, clamped.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>

#include "airec/core/types.hpp"

namespace airec::core {

template <typename Scalar>
Scalar wrap_to_pi(Scalar angle_rad) {
  constexpr Scalar two_pi = Scalar(2) * std::numbers::pi_v<Scalar>;
  if (angle_rad > -std::numbers::pi_v<Scalar> && angle_rad <= std::numbers::pi_v<Scalar>) return angle_rad;
  Scalar a = std::fmod(angle_rad, two_pi);  // (-2pi, 2pi); only for readings a turn or more away
  if (a > std::numbers::pi_v<Scalar>) a -= two_pi;
  if (a <= -std::numbers::pi_v<Scalar>) a += two_pi;
  return a;
}

template <typename Scalar>
struct JointMapEntry {
  Scalar sign = Scalar(1);   // +1 or -1
  Scalar scale = Scalar(1);  // k
  Scalar leader_offset_rad = Scalar(0);
  Scalar follower_offset_rad = Scalar(0);
  Scalar follower_lower_rad = -std::numbers::pi_v<Scalar>;
  Scalar follower_upper_rad = std::numbers::pi_v<Scalar>;
  bool wrap = true;
};

// Actuator a of the follower drives joint `joint` (or the gripper if joint == kGripperJoint):
// actuator_angle = sign * joint_angle + offset.
inline constexpr int kGripperJoint = -1;
template <typename Scalar>
struct ActuatorMapEntry {
  int joint = 0;
  Scalar sign = Scalar(1);
  Scalar offset_rad = Scalar(0);
};

template <typename Scalar>
struct GripperMap {
  Scalar leader_closed = Scalar(0);  // leader reading at fully closed / open (rad of the trigger)
  Scalar leader_open = Scalar(1);
  Scalar follower_closed = Scalar(0);  // follower command at closed / open (m or rad, as the gripper takes)
  Scalar follower_open = Scalar(1);
};

template <typename Scalar>
struct JointMapConfig {
  int joint_count = 0;
  std::array<JointMapEntry<Scalar>, kMaxJoints> joints{};
  GripperMap<Scalar> gripper{};
  int actuator_count = 0;
  std::array<ActuatorMapEntry<Scalar>, kMaxActuators> actuators{};
};

template <typename Scalar>
struct FollowerTargets {
  JointVec<Scalar> joint_rad = JointVec<Scalar>::Zero();
  Scalar gripper = Scalar(0);
  std::array<Scalar, kMaxActuators> actuator_rad{};
  std::uint16_t clipped_mask = 0;  // bit i: joint i was clamped to its follower limit; bit 15: the gripper
  // bit i: the leader's reading was not finite. That joint's target is then meaningless: callers must hold
  // their last safe command instead of using it (the bridge rejects such frames before mapping).
  std::uint16_t invalid_mask = 0;
};

template <typename Scalar>
class JointMap {
 public:
  Status configure(const JointMapConfig<Scalar>& config) {
    if (config.joint_count < 1 || config.joint_count > kMaxJoints) return Status::kBadJointCount;
    if (config.actuator_count < 0 || config.actuator_count > kMaxActuators) return Status::kBadParameter;
    for (int i = 0; i < config.joint_count; ++i) {
      const auto& e = config.joints[static_cast<std::size_t>(i)];
      if (!(e.sign == Scalar(1) || e.sign == Scalar(-1))) return Status::kBadParameter;
      if (!std::isfinite(e.scale) || !(e.scale > Scalar(0))) return Status::kBadParameter;
      if (!std::isfinite(e.leader_offset_rad) || !std::isfinite(e.follower_offset_rad))
        return Status::kNotFinite;
      if (!std::isfinite(e.follower_lower_rad) || !std::isfinite(e.follower_upper_rad) ||
          e.follower_lower_rad > e.follower_upper_rad)
        return Status::kBadLimits;
    }
    for (int a = 0; a < config.actuator_count; ++a) {
      const auto& e = config.actuators[static_cast<std::size_t>(a)];
      if (e.joint != kGripperJoint && (e.joint < 0 || e.joint >= config.joint_count))
        return Status::kBadParameter;
      if (!(e.sign == Scalar(1) || e.sign == Scalar(-1)) || !std::isfinite(e.offset_rad))
        return Status::kBadParameter;
    }
    const auto& g = config.gripper;
    if (!std::isfinite(g.leader_closed) || !std::isfinite(g.leader_open) ||
        !std::isfinite(g.follower_closed) || !std::isfinite(g.follower_open) ||
        g.leader_closed == g.leader_open)
      return Status::kBadParameter;
    config_ = config;
    return Status::kOk;
  }

  const JointMapConfig<Scalar>& config() const { return config_; }

  void map(const JointVec<Scalar>& leader_rad, Scalar leader_gripper, FollowerTargets<Scalar>& out) const {
    out.clipped_mask = 0;
    out.invalid_mask = 0;
    out.joint_rad.setZero();
    for (int i = 0; i < config_.joint_count; ++i) {
      const auto& e = config_.joints[static_cast<std::size_t>(i)];
      Scalar delta = leader_rad[i] - e.leader_offset_rad;
      if (!std::isfinite(delta)) {
        out.invalid_mask = static_cast<std::uint16_t>(out.invalid_mask | (1u << i));
        delta = Scalar(0);
      } else if (e.wrap) {
        delta = wrap_to_pi(delta);
      }
      const Scalar q = e.sign * delta * e.scale + e.follower_offset_rad;
      const Scalar clamped = std::clamp(q, e.follower_lower_rad, e.follower_upper_rad);
      if (clamped != q) out.clipped_mask = static_cast<std::uint16_t>(out.clipped_mask | (1u << i));
      out.joint_rad[i] = clamped;
    }
    out.gripper = map_gripper(leader_gripper, out);
    actuator_targets(std::span<const Scalar>(out.joint_rad.data(), kMaxJoints), out.gripper,
                     out.actuator_rad);
  }

  // The actuators' angles for follower joint angles joint_rad (index: joint, at least joint_count of them)
  // and the gripper's command: actuator a = sign_a * (its joint's angle, or the gripper's) + offset_a. What
  // map() gives in actuator_rad, for joint targets that changed after the map (the bridge's safety stage).
  void actuator_targets(std::span<const Scalar> joint_rad, Scalar gripper,
                        std::array<Scalar, kMaxActuators>& actuator_rad) const {
    for (int a = 0; a < config_.actuator_count; ++a) {
      const auto& e = config_.actuators[static_cast<std::size_t>(a)];
      const Scalar joint = e.joint == kGripperJoint ? gripper : joint_rad[static_cast<std::size_t>(e.joint)];
      actuator_rad[static_cast<std::size_t>(a)] = e.sign * joint + e.offset_rad;
    }
  }

 private:
  Scalar map_gripper(Scalar leader, FollowerTargets<Scalar>& out) const {
    const auto& g = config_.gripper;
    if (!std::isfinite(leader)) {
      out.invalid_mask = static_cast<std::uint16_t>(out.invalid_mask | (1u << 15));
      return g.follower_closed;  // an unknown trigger reading never opens the gripper
    }
    Scalar t = (leader - g.leader_closed) / (g.leader_open - g.leader_closed);
    if (t < Scalar(0) || t > Scalar(1))
      out.clipped_mask = static_cast<std::uint16_t>(out.clipped_mask | (1u << 15));
    t = std::clamp(t, Scalar(0), Scalar(1));
    return g.follower_closed + t * (g.follower_open - g.follower_closed);
  }

  JointMapConfig<Scalar> config_{};
};

}  // namespace airec::core
