// Gravity torque of the chain, tau_g(q), in the linear-in-parameters form.
//
// With p_i, z_i the origin and unit axis of joint i, o_j, R_j the origin and rotation of link j (all in the
// base frame), and per link the mass m_j and first moment h_j = m_j * c_j (c_j the centre of mass in link j's
// frame):
//
//     tau_g,i = -z_i . ( sum_{j>=i} (m_j (o_j - p_i) + R_j h_j) ) x g
//
// This is the torque a joint must apply to hold the arm still (the G(q) of M(q)q'' + C + G = tau). It is
// linear in theta = [m_1, h_1, ..., m_n, h_n], so parameters identified by the calibration tool plug straight
// in (set_parameters), and regressor() gives Y(q) with tau_g = Y(q) theta for the identification itself. One
// backward pass, O(n), no allocation; Scalar is float on the MCU and double on the host.
#pragma once

#include <cmath>

#include "airec/core/kinematics.hpp"

namespace airec::core {

inline constexpr int kGravityParametersPerLink = 4;  // m, h_x, h_y, h_z

template <typename Scalar>
struct LinkGravityParameters {
  Scalar mass_kg = Scalar(0);
  Vec3<Scalar> first_moment_kg_m = Vec3<Scalar>::Zero();  // m * c, in the link's own frame
};

template <typename Scalar>
struct GravityParameters {
  int link_count = 0;
  std::array<LinkGravityParameters<Scalar>, kMaxJoints> links{};

  static GravityParameters from_model(const ArmModel<Scalar>& model) {
    GravityParameters p;
    p.link_count = model.joint_count;
    for (int i = 0; i < model.joint_count; ++i) {
      const auto k = static_cast<std::size_t>(i);
      p.links[k].mass_kg = model.joints[k].link_mass_kg;
      p.links[k].first_moment_kg_m = model.joints[k].link_mass_kg * model.joints[k].link_com_m;
    }
    return p;
  }
};

template <typename Scalar>
using GravityRegressor = Eigen::Matrix<Scalar, kMaxJoints, kMaxJoints * kGravityParametersPerLink>;

template <typename Scalar>
class GravityModel {
 public:
  // Takes the kinematics and the nominal (model) masses. Identified parameters may replace them later.
  Status configure(const ArmModel<Scalar>& model) {
    ArmModel<Scalar> checked = model;
    const Status s = validate_and_normalise(checked);
    if (s != Status::kOk) return s;
    model_ = checked;
    parameters_ = GravityParameters<Scalar>::from_model(model_);
    sum_suffix_masses();
    return Status::kOk;
  }

  Status set_parameters(const GravityParameters<Scalar>& parameters) {
    if (parameters.link_count != model_.joint_count) return Status::kBadJointCount;
    for (int i = 0; i < parameters.link_count; ++i) {
      const auto& link = parameters.links[static_cast<std::size_t>(i)];
      if (!std::isfinite(link.mass_kg) || !link.first_moment_kg_m.allFinite()) return Status::kNotFinite;
    }
    parameters_ = parameters;
    sum_suffix_masses();
    return Status::kOk;
  }

  const ArmModel<Scalar>& model() const { return model_; }
  const GravityParameters<Scalar>& parameters() const { return parameters_; }
  int joint_count() const { return model_.joint_count; }

  // The same sums as torques_from_pose_Nm(compute_chain_pose(q)), in the same order, without the chain pose:
  // the forward pass keeps, per joint, its origin and axis and link j's term m_j o_j + R_j h_j (the rotation
  // itself is not stored and read back), and the masses' running sums are the configuration's. 2026-12-17,
  // with walk_chain's inlining: the leader's core step 2653 -> 2344 instructions on the M4 (docs/firmware.md,
  // "Instructions per tick", item 20).
  void torques_Nm(const JointVec<Scalar>& q_rad, JointVec<Scalar>& tau_Nm) const {
    std::array<Vec3<Scalar>, kMaxJoints> origin_m;
    std::array<Vec3<Scalar>, kMaxJoints> axis;
    std::array<Vec3<Scalar>, kMaxJoints> moment_kg_m;  // m_j o_j + R_j h_j, about the base origin
    walk_chain(model_, q_rad,
               [&](std::size_t k, const Vec3<Scalar>& o, const Vec3<Scalar>& z, const Mat3<Scalar>& r) {
                 const LinkGravityParameters<Scalar>& link = parameters_.links[k];
                 origin_m[k] = o;
                 axis[k] = z;
                 moment_kg_m[k] = link.mass_kg * o + r * link.first_moment_kg_m;
               });
    for (int i = model_.joint_count; i < kMaxJoints; ++i) tau_Nm[i] = Scalar(0);
    // A copy, so that it stays in registers: tau_Nm's stores might otherwise alias the model's gravity.
    const Vec3<Scalar> g = model_.gravity_m_s2;
    Vec3<Scalar> moment_sum = Vec3<Scalar>::Zero();
    for (int i = model_.joint_count - 1; i >= 0; --i) {
      const auto k = static_cast<std::size_t>(i);
      moment_sum += moment_kg_m[k];
      const Vec3<Scalar> moment_about_joint = moment_sum - suffix_mass_kg_[i] * origin_m[k];
      tau_Nm[i] = -axis[k].dot(moment_about_joint.cross(g));
    }
  }

  void torques_from_pose_Nm(const ChainPose<Scalar>& pose, JointVec<Scalar>& tau_Nm) const {
    // Every joint of the arm is written below; only those beyond it are zeroed (no memset call on the M4).
    for (int i = model_.joint_count; i < kMaxJoints; ++i) tau_Nm[i] = Scalar(0);
    const Vec3<Scalar>& g = model_.gravity_m_s2;
    // Running sums over the links at and beyond joint i: total mass and first moment about the base origin.
    Scalar mass_sum = Scalar(0);
    Vec3<Scalar> moment_sum = Vec3<Scalar>::Zero();
    for (int i = model_.joint_count - 1; i >= 0; --i) {
      const auto k = static_cast<std::size_t>(i);
      const LinkGravityParameters<Scalar>& link = parameters_.links[k];
      mass_sum += link.mass_kg;
      moment_sum += link.mass_kg * pose.origin_world_m[k] + pose.link_rotation[k] * link.first_moment_kg_m;
      const Vec3<Scalar> moment_about_joint = moment_sum - mass_sum * pose.origin_world_m[k];
      tau_Nm[i] = -pose.axis_world[k].dot(moment_about_joint.cross(g));
    }
  }

  // Y(q) such that tau_g(q) = Y(q) * theta, theta = [m_1, h_1x, h_1y, h_1z, m_2, ...]. Columns of absent
  // links and rows of absent joints are zero.
  void regressor(const ChainPose<Scalar>& pose, GravityRegressor<Scalar>& y) const {
    y.setZero();
    const Vec3<Scalar>& g = model_.gravity_m_s2;
    for (int i = 0; i < model_.joint_count; ++i) {
      const auto ki = static_cast<std::size_t>(i);
      const Vec3<Scalar> g_cross_z = g.cross(pose.axis_world[ki]);
      for (int j = i; j < model_.joint_count; ++j) {
        const auto kj = static_cast<std::size_t>(j);
        const int col = j * kGravityParametersPerLink;
        // -z.(r x g) = -r.(g x z)
        y(i, col) = -(pose.origin_world_m[kj] - pose.origin_world_m[ki]).dot(g_cross_z);
        y.template block<1, 3>(i, col + 1) = -(pose.link_rotation[kj].transpose() * g_cross_z).transpose();
      }
    }
  }

  // An upper bound on |tau_g,i| over every posture, from the link lengths and parameters. Used to size ramps
  // so that switching gravity feed-forward on or off never steps a joint's command by more than its SHC
  // limit.
  JointVec<Scalar> torque_bound_Nm() const {
    JointVec<Scalar> bound = JointVec<Scalar>::Zero();
    const Scalar g = model_.gravity_m_s2.norm();
    for (int i = 0; i < model_.joint_count; ++i) {
      Scalar reach_m = Scalar(0);  // bound on |o_j - p_i|
      Scalar sum = Scalar(0);
      for (int j = i; j < model_.joint_count; ++j) {
        const auto kj = static_cast<std::size_t>(j);
        if (j > i) reach_m += model_.joints[kj].origin_xyz_m.norm();
        const auto& link = parameters_.links[kj];
        sum += std::fabs(link.mass_kg) * reach_m + link.first_moment_kg_m.norm();
      }
      bound[i] = g * sum;
    }
    return bound;
  }

 private:
  // suffix_mass_kg_[i]: the links' masses summed from the last down to link i, as torques_from_pose_Nm sums
  // them (so torques_Nm gives the same bits).
  void sum_suffix_masses() {
    suffix_mass_kg_.setZero();
    Scalar mass_sum = Scalar(0);
    for (int i = model_.joint_count - 1; i >= 0; --i) {
      mass_sum += parameters_.links[static_cast<std::size_t>(i)].mass_kg;
      suffix_mass_kg_[i] = mass_sum;
    }
  }

  ArmModel<Scalar> model_{};
  GravityParameters<Scalar> parameters_{};
  JointVec<Scalar> suffix_mass_kg_ = JointVec<Scalar>::Zero();
};

}  // namespace airec::core
