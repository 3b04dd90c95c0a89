// What the leader arm's controller computes every tick, given the joint readings: tau_g(q), the SHC command,
// and each servo's Goal Current. The firmware's loop and the simulator call exactly this.
#pragma once

#include <cstdint>

#include "airec/core/actuator.hpp"
#include "airec/core/gravity_model.hpp"
#include "airec/core/neutral_posture.hpp"
#include "airec/core/soft_homing.hpp"

namespace airec::core {

template <typename Scalar>
struct LeaderCoreConfig {
  ShcConfig<Scalar> shc{};
  std::array<ActuatorSpec, kMaxJoints> actuators{};  // the servo at each joint
  // Identified gravity parameters (the calibration blob's). link_count 0: the model's nominal masses and
  // centres of mass. Applied before the neutral posture's tau_g and the SHC ramps are computed from them.
  GravityParameters<Scalar> gravity_parameters{};
};

template <typename Scalar>
struct LeaderCommand {
  JointVec<Scalar> gravity_Nm = JointVec<Scalar>::Zero();  // tau_g(q)
  ShcOutput<Scalar> shc{};
  std::array<std::int16_t, kMaxJoints> goal_current_lsb{};
};

// Defaults from the paper: L_i = 5 % of each actuator's stall torque, symmetric band, no feed-forward.
template <typename Scalar>
ShcConfig<Scalar> default_shc_config(int joint_count, const std::array<ActuatorSpec, kMaxJoints>& actuators,
                                     const JointVec<Scalar>& neutral_rad) {
  ShcConfig<Scalar> c;
  c.joint_count = joint_count;
  c.neutral_rad = neutral_rad;
  for (int i = 0; i < joint_count && i < kMaxJoints; ++i) {
    auto& j = c.joints[static_cast<std::size_t>(i)];
    j.limit_Nm = static_cast<Scalar>(kDefaultShcLimitFraction *
                                     actuators[static_cast<std::size_t>(i)].stall_torque_Nm);
    // Saturate at ~0.1 rad from neutral: the band is reached quickly, so the restoring torque is the constant
    // L over almost the whole range (the paper's "constant and saturated" homing), with a little damping.
    j.kp_Nm_per_rad = j.limit_Nm / Scalar(0.1);
    j.kd_Nm_s_per_rad = j.limit_Nm / Scalar(5);
  }
  return c;
}

template <typename Scalar>
class LeaderCore {
 public:
  Status configure(const ArmModel<Scalar>& model, const LeaderCoreConfig<Scalar>& config) {
    Status s = gravity_.configure(model);
    if (s != Status::kOk) return s;
    if (config.gravity_parameters.link_count != 0) {
      s = gravity_.set_parameters(config.gravity_parameters);
      if (s != Status::kOk) return s;
    }
    if (config.shc.joint_count != model.joint_count) return Status::kBadJointCount;
    for (int i = 0; i < model.joint_count; ++i) {
      const ActuatorSpec& a = config.actuators[static_cast<std::size_t>(i)];
      if (!(a.torque_constant_Nm_per_A > 0.0f) || !(a.current_lsb_mA > 0.0f)) return Status::kBadParameter;
    }
    // The blob's L rule, here too: every configuration of the leader's SHC (boot, the host link's
    // LimitsUpdate, the servos' return) passes through this function.
    s = check_shc_limits(config.shc, config.actuators);
    if (s != Status::kOk) return s;
    const NeutralPostureReport<Scalar> neutral =
        check_neutral_posture(gravity_, config.shc.neutral_rad, Scalar(0), Scalar(0));
    if (neutral.status != Status::kOk) return neutral.status;
    // SoftHomingController::configure takes a configuration whole or not at all, so a refused reconfiguration
    // (same model, new SHC settings: the host link's limit and neutral updates) leaves the core as it was.
    s = shc_.configure(config.shc, neutral.gravity_torque_Nm, gravity_.torque_bound_Nm());
    if (s != Status::kOk) return s;
    neutral_ = neutral;
    actuators_ = config.actuators;
    config_ = config;
    return Status::kOk;
  }

  void step(const JointVec<Scalar>& q_rad, const JointVec<Scalar>& dq_rad_s, LeaderCommand<Scalar>& out) {
    gravity_.torques_Nm(q_rad, out.gravity_Nm);
    shc_.step(q_rad, dq_rad_s, out.gravity_Nm, out.shc);
    for (int i = 0; i < gravity_.joint_count(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      out.goal_current_lsb[k] = torque_to_goal_current_lsb(actuators_[k], out.shc.command_Nm[i]);
    }
  }

  SoftHomingController<Scalar>& shc() { return shc_; }
  // The configuration last accepted by configure() (with SHC enables as configured, not as switched since).
  const LeaderCoreConfig<Scalar>& config() const { return config_; }
  const GravityModel<Scalar>& gravity() const { return gravity_; }
  GravityModel<Scalar>& gravity() { return gravity_; }
  const NeutralPostureReport<Scalar>& neutral_report() const { return neutral_; }

 private:
  GravityModel<Scalar> gravity_{};
  SoftHomingController<Scalar> shc_{};
  std::array<ActuatorSpec, kMaxJoints> actuators_{};
  NeutralPostureReport<Scalar> neutral_{};
  LeaderCoreConfig<Scalar> config_{};
};

}  // namespace airec::core
