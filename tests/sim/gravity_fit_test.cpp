// The gravity fit (host/src/calibration/gravity_fit.hpp) against an arm it was not told about: MuJoCo's
// leader with every link's mass and centre of mass moved by up to 30 % (sim::MassPerturbation), its exact
// gravity torques plus the two-direction Coulomb friction of its joints, a per-joint offset and Gaussian
// noise. The model must predict held-out poses to within 1.2x the noise floor; without the friction terms it
// must not.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "calibration/gravity_fit.hpp"
#include "model/urdf_arm_loader.hpp"
#include "synthetic_gravity_samples.hpp"

namespace airec::host {
namespace {

constexpr double kNoise_Nm = 0.01;
constexpr double kFriction_Nm = 0.08;  // models/leader_arm.xml's frictionloss

UrdfArm leader_arm() {
  return testing::load_test_arm(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf");
}

// `poses` postures, each approached from both directions, measured on the built arm of `seed`.
GravitySampleSet synthetic_samples(const UrdfArm& arm, std::uint64_t seed, int poses,
                                   std::uint64_t pose_seed) {
  testing::SyntheticGravityOptions o;
  o.perturbation_seed = seed;
  o.poses = poses;
  o.pose_seed = pose_seed;
  o.noise_Nm = kNoise_Nm;
  o.friction_Nm = kFriction_Nm;
  return testing::synthetic_gravity_samples(arm, o);
}

TEST(GravityFit, PredictsHeldOutPosesOfAPerturbedArmWithinTheNoiseFloor) {
  const UrdfArm arm = leader_arm();
  const GravitySampleSet train = synthetic_samples(arm, 3, 200, 1);
  const GravitySampleSet held_out = synthetic_samples(arm, 3, 100, 2);
  const GravityFitResult fit = fit_gravity(arm, train, {});
  ASSERT_TRUE(fit.ok) << fit.error;
  EXPECT_NEAR(fit.noise_sigma_Nm, kNoise_Nm, 0.2 * kNoise_Nm);
  const std::vector<JointValidation> v = validate_gravity(arm, fit.calibration, held_out);
  double worst_nominal = 0.0;
  for (const JointValidation& j : v) {
    EXPECT_LE(j.rms_error_Nm, 1.2 * kNoise_Nm) << j.joint;
    worst_nominal = std::max(worst_nominal, j.nominal_rms_error_Nm);
  }
  // The URDF's model on the same arm is far off: what the calibration is for.
  EXPECT_GT(worst_nominal, 5.0 * kNoise_Nm);
  for (std::size_t j = 0; j < v.size(); ++j)
    EXPECT_NEAR(fit.calibration.joints[j].coulomb_Nm, kFriction_Nm, 0.01) << v[j].joint;
}

TEST(GravityFit, WithoutTheTwoDirectionFrictionTermsItIsVisiblyWorse) {
  const UrdfArm arm = leader_arm();
  const GravitySampleSet train = synthetic_samples(arm, 3, 200, 1);
  const GravitySampleSet held_out = synthetic_samples(arm, 3, 100, 2);
  GravityFitOptions no_friction;
  no_friction.fit_friction = false;
  const GravityFitResult fit = fit_gravity(arm, train, no_friction);
  ASSERT_TRUE(fit.ok) << fit.error;
  for (const JointValidation& j : validate_gravity(arm, fit.calibration, held_out))
    EXPECT_GT(j.rms_error_Nm, 3.0 * kNoise_Nm) << j.joint << ": friction unmodelled should show";
}

TEST(GravityFit, RefusesDataThatCannotIdentifyTheParametersAndSaysWhich) {
  const UrdfArm arm = leader_arm();
  const GravityFitResult few = fit_gravity(arm, synthetic_samples(arm, 3, 1, 1), {});
  EXPECT_FALSE(few.ok);
  EXPECT_NE(few.error.find("not identified: "), std::string::npos) << few.error;
  EXPECT_NE(few.error.find("too few or degenerate poses"), std::string::npos) << few.error;
  // Many poses, but only joint 2 moves: degenerate.
  GravitySampleSet flat = synthetic_samples(arm, 3, 60, 1);
  for (auto& s : flat.samples)
    for (std::size_t j = 0; j < s.q_rad.size(); ++j)
      if (j != 1) s.q_rad[j] = 0.0;
  const GravityFitResult degenerate = fit_gravity(arm, flat, {});
  EXPECT_FALSE(degenerate.ok);
  EXPECT_FALSE(degenerate.identifiability.missing.empty());
  // One direction only: no friction.
  GravitySampleSet up = synthetic_samples(arm, 3, 60, 1);
  std::erase_if(up.samples, [](const GravitySample& s) { return s.direction < 0; });
  const GravityFitResult one_way = fit_gravity(arm, up, {});
  EXPECT_FALSE(one_way.ok);
  EXPECT_NE(one_way.error.find("--no-friction"), std::string::npos) << one_way.error;
}

TEST(GravityFit, ReportsTheCombinationsNoPoseCanSeeAndKeepsThemAtThePrior) {
  const UrdfArm arm = leader_arm();
  const GravityFitResult fit = fit_gravity(arm, synthetic_samples(arm, 3, 200, 1), {});
  ASSERT_TRUE(fit.ok) << fit.error;
  const IdentifiabilityReport& id = fit.identifiability;
  EXPECT_EQ(id.rank, id.structural_rank);
  EXPECT_LT(id.rank, static_cast<int>(id.parameter_names.size()))
      << "a serial arm's gravity has a null space";
  EXPECT_FALSE(id.null_combinations.empty());
  EXPECT_GT(id.condition_number, 1.0);
  // Link 1's mass is never seen (it hangs from the base); its fitted value is the URDF's, its deviation the
  // prior's width.
  const IdentifiedParameter& m1 = fit.calibration.report.parameters[0];
  EXPECT_EQ(m1.name, "m1");
  EXPECT_FALSE(m1.identifiable);
  EXPECT_NEAR(m1.value, arm.model.joints[0].link_mass_kg, 1e-6);
}

}  // namespace
}  // namespace airec::host
