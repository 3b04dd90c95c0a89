// `calib neutral`'s solver on the leader URDF with its nominal parameters: a posture with |tau_g| below the
// tolerance on every joint where zero is reachable, inside the limits less the margin; a larger lambda stays
// closer to the preferred posture; the SHC limits it implies.
#include "calibration/neutral_posture_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "airec/core/neutral_posture.hpp"
#include "airec/core/soft_homing.hpp"
#include "gravity_calibration_support.hpp"

namespace airec::host {
namespace {

// A tenth of kGravityNeutralTolerance_Nm: the default lambda costs ~1e-6 N.m.
constexpr double kNeutralTolerance_Nm = 1e-4;

double distance(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}

class NeutralPostureSolver : public ::testing::Test {
 protected:
  UrdfArm arm_ = testing::load_test_arm(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf");
  GravityCalibration calibration_ = testing::nominal_gravity_calibration(arm_);
  // The sim's working posture (leader_session.hpp): far from gravity neutral.
  std::vector<double> work_ = {-0.5, 0.15, 0.3, -1.2, 0.2, -0.4, 0.15, 0.1};
};

TEST_F(NeutralPostureSolver, FindsAGravityNeutralPostureInsideTheLimits) {
  NeutralSolveOptions o;
  o.preferred_rad = work_;
  core::GravityModel<double> gravity = calibrated_gravity_model(arm_, calibration_);
  core::JointVec<double> q = core::JointVec<double>::Zero(), tau;
  for (int i = 0; i < 8; ++i) q[i] = work_[static_cast<std::size_t>(i)];
  gravity.torques_Nm(q, tau);
  ASSERT_GT(tau.cwiseAbs().maxCoeff(), 0.05) << "the preferred posture is already neutral: no test";

  const NeutralSolveOutcome out = solve_neutral_posture(arm_, calibration_, o);
  ASSERT_EQ(out.result.q_rad.size(), 8u);
  int checked = 0;
  for (int i = 0; i < 8; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& j = arm_.model.joints[k];
    EXPECT_GE(out.result.q_rad[k], j.lower_rad + kDefaultNeutralLimitMargin_rad - 1e-12) << i;
    EXPECT_LE(out.result.q_rad[k], j.upper_rad - kDefaultNeutralLimitMargin_rad + 1e-12) << i;
    // Where the solution sits on a bound, zero was not reachable from there; everywhere else it is zero.
    if (out.at_bound[k]) continue;
    ++checked;
    EXPECT_LT(std::fabs(out.result.tau_g_Nm[k]), kNeutralTolerance_Nm) << "joint " << i + 1;
  }
  EXPECT_EQ(checked, 8) << "the leader hangs gravity neutral without touching a bound; "
                        << out.solver_summary;
  // The result's tau_g is the model's there.
  for (int i = 0; i < 8; ++i) q[i] = out.result.q_rad[static_cast<std::size_t>(i)];
  gravity.torques_Nm(q, tau);
  for (int i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(out.result.tau_g_Nm[static_cast<std::size_t>(i)], tau[i]);
  EXPECT_EQ(out.result.preferred_rad, work_);
  EXPECT_EQ(core::check_neutral_within_limits(arm_.model, q, kDefaultNeutralLimitMargin_rad - 1e-9, checked),
            core::Status::kOk);
}

TEST_F(NeutralPostureSolver, ALargerLambdaStaysCloserToThePreferredPosture) {
  NeutralSolveOptions o;
  o.preferred_rad = work_;
  o.lambda = kDefaultNeutralLambda;
  const NeutralSolveOutcome loose = solve_neutral_posture(arm_, calibration_, o);
  o.lambda = 0.05;
  const NeutralSolveOutcome tight = solve_neutral_posture(arm_, calibration_, o);
  o.lambda = 10.0;
  const NeutralSolveOutcome stiff = solve_neutral_posture(arm_, calibration_, o);
  const double d_loose = distance(loose.result.q_rad, work_);
  const double d_tight = distance(tight.result.q_rad, work_);
  const double d_stiff = distance(stiff.result.q_rad, work_);
  EXPECT_GT(d_loose, 0.05);
  EXPECT_LT(d_tight, d_loose);
  EXPECT_LT(d_stiff, d_tight);
  // And pays for it in gravity torque.
  EXPECT_GT(distance(stiff.result.tau_g_Nm, std::vector<double>(8, 0.0)),
            distance(loose.result.tau_g_Nm, std::vector<double>(8, 0.0)));
}

TEST_F(NeutralPostureSolver, ShcLimitsCoverTheGravityTorqueLeft) {
  const double stall = static_cast<double>(core::kXm430W350.stall_torque_Nm);
  const double paper = static_cast<double>(core::kDefaultShcLimitFraction) * stall;
  std::vector<int> capped;
  const std::vector<double> l = shc_limits_about({0.0, -0.05, 0.1, 10.0}, core::kXm430W350, &capped);
  ASSERT_EQ(l.size(), 4u);
  EXPECT_DOUBLE_EQ(l[0], paper);
  EXPECT_DOUBLE_EQ(l[1], paper + 0.05);
  EXPECT_DOUBLE_EQ(l[2], paper + 0.1);
  EXPECT_DOUBLE_EQ(l[3], stall);
  EXPECT_EQ(capped, std::vector<int>{3});
  for (const double x : l) EXPECT_TRUE(core::shc_limit_allowed(core::kXm430W350, static_cast<float>(x)));
}

TEST_F(NeutralPostureSolver, RefusesOptionsThatDoNotFitTheArm) {
  NeutralSolveOptions o;
  o.preferred_rad = {0.0, 0.0};
  EXPECT_THROW(solve_neutral_posture(arm_, calibration_, o), std::invalid_argument);
  o.preferred_rad = work_;
  o.lambda = -1.0;
  EXPECT_THROW(solve_neutral_posture(arm_, calibration_, o), std::invalid_argument);
  o.lambda = kDefaultNeutralLambda;
  o.limit_margin_rad = 2.0;  // joint 2's range is 3.2 rad
  EXPECT_THROW(solve_neutral_posture(arm_, calibration_, o), std::invalid_argument);
}

}  // namespace
}  // namespace airec::host
