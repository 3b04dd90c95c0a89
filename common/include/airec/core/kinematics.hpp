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
template <int A, int B, typename Scalar>
void rotate_columns(Mat3<Scalar>& r, Scalar s, Scalar c) {
  const Vec3<Scalar> col_a = r.col(A);
  const Vec3<Scalar> col_b = r.col(B);
  r.col(A) = c * col_a + s * col_b;
  r.col(B) = c * col_b - s * col_a;
}

// R * Rot(axis k, angle): a rotation about a frame axis only mixes two columns of R. One case per axis, so
// the columns are fixed offsets: a table of the other two axes cost ~8 instructions a joint more on the M4
// (2026-12-12). The same operations in the same order as before, so the double path is unchanged.
template <typename Scalar>
inline void rotate_about_principal_axis(Mat3<Scalar>& r, int axis, Scalar s, Scalar c) {
  switch (axis) {
    case 0:
      return rotate_columns<1, 2>(r, s, c);
    case 1:
      return rotate_columns<2, 0>(r, s, c);
    default:
      return rotate_columns<0, 1>(r, s, c);
  }
}

// Joint axes, origins and link rotations in the base frame. Centres of mass are not needed by the gravity
// model (it works with first moments), so they are computed only on request.
template <typename Scalar>
void compute_chain_pose(const ArmModel<Scalar>& model, const JointVec<Scalar>& q_rad, ChainPose<Scalar>& pose,
                        bool with_com = true) {
  pose.joint_count = model.joint_count;
  Mat3<Scalar> rotation = Mat3<Scalar>::Identity();
  Vec3<Scalar> position = Vec3<Scalar>::Zero();
  for (int i = 0; i < model.joint_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const JointSpec<Scalar>& joint = model.joints[k];
    position += rotation * joint.origin_xyz_m;
    if (!joint.origin_rotation_is_identity) rotation = rotation * joint.origin_rotation;
    pose.origin_world_m[k] = position;
    if (joint.principal_axis >= 0) {
      pose.axis_world[k] = joint.principal_axis_sign * rotation.col(joint.principal_axis);
      const Scalar angle = joint.principal_axis_sign * q_rad[i];
      Scalar s, c;
      sin_cos(angle, s, c);
      rotate_about_principal_axis(rotation, joint.principal_axis, s, c);
    } else {
      pose.axis_world[k] = rotation * joint.axis;
      rotation = rotation * axis_angle_rotation(joint.axis, q_rad[i]);
    }
    pose.link_rotation[k] = rotation;
    if (with_com) pose.com_world_m[k] = position + rotation * joint.link_com_m;
  }
}

}  // namespace airec::core
