// HAL-in-the-loop: what a wrong gravity model does to Soft Homing Control
// (host/src/sim/homing_experiment.hpp, docs/calibration.md "Does it matter? (simulation)"). The leader
// firmware on the simulated arm as built (masses and centres of mass off the URDF's by a seed) with the
// URDF's nominal gravity model in its blob and with the oracle's (the exact least-squares fit,
// host/src/sim/gravity_oracle.hpp): the oracle's arm homes closer to its neutral posture and pulls
// symmetrically.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "sim/gravity_oracle.hpp"
#include "sim/homing_experiment.hpp"
#include "sim/leader_session.hpp"

namespace airec::test {
namespace {

host::UrdfArm leader_arm() {
  const host::UrdfLoadResult loaded =
      host::load_urdf_arm_file(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf");
  if (!loaded.ok) throw std::runtime_error(loaded.error);
  return loaded.arm;
}

core::GravityParameters<double> oracle_for(const sim::MassPerturbation& perturbation) {
  sim::MujocoPlantConfig plant;
  plant.mass_perturbation = perturbation;
  return host::fit_oracle_gravity(leader_arm(), plant).parameters;
}

TEST(HomingHil, TheSessionBootsWithTheGivenGravityParametersNeutralPostureAndBuiltArm) {
  host::LeaderSessionOptions o;
  o.mass_perturbation.seed = 3;
  core::GravityParameters<double> p = oracle_for(o.mass_perturbation);
  o.gravity_parameters = p;
  std::array<double, 8> neutral = host::kWorkPosture_rad;
  neutral[3] = -1.0;
  o.neutral_rad = neutral;
  o.start_rad = neutral;
  host::LeaderSession session(o);
  EXPECT_EQ(host::HomingExperimentOptions{}.neutral_rad, host::kWorkPosture_rad);  // the header's copy
  const auto& booted = session.core_config();
  for (std::size_t k = 0; k < 8; ++k) {
    EXPECT_FLOAT_EQ(booted.gravity_parameters.links[k].mass_kg, static_cast<float>(p.links[k].mass_kg));
    EXPECT_FLOAT_EQ(booted.shc.neutral_rad[static_cast<int>(k)], static_cast<float>(neutral[k]));
  }
  EXPECT_NE(booted.gravity_parameters.links[2].mass_kg,
            core::GravityParameters<float>::from_model(session.model()).links[2].mass_kg);
  // The plant is the arm as built: the gravity torques of a plant built with the same perturbation, not those
  // of the arm as drawn, at the same posture.
  std::vector<sim::JointAngle> posture;
  for (int i = 0; i < 8; ++i)
    posture.push_back(
        {"joint" + std::to_string(i + 1), session.joint_positions_rad()[static_cast<std::size_t>(i)]});
  posture.push_back({"gripper_trigger", session.trigger_position_rad()});
  sim::MujocoPlantConfig c;
  c.mass_perturbation = o.mass_perturbation;
  sim::MujocoArmPlant built(c);
  sim::MujocoArmPlant drawn;
  built.set_posture(posture);
  drawn.set_posture(posture);
  const Eigen::VectorXd tau_g = session.plant().gravity_torque_Nm();
  EXPECT_LT((tau_g - built.gravity_torque_Nm()).norm(), 1e-12);
  EXPECT_GT((tau_g - drawn.gravity_torque_Nm()).norm(), 0.01);
}

TEST(HomingHil, OnAPerturbedArmTheOracleModelHomesCloserAndPullsMoreSymmetricallyThanTheUrdf) {
  host::HomingExperimentOptions o;
  o.mass_perturbation.seed = 1;
  const host::HomingResult urdf = host::measure_homing(o, std::nullopt);
  const host::HomingResult oracle = host::measure_homing(o, oracle_for(o.mass_perturbation));
  std::fputs(host::homing_table({{"URDF (nominal)", urdf}, {"oracle", oracle}}).c_str(), stdout);
  std::printf("  mean homing error oracle / URDF %.2f, offset %.2f, mean asymmetry %.3f\n",
              oracle.mean_error_rad / urdf.mean_error_rad, oracle.mean_offset_rad / urdf.mean_offset_rad,
              oracle.mean_asymmetry / urdf.mean_asymmetry);
  // The URDF model is wrong enough to matter: its pull is visibly lopsided somewhere.
  EXPECT_GT(urdf.worst_asymmetry, 0.1);
  EXPECT_GT(urdf.mean_error_rad, 0.003);
  // Measured 2026-12-22 (seed 1, 3 pairs of starts, 30 s): mean error 5.7 -> 1.4 mrad (x 0.25), offset
  // 5.3 -> 0.7 mrad (x 0.13), mean asymmetry 0.056 -> 0.003 (x 0.05). Asserted with margin.
  EXPECT_LT(oracle.mean_error_rad, 0.5 * urdf.mean_error_rad);
  EXPECT_LT(oracle.mean_offset_rad, 0.4 * urdf.mean_offset_rad);
  EXPECT_LT(oracle.mean_asymmetry, 0.2 * urdf.mean_asymmetry);
  EXPECT_LT(oracle.worst_asymmetry, 0.03);  // what is left: the Goal Current's 4.8 mN.m LSB against 2 L
  // And the pull is the SHC limit L on each side whichever the model (the band is what the hand feels).
  for (const auto& j : oracle.joints) {
    EXPECT_LT(j.pull_plus_Nm, 0.0);
    EXPECT_GT(j.pull_minus_Nm, 0.0);
  }
}

TEST(HomingHil, WithoutFeedForwardEachModelsGravityNeutralPostureHomesCloserWithTheOracle) {
  // The paper's setting: feed-forward off, qn gravity neutral, here each model's own one near the hanging
  // posture. The URDF's "neutral" is not neutral on the arm as built, so SHC's band is off centre there.
  host::HomingExperimentOptions o;
  o.mass_perturbation.seed = 1;
  o.gravity_feedforward = false;
  o.model_gravity_neutral = true;
  o.neutral_rad = {};  // preferred: hanging
  const core::GravityParameters<double> oracle_parameters = oracle_for(o.mass_perturbation);
  double oracle_left_Nm = 1.0, urdf_left_Nm = 1.0;
  host::gravity_neutral_posture(oracle_parameters, o.neutral_rad, 1e-4, 0.02, &oracle_left_Nm);
  host::gravity_neutral_posture(host::leader_urdf_gravity_parameters(), o.neutral_rad, 1e-4, 0.02,
                                &urdf_left_Nm);
  // The solver's posture is gravity neutral for its model, to 1 mN.m (a fifth of one Goal Current LSB).
  EXPECT_LT(oracle_left_Nm, 1e-3);
  EXPECT_LT(urdf_left_Nm, 1e-3);
  const host::HomingResult urdf = host::measure_homing(o, std::nullopt);
  const host::HomingResult oracle = host::measure_homing(o, oracle_parameters);
  std::fputs(host::homing_table({{"URDF (nominal)", urdf}, {"oracle", oracle}}).c_str(), stdout);
  std::printf("  mean homing error oracle / URDF %.2f, offset %.2f, mean asymmetry %.3f\n",
              oracle.mean_error_rad / urdf.mean_error_rad, oracle.mean_offset_rad / urdf.mean_offset_rad,
              oracle.mean_asymmetry / urdf.mean_asymmetry);
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_LT(std::fabs(oracle.neutral_gravity_error_Nm[i]), 1e-4) << "the oracle's qn is the arm's neutral";
  // Measured 2026-12-22 (seed 1, 3 pairs of starts, 30 s): mean error 2.9 -> 1.1 mrad (x 0.36), offset
  // 2.7 -> 0.2 mrad (x 0.08), mean asymmetry 0.035 -> 0.0003 (x 0.01). Asserted with margin.
  EXPECT_LT(oracle.mean_error_rad, 0.6 * urdf.mean_error_rad);
  EXPECT_LT(oracle.mean_offset_rad, 0.3 * urdf.mean_offset_rad);
  EXPECT_LT(oracle.mean_asymmetry, 0.2 * urdf.mean_asymmetry);
}

TEST(HomingHil, OnTheArmAsDrawnTheUrdfModelPullsSymmetrically) {
  // The control: the asymmetry measures the gravity model's error, not something of the rig's.
  host::HomingExperimentOptions o;
  o.mass_perturbation.seed = 0;
  o.start_pairs = 1;
  o.settle_s = 1.0;
  const host::HomingResult urdf = host::measure_homing(o, std::nullopt);
  std::printf("  as drawn: URDF model's mean asymmetry %.4f (worst %.4f)\n", urdf.mean_asymmetry,
              urdf.worst_asymmetry);
  EXPECT_LT(urdf.worst_asymmetry, 0.03);
}

}  // namespace
}  // namespace airec::test
