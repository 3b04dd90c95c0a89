// The homing experiment's oracle (host/src/sim/gravity_oracle.hpp): the core's gravity model with the fitted
// parameters must reproduce the perturbed MuJoCo arm's gravity torques at postures it was not fitted on, and
// the URDF's must not (else the experiment compares two equal models).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "airec/core/kinematics.hpp"
#include "sim/gravity_oracle.hpp"

namespace airec::host {
namespace {

UrdfArm leader_arm() {
  const UrdfLoadResult loaded = load_urdf_arm_file(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf");
  if (!loaded.ok) throw std::runtime_error(loaded.error);
  return loaded.arm;
}

// RMS over held-out postures of (model - plant) torque, and of the plant's torque itself.
struct HeldOut {
  double error_rms_Nm = 0.0;
  double torque_rms_Nm = 0.0;
};

HeldOut held_out(const UrdfArm& arm, const sim::MujocoPlantConfig& config,
                 const core::GravityParameters<double>& parameters) {
  core::GravityModel<double> model;
  EXPECT_EQ(model.configure(arm.model), core::Status::kOk);
  EXPECT_EQ(model.set_parameters(parameters), core::Status::kOk);
  sim::MujocoArmPlant plant(config);
  std::mt19937_64 rng(99);  // not the fit's postures
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = arm.model.joint_count;
  double err = 0.0, torque = 0.0;
  const int postures = 50;
  for (int s = 0; s < postures; ++s) {
    core::JointVec<double> q = core::JointVec<double>::Zero();
    std::vector<sim::JointAngle> posture;
    for (int i = 0; i < n; ++i) {
      const auto& j = arm.model.joints[static_cast<std::size_t>(i)];
      q[i] = j.lower_rad + (j.upper_rad - j.lower_rad) * unit(rng);
      posture.push_back({arm.joint_names[static_cast<std::size_t>(i)], q[i]});
    }
    plant.set_posture(posture);
    const Eigen::VectorXd truth = plant.gravity_torque_Nm();
    core::JointVec<double> tau;
    model.torques_Nm(q, tau);
    for (int i = 0; i < n; ++i) {
      const double t = truth[plant.dof_of_joint(arm.joint_names[static_cast<std::size_t>(i)])];
      err += (tau[i] - t) * (tau[i] - t);
      torque += t * t;
    }
  }
  const double rows = postures * n;
  return {std::sqrt(err / rows), std::sqrt(torque / rows)};
}

TEST(GravityOracle, OnThePerturbedArmTheFitPredictsHeldOutPosturesTheUrdfDoesNot) {
  const UrdfArm arm = leader_arm();
  sim::MujocoPlantConfig config;
  config.mass_perturbation.seed = 7;
  const GravityOracleResult fit = fit_oracle_gravity(arm, config);
  const HeldOut oracle = held_out(arm, config, fit.parameters);
  const HeldOut urdf = held_out(arm, config, core::GravityParameters<double>::from_model(arm.model));
  std::printf(
      "  rank %d of %d; fit residual %.2e N.m (URDF %.4f); held-out rms error oracle %.2e, URDF %.4f "
      "N.m (torques %.3f N.m rms)\n",
      fit.rank, fit.parameter_count, fit.residual_rms_Nm, fit.urdf_residual_rms_Nm, oracle.error_rms_Nm,
      urdf.error_rms_Nm, oracle.torque_rms_Nm);
  EXPECT_LT(fit.rank, fit.parameter_count);  // the null space the minimum-norm solution leaves alone
  EXPECT_GT(fit.rank, arm.model.joint_count);
  EXPECT_GT(urdf.error_rms_Nm, 0.03 * urdf.torque_rms_Nm) << "the perturbation did not move tau_g";
  EXPECT_LT(oracle.error_rms_Nm, 1e-6 * urdf.torque_rms_Nm);
  EXPECT_LT(fit.residual_rms_Nm, 1e-6 * fit.urdf_residual_rms_Nm);
}

TEST(GravityOracle, OnTheArmAsDrawnTheFitIsTheUrdf) {
  const UrdfArm arm = leader_arm();
  const GravityOracleResult fit = fit_oracle_gravity(arm, sim::MujocoPlantConfig{});
  const core::GravityParameters<double> urdf = core::GravityParameters<double>::from_model(arm.model);
  EXPECT_LT(fit.urdf_residual_rms_Nm, 1e-6);  // the MJCF and the URDF describe the same arm
  for (int j = 0; j < arm.model.joint_count; ++j) {
    const auto k = static_cast<std::size_t>(j);
    EXPECT_NEAR(fit.parameters.links[k].mass_kg, urdf.links[k].mass_kg, 1e-6) << "link " << j + 1;
    EXPECT_LT((fit.parameters.links[k].first_moment_kg_m - urdf.links[k].first_moment_kg_m).norm(), 1e-6);
  }
}

}  // namespace
}  // namespace airec::host
