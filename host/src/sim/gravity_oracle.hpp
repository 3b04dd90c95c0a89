// The "identified" gravity parameters a perfect calibration would find, for the homing experiment and its
// tests until the Ceres fit (`airec calib fit`) supplies real ones: a linear least-squares fit of the core's
// regressor, tau_g = Y(q) theta (common/include/airec/core/gravity_model.hpp), to the simulated arm's exact
// gravity torques (MujocoArmPlant::gravity_torque_Nm, the perturbed arm's truth) at random postures. The
// stacked regressor has fewer independent columns than theta has entries (a link's first moment along its
// own joint axis, the base link's mass, ... never reach a joint torque), so the fit is the solution nearest
// the URDF's values: theta = theta_urdf + pinv(Y) (tau - Y theta_urdf). No noise, no friction: the best any
// fit of this model can do, which is what makes it an oracle.
#pragma once

#include <cstdint>
#include <string>

#include "airec/core/gravity_model.hpp"
#include "airec/sim/mujoco_plant.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {

struct GravityOracleOptions {
  int posture_count = 200;  // each gives one row per joint
  std::uint64_t seed = 1;   // of the postures, uniform within each joint's limits
  double limit_margin_rad = 0.05;
  // Singular values below this fraction of the largest are the null space (left at the URDF's values).
  double relative_rank_tolerance = 1e-9;
};

struct GravityOracleResult {
  core::GravityParameters<double> parameters{};
  int rank = 0;  // of the stacked regressor (of 4 per link)
  int parameter_count = 0;
  double residual_rms_Nm = 0.0;       // on the fitted postures (0 up to rounding if the model fits the plant)
  double urdf_residual_rms_Nm = 0.0;  // of the URDF's parameters on the same postures: what there was to fix
};

// arm: the URDF chain the parameters are for (its joint names must be the plant's). plant: the arm as built;
// only its gravity torques are used, at postures set on a scratch copy (the plant passed in is not moved).
// Joints of the plant outside the chain (the gripper trigger) stay at 0, where the URDF lumps them.
// Throws std::invalid_argument if a chain joint is missing from the plant.
GravityOracleResult fit_oracle_gravity(const UrdfArm& arm, const sim::MujocoPlantConfig& plant_config,
                                       const GravityOracleOptions& options = {});

}  // namespace airec::host
