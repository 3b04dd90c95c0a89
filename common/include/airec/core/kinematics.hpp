// Forward kinematics of the chain: for each joint, its world axis and position, and the pose of the link it
// moves. Everything the gravity model, the calibration and (later) collision checks need, in one pass.
#pragma once

#include <cmath>

#include "airec/core/arm_model.hpp"
#include "airec/core/sincos.hpp"

namespace airec::core {

template <typename Scalar>
struct ChainPose {
  int joint_count = 0;
  // In the base frame, per joint i: the joint's rotation axis, the joint origin, and the rotation of the
  // link moved by joint i (joint frame after rotation by q_i).
  std::array<Vec3<Scalar>, kMaxJoints> axis_world{};
  std::array<Vec3<Scalar>, kMaxJoints> origin_world_m{};
  std::array<Mat3<Scalar>, kMaxJoints> link_rotation{};
  // Centre of mass of link i in the base frame.
  std::array<Vec3<Scalar>, kMaxJoints> com_world_m{};
};

// Rotation by angle_rad about a unit axis (Rodrigues). The axis must already be normalised.
template <typename Scalar>
Mat3<Scalar> axis_angle_rotation(const Vec3<Scalar>& unit_axis, Scalar angle_rad) {
  const Scalar s = std::sin(angle_rad);
  const Scalar c = std::cos(angle_rad);
  const Scalar v = Scalar(1) - c;
  const Scalar x = unit_axis.x(), y = unit_axis.y(), z = unit_axis.z();
  Mat3<Scalar> r;
  r << c + x * x * v, x * y * v - z * s, x * z * v + y * s,  //
      y * x * v + z * s, c + y * y * v, y * z * v - x * s,   //
      z * x * v - y * s, z * y * v + x * s, c + z * z * v;
  return r;
}

// Columns A and B of R (the two axes other than the rotation's, in cyclic order) mixed by the rotation.
// Always inlined: called out of line (GCC's choice at -O2), R went through memory twice a joint, ~25
// instructions a joint on the M4 (2026-12-17).
template <int A, int B, typename Scalar>
[[gnu::always_inline]] inline void rotate_columns(Mat3<Scalar>& r, Scalar s, Scalar c) {
  const Vec3<Scalar> col_a = r.col(A);
  const Vec3<Scalar> col_b = r.col(B);
  r.col(A) = c * col_a + s * col_b;
  r.col(B) = c * col_b - s * col_a;
}

// For a joint about frame axis K of R: its world axis, sign * R.col(K), then R * Rot(axis K, angle), which
// only mixes the other two columns. One instantiation per axis, so that every column is a fixed offset and R
// can stay in registers (a table of the other two axes cost ~8 instructions a joint more, a column picked at
// run time ~10; 2026-12-12, 2026-12-17). The same operations in the same order as before, so the double
// path is unchanged.
template <int K, typename Scalar>
[[gnu::always_inline]] inline void axis_then_rotate(Mat3<Scalar>& r, Scalar sign, Scalar s, Scalar c,
                                                    Vec3<Scalar>& axis_world) {
  axis_world = sign * r.col(K);
  rotate_columns<(K + 1) % 3, (K + 2) % 3>(r, s, c);
}

// The forward pass every chain computation shares: for each joint i in order, visit(k, origin, axis,
// rotation) with the joint's origin and unit axis and the rotation of the link it moves, all in the base
// frame. Inlined with its visitor, so that a caller keeps what it needs (compute_chain_pose all of it,
// GravityModel::torques_Nm three vectors a joint) and the rotation stays in registers.
template <typename Scalar, typename Visit>
[[gnu::always_inline]] inline void walk_chain(const ArmModel<Scalar>& model, const JointVec<Scalar>& q_rad,
                                              Visit&& visit) {
  Mat3<Scalar> rotation = Mat3<Scalar>::Identity();
  Vec3<Scalar> position = Vec3<Scalar>::Zero();
  for (int i = 0; i < model.joint_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const JointSpec<Scalar>& joint = model.joints[k];
    position += rotation * joint.origin_xyz_m;
    if (!joint.origin_rotation_is_identity) rotation = rotation * joint.origin_rotation;
    Vec3<Scalar> axis;
    if (joint.principal_axis >= 0) {
      const Scalar sign = joint.principal_axis_sign;
      const Scalar angle = sign * q_rad[i];
      Scalar s, c;
      sin_cos(angle, s, c);
      switch (joint.principal_axis) {
        case 0:
          axis_then_rotate<0>(rotation, sign, s, c, axis);
          break;
        case 1:
          axis_then_rotate<1>(rotation, sign, s, c, axis);
          break;
        default:
          axis_then_rotate<2>(rotation, sign, s, c, axis);
          break;
      }
    } else {
      axis = rotation * joint.axis;
      rotation = rotation * axis_angle_rotation(joint.axis, q_rad[i]);
    }
    visit(k, position, axis, rotation);
  }
}

// Joint axes, origins and link rotations in the base frame. Centres of mass are not needed by the gravity
// model (it works with first moments), so they are computed only on request.
template <typename Scalar>
void compute_chain_pose(const ArmModel<Scalar>& model, const JointVec<Scalar>& q_rad, ChainPose<Scalar>& pose,
                        bool with_com = true) {
  pose.joint_count = model.joint_count;
  walk_chain(
      model, q_rad,
      [&](std::size_t k, const Vec3<Scalar>& origin, const Vec3<Scalar>& axis, const Mat3<Scalar>& rotation) {
        pose.origin_world_m[k] = origin;
        pose.axis_world[k] = axis;
        pose.link_rotation[k] = rotation;
        if (with_com) pose.com_world_m[k] = origin + rotation * model.joints[k].link_com_m;
      });
}

}  // namespace airec::core
