// The cost of `airec calib neutral` (docs/calibration.md, "Neutral posture"): a posture q whose gravity
// torque is zero, as near the preferred posture as that allows,
//
//     cost(q) = 1/2 sum_i tau_g,i(q)^2 + 1/2 lambda |q - q_pref|^2
//
// as 2n residuals [tau_g(q) (N.m); sqrt(lambda) (q - q_pref) (N.m, lambda in N.m^2/rad^2)]. lambda > 0 also
// pins the directions gravity does not see (a vertical first axis: tau_g does not depend on q1) to q_pref.
// tau_g is the calibrated GravityModel<double>; it is written for double only (it is the firmware's model,
// not templated on a Ceres Jet), so Ceres differentiates it numerically (central differences, which are
// exact to ~1e-10 N.m/rad for this smooth function), not by autodiff.
#pragma once

#include <ceres/ceres.h>

#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "airec/core/gravity_model.hpp"

namespace airec::host {

class NeutralPostureCost {
 public:
  NeutralPostureCost(const core::GravityModel<double>& gravity, std::vector<double> preferred_rad,
                     double lambda)
      : gravity_(gravity), preferred_rad_(std::move(preferred_rad)), sqrt_lambda_(std::sqrt(lambda)) {
    if (static_cast<int>(preferred_rad_.size()) != gravity.joint_count())
      throw std::invalid_argument("NeutralPostureCost: one preferred angle per joint");
    if (!(lambda >= 0.0) || !std::isfinite(lambda))
      throw std::invalid_argument("NeutralPostureCost: lambda must be finite and >= 0");
  }

  int joint_count() const { return gravity_.joint_count(); }
  int residual_count() const { return 2 * gravity_.joint_count(); }

  // parameters[0]: q, one angle per joint (rad).
  bool operator()(double const* const* parameters, double* residuals) const {
    const double* q = parameters[0];
    const int n = joint_count();
    core::JointVec<double> q_rad = core::JointVec<double>::Zero();
    for (int i = 0; i < n; ++i) q_rad[i] = q[i];
    core::JointVec<double> tau_Nm;
    gravity_.torques_Nm(q_rad, tau_Nm);
    for (int i = 0; i < n; ++i) {
      residuals[i] = tau_Nm[i];
      residuals[n + i] = sqrt_lambda_ * (q[i] - preferred_rad_[static_cast<std::size_t>(i)]);
    }
    return true;
  }

  // Owns a copy of the functor; the caller's problem takes ownership of the cost function.
  static ceres::CostFunction* Create(const core::GravityModel<double>& gravity,
                                     std::vector<double> preferred_rad, double lambda) {
    auto* functor = new NeutralPostureCost(gravity, std::move(preferred_rad), lambda);
    auto* cost = new ceres::DynamicNumericDiffCostFunction<NeutralPostureCost, ceres::CENTRAL>(functor);
    cost->AddParameterBlock(functor->joint_count());
    cost->SetNumResiduals(functor->residual_count());
    return cost;
  }

 private:
  core::GravityModel<double> gravity_;
  std::vector<double> preferred_rad_;
  double sqrt_lambda_;
};

}  // namespace airec::host
