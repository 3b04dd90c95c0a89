#include "airec/core/gravity_model.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "model/urdf_arm_loader.hpp"
#include "test_arms.hpp"

namespace airec::core {
namespace {

ArmModel<double> random_model(std::mt19937_64& rng, int joints) {
  test::RandomUrdfOptions o;
  o.joint_count = joints;
  auto r = host::load_urdf_arm_string(test::random_urdf(rng, o));
  EXPECT_TRUE(r.ok) << r.error;
  return r.arm.model;
}

// Potential energy U(q) = -sum m_j g . p_cj; tau_g = dU/dq. A finite-difference check that shares no code
// with the backward recursion beyond forward kinematics.
double potential_energy(const ArmModel<double>& m, const JointVec<double>& q) {
  ChainPose<double> pose;
  compute_chain_pose(m, q, pose);
  double u = 0.0;
  for (int j = 0; j < m.joint_count; ++j) {
    u -= m.joints[static_cast<std::size_t>(j)].link_mass_kg *
         m.gravity_m_s2.dot(pose.com_world_m[static_cast<std::size_t>(j)]);
  }
  return u;
}

TEST(GravityModel, SingleHorizontalLinkHoldsAgainstGravity) {
  ArmModel<double> m;
  m.joint_count = 1;
  m.joints[0].axis = Vec3<double>::UnitY();
  m.joints[0].link_mass_kg = 2.0;
  m.joints[0].link_com_m = Vec3<double>(0.5, 0.0, 0.0);  // horizontal at q = 0
  GravityModel<double> g;
  ASSERT_EQ(g.configure(m), Status::kOk);
  JointVec<double> q = JointVec<double>::Zero(), tau;
  g.torques_Nm(q, tau);
  // Gravity pulls +x COM down = positive rotation about +y; holding it takes -m g r about +y.
  EXPECT_NEAR(tau[0], -2.0 * 9.81 * 0.5, 1e-12);
  q[0] = -M_PI / 2;  // rotate about y by -90 deg: COM goes to +z, straight above the axis
  g.torques_Nm(q, tau);
  EXPECT_NEAR(tau[0], 0.0, 1e-12);
}

TEST(GravityModel, MatchesFiniteDifferenceOfPotentialEnergy) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const ArmModel<double> m = random_model(rng, 1 + trial % 8);
    GravityModel<double> g;
    ASSERT_EQ(g.configure(m), Status::kOk);
    const JointVec<double> q = test::random_posture(rng, m);
    JointVec<double> tau;
    g.torques_Nm(q, tau);
    for (int i = 0; i < m.joint_count; ++i) {
      const double h = 1e-6;
      JointVec<double> qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const double fd = (potential_energy(m, qp) - potential_energy(m, qm)) / (2 * h);
      EXPECT_NEAR(tau[i], fd, 1e-6) << "trial " << trial << " joint " << i;
    }
  }
}

TEST(GravityModel, RegressorTimesParametersIsTheTorque) {
  std::mt19937_64 rng(11);
  const ArmModel<double> m = random_model(rng, 8);
  GravityModel<double> g;
  ASSERT_EQ(g.configure(m), Status::kOk);
  Eigen::Matrix<double, kMaxJoints * kGravityParametersPerLink, 1> theta;
  theta.setZero();
  for (int j = 0; j < m.joint_count; ++j) {
    const auto& link = g.parameters().links[static_cast<std::size_t>(j)];
    theta[4 * j] = link.mass_kg;
    theta.segment<3>(4 * j + 1) = link.first_moment_kg_m;
  }
  for (int k = 0; k < 50; ++k) {
    const JointVec<double> q = test::random_posture(rng, m);
    ChainPose<double> pose;
    compute_chain_pose(g.model(), q, pose);
    GravityRegressor<double> y;
    g.regressor(pose, y);
    JointVec<double> tau;
    g.torques_from_pose_Nm(pose, tau);
    EXPECT_LT((y * theta - tau).norm(), 1e-12);
  }
}

TEST(GravityModel, IdentifiedParametersReplaceTheNominalOnes) {
  std::mt19937_64 rng(5);
  const ArmModel<double> m = random_model(rng, 4);
  GravityModel<double> g;
  ASSERT_EQ(g.configure(m), Status::kOk);
  const JointVec<double> q = test::random_posture(rng, m);
  JointVec<double> before, after;
  g.torques_Nm(q, before);
  GravityParameters<double> p = g.parameters();
  for (auto& link : p.links) {
    link.mass_kg *= 2.0;
    link.first_moment_kg_m *= 2.0;
  }
  ASSERT_EQ(g.set_parameters(p), Status::kOk);
  g.torques_Nm(q, after);
  EXPECT_LT((after - 2.0 * before).norm(), 1e-12);  // linear in the parameters
  p.links[0].mass_kg = NAN;
  EXPECT_EQ(g.set_parameters(p), Status::kNotFinite);
  p.link_count = 3;
  EXPECT_EQ(g.set_parameters(p), Status::kBadJointCount);
}

// torques_Nm walks the chain once without building a ChainPose (the leader's tick, 2026-12-17); it must give
// the bits of the pose path, torques_from_pose_Nm(compute_chain_pose(q)), in double and in float, for
// random arms (general axes and rotated origins) and for the leader's own (principal axes), with nominal and
// with identified parameters.
template <typename Scalar>
void expect_same_bits_as_pose_path(const GravityModel<Scalar>& g, const JointVec<Scalar>& q) {
  ChainPose<Scalar> pose;
  compute_chain_pose(g.model(), q, pose, /*with_com=*/false);
  JointVec<Scalar> via_pose, direct;
  g.torques_from_pose_Nm(pose, via_pose);
  g.torques_Nm(q, direct);
  for (int i = 0; i < kMaxJoints; ++i) EXPECT_EQ(direct[i], via_pose[i]) << i;
}

TEST(GravityModel, TorquesWithoutThePoseAreThePosePathsBits) {
  std::mt19937_64 rng(21);
  for (int joints = 1; joints <= kMaxJoints; ++joints) {
    const ArmModel<double> m = random_model(rng, joints);
    GravityModel<double> gd;
    GravityModel<float> gf;
    ASSERT_EQ(gd.configure(m), Status::kOk);
    ASSERT_EQ(gf.configure(m.cast<float>()), Status::kOk);
    for (int k = 0; k < 50; ++k) {
      const JointVec<double> q = test::random_posture(rng, m);
      expect_same_bits_as_pose_path(gd, q);
      expect_same_bits_as_pose_path(gf, JointVec<float>(q.cast<float>()));
    }
    GravityParameters<double> p = gd.parameters();
    for (auto& link : p.links) {
      link.mass_kg *= 1.25;
      link.first_moment_kg_m *= 0.75;
    }
    ASSERT_EQ(gd.set_parameters(p), Status::kOk);
    expect_same_bits_as_pose_path(gd, test::random_posture(rng, m));
  }
  const auto loaded = host::load_urdf_arm_file(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf");
  ASSERT_TRUE(loaded.ok) << loaded.error;
  const ArmModel<double>& leader = loaded.arm.model;
  GravityModel<float> gf;
  ASSERT_EQ(gf.configure(leader.cast<float>()), Status::kOk);
  for (int k = 0; k < 200; ++k)
    expect_same_bits_as_pose_path(gf, JointVec<float>(test::random_posture(rng, leader).cast<float>()));
}

TEST(GravityModel, TorqueBoundHoldsEverywhere) {
  std::mt19937_64 rng(3);
  const ArmModel<double> m = random_model(rng, 8);
  GravityModel<double> g;
  ASSERT_EQ(g.configure(m), Status::kOk);
  const JointVec<double> bound = g.torque_bound_Nm();
  for (int k = 0; k < 2000; ++k) {
    JointVec<double> tau;
    g.torques_Nm(test::random_posture(rng, m), tau);
    for (int i = 0; i < m.joint_count; ++i) EXPECT_LE(std::fabs(tau[i]), bound[i] + 1e-12);
  }
}

TEST(GravityModel, FloatAgreesWithDoubleToItsPrecision) {
  std::mt19937_64 rng(13);
  const ArmModel<double> md = random_model(rng, 8);
  GravityModel<double> gd;
  GravityModel<float> gf;
  ASSERT_EQ(gd.configure(md), Status::kOk);
  ASSERT_EQ(gf.configure(md.cast<float>()), Status::kOk);
  const JointVec<double> bound = gd.torque_bound_Nm();
  for (int k = 0; k < 200; ++k) {
    const JointVec<double> q = test::random_posture(rng, md);
    JointVec<double> td;
    JointVec<float> tf;
    gd.torques_Nm(q, td);
    gf.torques_Nm(q.cast<float>(), tf);
    for (int i = 0; i < md.joint_count; ++i) EXPECT_NEAR(static_cast<double>(tf[i]), td[i], 2e-6 * bound[0]);
  }
}

TEST(GravityModel, RejectsBadModels) {
  ArmModel<double> m;
  GravityModel<double> g;
  EXPECT_EQ(g.configure(m), Status::kBadJointCount);
  m.joint_count = 1;
  m.joints[0].axis.setZero();
  EXPECT_EQ(g.configure(m), Status::kBadAxis);
  m.joints[0].axis = Vec3<double>(0, 0, 2);
  m.joints[0].link_mass_kg = -1;
  EXPECT_EQ(g.configure(m), Status::kBadMass);
  m.joints[0].link_mass_kg = 1;
  m.joints[0].lower_rad = 1;
  m.joints[0].upper_rad = -1;
  EXPECT_EQ(g.configure(m), Status::kBadLimits);
  m.joints[0].upper_rad = 2;
  EXPECT_EQ(g.configure(m), Status::kOk);
  EXPECT_NEAR(g.model().joints[0].axis.norm(), 1.0, 1e-15);  // normalised
}

TEST(Kinematics, TwoLinkPlanarArm) {
  ArmModel<double> m;
  m.joint_count = 2;
  m.joints[0].axis = Vec3<double>::UnitZ();
  m.joints[1].axis = Vec3<double>::UnitZ();
  m.joints[1].origin_xyz_m = Vec3<double>(1.0, 0.0, 0.0);
  m.joints[1].link_com_m = Vec3<double>(0.5, 0.0, 0.0);
  JointVec<double> q = JointVec<double>::Zero();
  q[0] = M_PI / 2;
  q[1] = M_PI / 2;
  ChainPose<double> pose;
  compute_chain_pose(m, q, pose);
  EXPECT_LT((pose.origin_world_m[1] - Vec3<double>(0, 1, 0)).norm(), 1e-12);
  EXPECT_LT((pose.com_world_m[1] - Vec3<double>(-0.5, 1, 0)).norm(), 1e-12);
}

}  // namespace
}  // namespace airec::core
