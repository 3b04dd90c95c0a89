#include "calibration/neutral_posture_solver.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "airec/core/soft_homing.hpp"
#include "calibration/neutral_posture_cost.hpp"

namespace airec::host {

std::vector<double> shc_limits_about(const std::vector<double>& tau_g_Nm, const core::ActuatorSpec& actuator,
                                     std::vector<int>* capped) {
  const double stall_Nm = static_cast<double>(actuator.stall_torque_Nm);
  const double default_Nm = static_cast<double>(core::kDefaultShcLimitFraction) * stall_Nm;
  std::vector<double> limits;
  for (std::size_t i = 0; i < tau_g_Nm.size(); ++i) {
    double l = default_Nm + std::fabs(tau_g_Nm[i]);
    if (l > stall_Nm) {
      l = stall_Nm;
      if (capped != nullptr) capped->push_back(static_cast<int>(i));
    }
    limits.push_back(l);
  }
  return limits;
}

NeutralSolveOutcome solve_neutral_posture(const UrdfArm& arm, const GravityCalibration& calibration,
                                          const NeutralSolveOptions& options) {
  const int n = arm.model.joint_count;
  if (static_cast<int>(options.preferred_rad.size()) != n)
    throw std::invalid_argument("the preferred posture has " + std::to_string(options.preferred_rad.size()) +
                                " value(s) but the arm has " + std::to_string(n) + " joints");
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(options.preferred_rad[static_cast<std::size_t>(i)]))
      throw std::invalid_argument("the preferred angle of joint " + std::to_string(i + 1) + " is not finite");
  if (!(options.lambda >= 0.0) || !std::isfinite(options.lambda))
    throw std::invalid_argument("lambda must be finite and >= 0");
  if (!(options.limit_margin_rad >= 0.0) || !std::isfinite(options.limit_margin_rad))
    throw std::invalid_argument("the limit margin must be finite and >= 0 rad");

  NeutralSolveOutcome out;
  std::vector<double> q(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& j = arm.model.joints[k];
    const double lower = j.lower_rad + options.limit_margin_rad;
    const double upper = j.upper_rad - options.limit_margin_rad;
    if (lower > upper)
      throw std::invalid_argument("joint " + std::to_string(i + 1) + " (" + arm.joint_names[k] +
                                  "): its range is narrower than twice the margin");
    out.lower_rad.push_back(lower);
    out.upper_rad.push_back(upper);
    q[k] = std::clamp(options.preferred_rad[k], lower, upper);
  }

  const core::GravityModel<double> gravity = calibrated_gravity_model(arm, calibration);
  // sum tau_g^2 has local minima on the bounds (an elbow folded into its stop, the shoulder still loaded), so
  // the search starts from several postures and keeps the lowest cost: the preferred posture, the URDF's zero
  // and a fixed set of pseudo-random postures within the bounds (deterministic: the same file gives the same
  // posture). With a small lambda every gravity-neutral posture costs ~lambda |q - q_pref|^2, so the lowest
  // is the neutral posture nearest the preferred one that any start reached.
  std::vector<std::vector<double>> starts = {q};
  std::vector<double> zero(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    zero[static_cast<std::size_t>(i)] = std::clamp(0.0, out.lower_rad[static_cast<std::size_t>(i)],
                                                   out.upper_rad[static_cast<std::size_t>(i)]);
  starts.push_back(zero);
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  for (int s = 0; s < options.random_starts; ++s) {
    std::vector<double> r(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      state ^= state << 13;
      state ^= state >> 7;
      state ^= state << 17;
      const double u = static_cast<double>(state >> 11) * 0x1.0p-53;
      const auto k = static_cast<std::size_t>(i);
      r[k] = out.lower_rad[k] + u * (out.upper_rad[k] - out.lower_rad[k]);
    }
    starts.push_back(r);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = 500;
  // Tight: the cost near a neutral posture is ~lambda-sized (1e-12 with the default), and Ceres' default
  // relative tolerances would stop far from tau_g = 0.
  solver.function_tolerance = 1e-20;
  solver.gradient_tolerance = 1e-20;
  solver.parameter_tolerance = 1e-14;
  solver.logging_type = ceres::SILENT;
  double best_cost = std::numeric_limits<double>::infinity();
  for (std::vector<double>& start : starts) {
    ceres::Problem problem;
    problem.AddResidualBlock(NeutralPostureCost::Create(gravity, options.preferred_rad, options.lambda),
                             nullptr, start.data());
    for (int i = 0; i < n; ++i) {
      problem.SetParameterLowerBound(start.data(), i, out.lower_rad[static_cast<std::size_t>(i)]);
      problem.SetParameterUpperBound(start.data(), i, out.upper_rad[static_cast<std::size_t>(i)]);
    }
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    out.iterations += static_cast<int>(summary.iterations.size());
    if (!summary.IsSolutionUsable() || !(summary.final_cost < best_cost)) continue;
    best_cost = summary.final_cost;
    q = start;
    out.solver_summary = summary.BriefReport();
  }
  if (!std::isfinite(best_cost))
    throw std::runtime_error("the neutral posture solver found no usable solution");

  core::JointVec<double> q_rad = core::JointVec<double>::Zero();
  for (int i = 0; i < n; ++i) q_rad[i] = q[static_cast<std::size_t>(i)];
  core::JointVec<double> tau_Nm;
  gravity.torques_Nm(q_rad, tau_Nm);
  NeutralPostureResult& r = out.result;
  r.q_rad = q;
  r.preferred_rad = options.preferred_rad;
  r.lambda = options.lambda;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    r.tau_g_Nm.push_back(tau_Nm[i]);
    out.at_bound.push_back(q[k] <= out.lower_rad[k] + 1e-9 || q[k] >= out.upper_rad[k] - 1e-9);
    if (std::fabs(tau_Nm[i]) > kGravityNeutralTolerance_Nm) out.not_neutral.push_back(i);
  }
  r.shc_limit_Nm = shc_limits_about(r.tau_g_Nm, options.actuator, &out.limit_capped);
  return out;
}

}  // namespace airec::host
