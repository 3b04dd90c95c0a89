// The simulated arm as built (sim::MassPerturbation) and the Present Current reading's noise: what the
// gravity calibration's tests identify against. The perturbation must move the gravity torques (else the
// calibration has nothing to find), stay within its stated bounds, and be the same for the same seed.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <vector>

#include "airec/dxl/control_table.hpp"
#include "airec/sim/mujoco_plant.hpp"
#include "sim/servo_chain.hpp"

namespace airec::sim {
namespace {

const std::vector<JointAngle> kBentPosture = {
    {"joint1", -0.6}, {"joint2", 0.3}, {"joint4", -1.0}, {"joint6", 0.5}};

TEST(BuiltArm, APerturbedArmHasOtherGravityTorquesTheSameForTheSameSeed) {
  MujocoArmPlant drawn;
  MujocoPlantConfig c;
  c.mass_perturbation.seed = 7;
  MujocoArmPlant built(c);
  MujocoArmPlant again(c);
  c.mass_perturbation.seed = 8;
  MujocoArmPlant other(c);
  for (MujocoArmPlant* p : {&drawn, &built, &again, &other}) p->set_posture(kBentPosture);
  const Eigen::VectorXd g0 = drawn.gravity_torque_Nm();
  const Eigen::VectorXd g1 = built.gravity_torque_Nm();
  EXPECT_EQ(g1, again.gravity_torque_Nm());
  EXPECT_GT((g1 - g0).norm(), 0.05 * g0.norm()) << "the perturbation barely moved tau_g";
  EXPECT_GT((other.gravity_torque_Nm() - g1).norm(), 0.02 * g0.norm());
  // Masses within +-30 %, body by body.
  for (int b = 1; b < drawn.model().nbody; ++b) {
    const double m0 = drawn.model().body_mass[b];
    const double m1 = built.model().body_mass[b];
    if (m0 <= 0.0) continue;
    EXPECT_LE(std::fabs(m1 / m0 - 1.0), 0.3 + 1e-12) << "body " << b;
  }
}

TEST(BuiltArm, PresentCurrentScattersByTheConfiguredNoiseWhileTheMotorCurrentStaysExact) {
  host::ServoChainOptions o;
  o.arm = host::ServoChainArm::kLeader;
  o.current_noise_std_lsb = 3.0;
  host::ServoChain chain(o);
  // Torque off: the motor's current is 0, so the reading is the noise alone.
  double sum = 0.0, sum_sq = 0.0;
  const int n = 4000;
  for (int k = 1; k <= n; ++k) {
    chain.advance_to(static_cast<std::uint64_t>(k) * 1'000'000u);
    const double reading = chain.servo(2).register_signed(dxl::xm::kPresentCurrent);
    EXPECT_EQ(chain.servo(2).present_current_lsb(), 0);
    sum += reading;
    sum_sq += reading * reading;
  }
  const double mean = sum / n;
  const double std_dev = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.3);
  EXPECT_NEAR(std_dev, 3.0, 0.3);  // rounding to whole LSB adds 1/12 LSB^2 of variance
}

}  // namespace
}  // namespace airec::sim
