// A tiny deterministic leader arm and servo bus inside the firmware image (satisfies JointBus), so that the
// image can check the control loop's behaviour by itself, without a host. Not a simulator: sim_hal and MuJoCo
// are that. Each joint is an independent damped inertia,
//
//     I_i q''_i = tau_motor,i - tau_g,i(q) - b q'_i - friction_i        (explicit Euler, one step per write)
//
// with tau_motor from the written Goal Current (quantised as the servo would, 2.69 mA per LSB), tau_g from
// the core's own GravityModel with every mass made `gravity_model_error` heavier than the controller's model
// (so a test cannot pass on exact cancellation), Coulomb friction with stiction, and the joint limits as hard
// stops. I_i is the reflected rotor inertia plus the point-mass inertia of the links beyond joint i about its
// axis at q = 0; coupling between joints is ignored. Friction, damping and armature are the per-servo figures
// of docs/models.md (XM430-W350).
#pragma once

#include <cmath>
#include <cstdint>

#include "airec/core/actuator.hpp"
#include "airec/core/gravity_model.hpp"
#include "app/joint_bus.hpp"

namespace airec::firmware::test {

struct PlantSettings {
  float dt_s = 0.001f;                 // one write = one control period
  float viscous_Nm_s_per_rad = 0.05f;  // docs/models.md, XM430-W350 damping
  float coulomb_Nm = 0.08f;            // docs/models.md, XM430-W350 frictionloss
  float armature_kg_m2 = 0.0113f;      // docs/models.md, rotor inertia x gear^2
  float gravity_model_error = 0.05f;   // plant masses 5 % above the controller's model
};

class InImagePlant {
 public:
  core::Status configure(const core::ArmModel<float>& model, const core::ActuatorSpec& servo,
                         const PlantSettings& settings) {
    core::Status s = gravity_.configure(model);
    if (s != core::Status::kOk) return s;
    core::GravityParameters<float> p = gravity_.parameters();
    const float scale = 1.0f + settings.gravity_model_error;
    for (int i = 0; i < p.link_count; ++i) {
      p.links[static_cast<std::size_t>(i)].mass_kg *= scale;
      p.links[static_cast<std::size_t>(i)].first_moment_kg_m *= scale;
    }
    s = gravity_.set_parameters(p);
    if (s != core::Status::kOk) return s;
    servo_ = servo;
    settings_ = settings;
    joint_count_ = model.joint_count;
    // Inertia about each axis at q = 0: armature + sum over the links beyond of m * (distance to the axis)^2.
    core::ChainPose<float> pose;
    const core::JointVec<float> zero = core::JointVec<float>::Zero();
    core::compute_chain_pose(gravity_.model(), zero, pose);
    for (int i = 0; i < core::kMaxJoints; ++i) {
      const auto ki = static_cast<std::size_t>(i);
      float inertia = settings.armature_kg_m2;
      for (int j = i; j < joint_count_; ++j) {
        const auto kj = static_cast<std::size_t>(j);
        const core::Vec3<float> r = pose.com_world_m[kj] - pose.origin_world_m[ki];
        const float along = r.dot(pose.axis_world[ki]);
        inertia += gravity_.model().joints[kj].link_mass_kg * scale * (r.squaredNorm() - along * along);
      }
      inertia_kg_m2_[i] = inertia;
      lower_rad_[i] = i < joint_count_ ? model.joints[ki].lower_rad : 0.0f;
      upper_rad_[i] = i < joint_count_ ? model.joints[ki].upper_rad : 0.0f;
    }
    reset(core::JointVec<float>::Zero());
    return core::Status::kOk;
  }

  // Puts the arm at rest at q0 and clears holds and injected faults.
  void reset(const core::JointVec<float>& q0_rad) {
    q_rad_ = q0_rad;
    dq_rad_s_.setZero();
    motor_Nm_.setZero();
    held_ = false;
    position_fault_ = {};
    velocity_fault_ = {};
    failing_reads_ = 0;
    failing_writes_ = 0;
    steps_ = 0;
  }

  // The operator holds the arm still: writes are accepted but do not move it.
  void set_held(bool held) {
    held_ = held;
    if (held) dq_rad_s_.setZero();
  }

  // The next `ticks` reads report `value` for one joint's position (or velocity) instead of the true one.
  void inject_position(int joint, float value, std::uint32_t ticks) {
    position_fault_ = {joint, value, ticks};
  }
  void inject_velocity(int joint, float value, std::uint32_t ticks) {
    velocity_fault_ = {joint, value, ticks};
  }
  // The next `ticks` reads time out / writes fail; a failed write does not reach the servos.
  void fail_reads(std::uint32_t ticks) { failing_reads_ = ticks; }
  void fail_writes(std::uint32_t ticks) { failing_writes_ = ticks; }

  BusStatus read_joints(JointReadings& readings) {
    if (failing_reads_ > 0) {
      --failing_reads_;
      return BusStatus::kTimeout;
    }
    readings.position_rad = q_rad_;
    readings.velocity_rad_s = dq_rad_s_;
    apply(position_fault_, readings.position_rad);
    apply(velocity_fault_, readings.velocity_rad_s);
    return BusStatus::kOk;
  }

  BusStatus write_goal_currents(const GoalCurrents& currents) {
    if (failing_writes_ > 0) {
      --failing_writes_;
      return BusStatus::kTimeout;
    }
    for (int i = 0; i < joint_count_; ++i) {
      motor_Nm_[i] =
          core::goal_current_lsb_to_torque_Nm<float>(servo_, currents[static_cast<std::size_t>(i)]);
    }
    step();
    return BusStatus::kOk;
  }

  const core::JointVec<float>& position_rad() const { return q_rad_; }
  const core::JointVec<float>& velocity_rad_s() const { return dq_rad_s_; }
  const core::JointVec<float>& motor_torque_Nm() const { return motor_Nm_; }
  const core::JointVec<float>& inertia_kg_m2() const { return inertia_kg_m2_; }
  std::uint32_t steps() const { return steps_; }

 private:
  struct InjectedValue {
    int joint = -1;
    float value = 0.0f;
    std::uint32_t ticks = 0;
  };

  static void apply(InjectedValue& fault, core::JointVec<float>& values) {
    if (fault.ticks == 0 || fault.joint < 0 || fault.joint >= core::kMaxJoints) return;
    values[fault.joint] = fault.value;
    --fault.ticks;
  }

  void step() {
    ++steps_;
    if (held_) return;
    core::JointVec<float> tau_g;
    gravity_.torques_Nm(q_rad_, tau_g);
    const float dt = settings_.dt_s;
    for (int i = 0; i < joint_count_; ++i) {
      const float v = dq_rad_s_[i];
      // tau_g is what the joint must apply to hold still, so gravity itself acts with -tau_g.
      const float drive = motor_Nm_[i] - tau_g[i] - settings_.viscous_Nm_s_per_rad * v;
      float v_next = 0.0f;
      if (v == 0.0f && std::fabs(drive) <= settings_.coulomb_Nm) {
        v_next = 0.0f;  // stiction holds
      } else {
        const float direction = v != 0.0f ? (v > 0.0f ? 1.0f : -1.0f) : (drive > 0.0f ? 1.0f : -1.0f);
        v_next = v + dt * (drive - settings_.coulomb_Nm * direction) / inertia_kg_m2_[i];
        if (v != 0.0f && v_next * v < 0.0f) v_next = 0.0f;  // friction stops the joint, never reverses it
      }
      float q_next = q_rad_[i] + dt * v;
      if (q_next <= lower_rad_[i]) {
        q_next = lower_rad_[i];
        v_next = v_next < 0.0f ? 0.0f : v_next;
      } else if (q_next >= upper_rad_[i]) {
        q_next = upper_rad_[i];
        v_next = v_next > 0.0f ? 0.0f : v_next;
      }
      q_rad_[i] = q_next;
      dq_rad_s_[i] = v_next;
    }
  }

  core::GravityModel<float> gravity_{};
  core::ActuatorSpec servo_ = core::kXm430W350;
  PlantSettings settings_{};
  int joint_count_ = 0;
  core::JointVec<float> q_rad_ = core::JointVec<float>::Zero();
  core::JointVec<float> dq_rad_s_ = core::JointVec<float>::Zero();
  core::JointVec<float> motor_Nm_ = core::JointVec<float>::Zero();
  core::JointVec<float> inertia_kg_m2_ = core::JointVec<float>::Zero();
  core::JointVec<float> lower_rad_ = core::JointVec<float>::Zero();
  core::JointVec<float> upper_rad_ = core::JointVec<float>::Zero();
  bool held_ = false;
  InjectedValue position_fault_{};
  InjectedValue velocity_fault_{};
  std::uint32_t failing_reads_ = 0;
  std::uint32_t failing_writes_ = 0;
  std::uint32_t steps_ = 0;
};

static_assert(JointBus<InImagePlant>);

}  // namespace airec::firmware::test
