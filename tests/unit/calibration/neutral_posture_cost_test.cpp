// NeutralPostureCost: its residuals are tau_g(q) and sqrt(lambda) (q - q_pref), and the cost function Ceres
// gets from Create() has the right shape and a Jacobian that matches the gravity model's.
#include "calibration/neutral_posture_cost.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "gravity_calibration_support.hpp"

namespace airec::host {
namespace {

class NeutralPostureCostTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(gravity_.configure(arm_.model), core::Status::kOk); }
  UrdfArm arm_ = testing::load_test_arm(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf");
  core::GravityModel<double> gravity_;
  std::vector<double> preferred_ = {-0.5, 0.15, 0.3, -1.2, 0.2, -0.4, 0.15, 0.1};
  std::vector<double> q_ = {0.1, 0.6, -0.2, -0.9, 0.3, 0.2, -0.1, 0.4};
};

TEST_F(NeutralPostureCostTest, ResidualsAreGravityTorqueAndWeightedDistance) {
  const NeutralPostureCost cost(gravity_, preferred_, 0.04);
  ASSERT_EQ(cost.residual_count(), 16);
  std::vector<double> residuals(16);
  const double* parameters[] = {q_.data()};
  ASSERT_TRUE(cost(parameters, residuals.data()));
  core::JointVec<double> q = core::JointVec<double>::Zero(), tau;
  for (int i = 0; i < 8; ++i) q[i] = q_[static_cast<std::size_t>(i)];
  gravity_.torques_Nm(q, tau);
  EXPECT_GT(tau.norm(), 0.05);  // not a posture where everything is zero anyway
  for (int i = 0; i < 8; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_DOUBLE_EQ(residuals[k], tau[i]);
    EXPECT_NEAR(residuals[k + 8], 0.2 * (q_[k] - preferred_[k]), 1e-15);
  }
}

TEST_F(NeutralPostureCostTest, CreateGivesTheJacobianOfGravity) {
  std::unique_ptr<ceres::CostFunction> cost(NeutralPostureCost::Create(gravity_, preferred_, 0.25));
  ASSERT_EQ(cost->num_residuals(), 16);
  ASSERT_EQ(cost->parameter_block_sizes().size(), 1u);
  ASSERT_EQ(cost->parameter_block_sizes()[0], 8);
  std::vector<double> residuals(16), jacobian(16 * 8);
  const double* parameters[] = {q_.data()};
  double* jacobians[] = {jacobian.data()};
  ASSERT_TRUE(cost->Evaluate(parameters, residuals.data(), jacobians));
  // Against a forward difference of the model itself (a different step and scheme than Ceres' central one).
  constexpr double kStep = 1e-7;
  core::JointVec<double> q = core::JointVec<double>::Zero(), tau0, tau1;
  for (int i = 0; i < 8; ++i) q[i] = q_[static_cast<std::size_t>(i)];
  gravity_.torques_Nm(q, tau0);
  for (int c = 0; c < 8; ++c) {
    core::JointVec<double> moved = q;
    moved[c] += kStep;
    gravity_.torques_Nm(moved, tau1);
    for (int r = 0; r < 8; ++r)
      EXPECT_NEAR(jacobian[static_cast<std::size_t>(r * 8 + c)], (tau1[r] - tau0[r]) / kStep, 1e-5)
          << "d tau_" << r + 1 << " / d q_" << c + 1;
    for (int r = 0; r < 8; ++r)
      EXPECT_NEAR(jacobian[static_cast<std::size_t>((8 + r) * 8 + c)], r == c ? 0.5 : 0.0, 1e-8);
  }
}

TEST_F(NeutralPostureCostTest, RefusesAMismatchedPostureOrANegativeWeight) {
  EXPECT_THROW(NeutralPostureCost(gravity_, {0.0, 0.0}, 1.0), std::invalid_argument);
  EXPECT_THROW(NeutralPostureCost(gravity_, preferred_, -1.0), std::invalid_argument);
  EXPECT_THROW(NeutralPostureCost(gravity_, preferred_, std::numeric_limits<double>::quiet_NaN()),
               std::invalid_argument);
}

}  // namespace
}  // namespace airec::host
