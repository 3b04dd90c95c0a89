// The gravity fit's two cost functors (host/src/calibration/gravity_torque_cost.hpp,
// parameter_prior_cost.hpp): the residual is the equation of their header comments in standard deviations,
// and the analytic Jacobians agree with central differences of the residual (plain arrays: this binary
// forbids Eigen's heap).
#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "calibration/gravity_torque_cost.hpp"
#include "calibration/parameter_prior_cost.hpp"

namespace airec::host {
namespace {

// Central differences of a one-residual-or-more cost with respect to block `b`, entry `i`.
std::vector<double> numeric_column(const ceres::CostFunction& cost, std::vector<std::vector<double>> blocks,
                                   std::size_t b, std::size_t i) {
  const double h = 1e-6;
  const auto m = static_cast<std::size_t>(cost.num_residuals());
  std::vector<double> plus(m), minus(m);
  auto evaluate = [&](std::vector<double>& out) {
    std::vector<const double*> p;
    for (const auto& block : blocks) p.push_back(block.data());
    cost.Evaluate(p.data(), out.data(), nullptr);
  };
  blocks[b][i] += h;
  evaluate(plus);
  blocks[b][i] -= 2 * h;
  evaluate(minus);
  std::vector<double> d(m);
  for (std::size_t r = 0; r < m; ++r) d[r] = (plus[r] - minus[r]) / (2 * h);
  return d;
}

TEST(GravityTorqueCost, ResidualIsTheScaledTorqueMinusGravityOffsetAndFrictionInSigmas) {
  const std::vector<double> y = {0.5, -1.0, 2.0, 0.25};
  const GravityTorqueCost cost(y, 0.3, -1, 0.02);
  ASSERT_EQ(cost.num_residuals(), 1);
  ASSERT_EQ(cost.parameter_block_sizes(), (std::vector<int32_t>{4, 1, 1, 1}));
  const std::vector<std::vector<double>> blocks = {{0.1, 0.2, -0.05, 0.4}, {0.01}, {0.08}, {1.1}};
  const double gravity = 0.5 * 0.1 - 1.0 * 0.2 + 2.0 * -0.05 + 0.25 * 0.4;
  const double expected = (1.1 * 0.3 - gravity - 0.01 - (-1) * 0.08) / 0.02;
  std::vector<const double*> p;
  for (const auto& b : blocks) p.push_back(b.data());
  double residual = 0.0;
  ASSERT_TRUE(cost.Evaluate(p.data(), &residual, nullptr));
  EXPECT_NEAR(residual, expected, 1e-12);

  std::array<double, 4> j_theta{};
  double j_offset = 0, j_friction = 0, j_scale = 0;
  std::array<double*, 4> jacobians = {j_theta.data(), &j_offset, &j_friction, &j_scale};
  ASSERT_TRUE(cost.Evaluate(p.data(), &residual, jacobians.data()));
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_NEAR(j_theta[i], numeric_column(cost, blocks, 0, i)[0], 1e-6) << i;
  EXPECT_NEAR(j_offset, numeric_column(cost, blocks, 1, 0)[0], 1e-6);
  EXPECT_NEAR(j_friction, numeric_column(cost, blocks, 2, 0)[0], 1e-6);
  EXPECT_NEAR(j_scale, numeric_column(cost, blocks, 3, 0)[0], 1e-6);
  // The friction's sign follows the approach direction: the same torque from below fits a smaller gravity.
  const GravityTorqueCost from_below(y, 0.3, +1, 0.02);
  double residual_below = 0.0;
  from_below.Evaluate(p.data(), &residual_below, nullptr);
  EXPECT_NEAR(residual - residual_below, 2 * 0.08 / 0.02, 1e-9);
}

TEST(ParameterPriorCost, ResidualIsTheDistanceFromThePriorInWidthsWithADiagonalJacobian) {
  const ParameterPriorCost cost({0.2, 0.01, -0.03}, {0.06, 0.004, 0.004});
  const std::vector<std::vector<double>> blocks = {{0.26, 0.01, -0.022}};
  const double* p = blocks[0].data();
  std::array<double, 3> r{};
  std::array<double, 9> j{};
  double* jacobians[1] = {j.data()};
  ASSERT_TRUE(cost.Evaluate(&p, r.data(), jacobians));
  EXPECT_NEAR(r[0], 1.0, 1e-12);
  EXPECT_NEAR(r[1], 0.0, 1e-12);
  EXPECT_NEAR(r[2], 2.0, 1e-12);
  for (std::size_t c = 0; c < 3; ++c) {
    const std::vector<double> numeric = numeric_column(cost, blocks, 0, c);
    for (std::size_t row = 0; row < 3; ++row) EXPECT_NEAR(j[row * 3 + c], numeric[row], 1e-6);
  }
}

}  // namespace
}  // namespace airec::host
