// Gravity samples of an arm the fit is not told about (tests and the fit benchmark): a MuJoCo arm built with
// every link's mass and centre of mass off the URDF's (sim::MassPerturbation), its exact gravity torques,
// plus per joint the Coulomb friction the approach direction loads, an offset and Gaussian noise. What `calib
// capture` measures on a real arm, without the servo loop (the capture's own tests cover that).
#pragma once

#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "airec/sim/mujoco_plant.hpp"
#include "calibration/gravity_samples.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::testing {

struct SyntheticGravityOptions {
  std::string mjcf_path = std::string(AIREC_MODELS_DIR) + "/leader_arm.xml";
  std::uint64_t perturbation_seed = 3;
  int poses = 200;  // each approached from both directions: 2 samples
  std::uint64_t pose_seed = 1;
  double noise_Nm = 0.01;
  double friction_Nm = 0.08;    // models/leader_arm.xml's frictionloss
  double max_offset_Nm = 0.02;  // per joint, uniform, from perturbation_seed
  double limit_margin_rad = 0.15;
};

inline host::UrdfArm load_test_arm(const std::string& urdf_path) {
  const host::UrdfLoadResult r = host::load_urdf_arm_file(urdf_path);
  if (!r.ok) throw std::runtime_error(r.error);
  return r.arm;
}

inline host::GravitySampleSet synthetic_gravity_samples(const host::UrdfArm& arm,
                                                        const SyntheticGravityOptions& o) {
  sim::MujocoPlantConfig config;
  config.mjcf_path = o.mjcf_path;
  config.actuator_names.clear();  // the plant's ports are not used here
  config.mass_perturbation.seed = o.perturbation_seed;
  sim::MujocoArmPlant plant(config);
  std::mt19937_64 rng(o.pose_seed);
  std::normal_distribution<double> noise(0.0, o.noise_Nm);
  const std::size_t n = arm.joint_names.size();
  std::vector<double> offset_Nm(n);
  std::mt19937_64 offset_rng(o.perturbation_seed);
  for (double& v : offset_Nm)
    v = std::uniform_real_distribution<double>(-o.max_offset_Nm, o.max_offset_Nm)(offset_rng);
  host::GravitySampleSet set;
  set.joint_names = arm.joint_names;
  for (int p = 0; p < o.poses; ++p) {
    std::vector<double> q(n);
    std::vector<sim::JointAngle> posture;
    for (std::size_t j = 0; j < n; ++j) {
      const auto& spec = arm.model.joints[j];
      q[j] = std::uniform_real_distribution<double>(spec.lower_rad + o.limit_margin_rad,
                                                    spec.upper_rad - o.limit_margin_rad)(rng);
      posture.push_back({arm.joint_names[j], q[j]});
    }
    plant.set_posture(posture);
    const Eigen::VectorXd tau_g = plant.gravity_torque_Nm();
    for (const int direction : {1, -1}) {
      host::GravitySample s;
      s.pose = p;
      s.direction = direction;
      s.q_rad = q;
      for (std::size_t j = 0; j < n; ++j)
        s.tau_Nm.push_back(tau_g[plant.dof_of_joint(arm.joint_names[j])] + offset_Nm[j] +
                           direction * o.friction_Nm + noise(rng));
      set.samples.push_back(std::move(s));
    }
  }
  return set;
}

}  // namespace airec::testing
