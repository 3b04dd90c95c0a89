#include "sim/gravity_oracle.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "airec/core/kinematics.hpp"

namespace airec::host {
namespace {

Eigen::VectorXd to_theta(const core::GravityParameters<double>& p) {
  Eigen::VectorXd theta(p.link_count * core::kGravityParametersPerLink);
  for (int j = 0; j < p.link_count; ++j) {
    const auto& link = p.links[static_cast<std::size_t>(j)];
    theta[4 * j] = link.mass_kg;
    theta.segment<3>(4 * j + 1) = link.first_moment_kg_m;
  }
  return theta;
}

core::GravityParameters<double> from_theta(const Eigen::VectorXd& theta, int link_count) {
  core::GravityParameters<double> p;
  p.link_count = link_count;
  for (int j = 0; j < link_count; ++j) {
    auto& link = p.links[static_cast<std::size_t>(j)];
    link.mass_kg = theta[4 * j];
    link.first_moment_kg_m = theta.segment<3>(4 * j + 1);
  }
  return p;
}

}  // namespace

GravityOracleResult fit_oracle_gravity(const UrdfArm& arm, const sim::MujocoPlantConfig& plant_config,
                                       const GravityOracleOptions& options) {
  core::ArmModel<double> model = arm.model;
  if (core::validate_and_normalise(model) != core::Status::kOk)
    throw std::invalid_argument("fit_oracle_gravity: the URDF arm model is invalid");
  core::GravityModel<double> gravity;
  if (gravity.configure(model) != core::Status::kOk)
    throw std::invalid_argument("fit_oracle_gravity: the gravity model refused the arm");
  const int n = model.joint_count;
  const int columns = n * core::kGravityParametersPerLink;

  sim::MujocoArmPlant plant(plant_config);
  std::vector<int> dof(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) dof[static_cast<std::size_t>(i)] = plant.dof_of_joint(arm.joint_names.at(i));

  Eigen::MatrixXd y_stacked(n * options.posture_count, columns);
  Eigen::VectorXd tau_stacked(n * options.posture_count);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<sim::JointAngle> posture(static_cast<std::size_t>(n));
  core::GravityRegressor<double> y;
  core::ChainPose<double> pose;
  for (int s = 0; s < options.posture_count; ++s) {
    core::JointVec<double> q = core::JointVec<double>::Zero();
    for (int i = 0; i < n; ++i) {
      const auto& joint = model.joints[static_cast<std::size_t>(i)];
      const double lo = joint.lower_rad + options.limit_margin_rad;
      const double hi = joint.upper_rad - options.limit_margin_rad;
      q[i] = lo + (hi - lo) * unit(rng);
      posture[static_cast<std::size_t>(i)] = {arm.joint_names[static_cast<std::size_t>(i)], q[i]};
    }
    plant.set_posture(posture);
    const Eigen::VectorXd tau = plant.gravity_torque_Nm();
    core::compute_chain_pose(model, q, pose);
    gravity.regressor(pose, y);
    y_stacked.block(s * n, 0, n, columns) = y.topLeftCorner(n, columns);
    for (int i = 0; i < n; ++i) tau_stacked[s * n + i] = tau[dof[static_cast<std::size_t>(i)]];
  }

  const Eigen::VectorXd theta_urdf = to_theta(gravity.parameters());
  const Eigen::VectorXd urdf_residual = tau_stacked - y_stacked * theta_urdf;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(y_stacked, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(options.relative_rank_tolerance);
  // Minimum-norm correction: nothing moves along the directions the torques cannot see.
  const Eigen::VectorXd theta = theta_urdf + svd.solve(urdf_residual);

  GravityOracleResult r;
  r.parameters = from_theta(theta, n);
  r.rank = static_cast<int>(svd.rank());
  r.parameter_count = columns;
  const double rows = static_cast<double>(tau_stacked.size());
  r.residual_rms_Nm = std::sqrt((tau_stacked - y_stacked * theta).squaredNorm() / rows);
  r.urdf_residual_rms_Nm = std::sqrt(urdf_residual.squaredNorm() / rows);
  return r;
}

}  // namespace airec::host
