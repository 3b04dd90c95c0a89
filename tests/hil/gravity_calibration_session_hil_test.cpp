// HAL-in-the-loop: the simulated leader (LeaderSession, as `airec sim teleop --calib` runs it) boots the
// leader firmware from a blob with a gravity calibration's parameters, neutral posture and SHC limits instead
// of the URDF's; a calibration made for the other leader is refused before anything boots.
#include <gtest/gtest.h>

#include <stdexcept>

#include "calibration/neutral_posture_solver.hpp"
#include "gravity_calibration_support.hpp"
#include "sim/leader_session.hpp"

namespace airec::host {
namespace {

const std::string kLeft = std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf";
const std::string kRight = std::string(AIREC_MODELS_DIR) + "/leader_arm_right.urdf";

TEST(GravityCalibrationSession, TheLeaderBootsWithTheCalibration) {
  const UrdfArm arm = testing::load_test_arm(kLeft);
  GravityCalibration c = testing::nominal_gravity_calibration(arm, 1.25);
  NeutralSolveOptions n;
  n.preferred_rad.assign(kWorkPosture_rad.begin(), kWorkPosture_rad.end());
  c.neutral = solve_neutral_posture(arm, c, n).result;
  LeaderSessionOptions o;
  o.gravity_calibration = c;
  LeaderSession session(o);
  session.run_ticks(50);
  const auto& booted = session.core_config();
  ASSERT_EQ(booted.gravity_parameters.link_count, 8);
  for (std::size_t k = 0; k < 8; ++k) {
    EXPECT_FLOAT_EQ(booted.gravity_parameters.links[k].mass_kg,
                    static_cast<float>(c.gravity.links[k].mass_kg));
    EXPECT_FLOAT_EQ(booted.shc.neutral_rad[static_cast<int>(k)], static_cast<float>(c.neutral->q_rad[k]));
    EXPECT_FLOAT_EQ(session.limit_Nm(static_cast<int>(k)), static_cast<float>(c.neutral->shc_limit_Nm[k]));
  }
  // Without a calibration: the URDF's masses and the working posture.
  LeaderSession nominal;
  EXPECT_FLOAT_EQ(nominal.core_config().gravity_parameters.links[2].mass_kg,
                  static_cast<float>(arm.model.joints[2].link_mass_kg));
  EXPECT_FLOAT_EQ(nominal.core_config().shc.neutral_rad[3], static_cast<float>(kWorkPosture_rad[3]));
}

TEST(GravityCalibrationSession, AnotherLeadersCalibrationIsRefused) {
  LeaderSessionOptions o;
  o.gravity_calibration = testing::nominal_gravity_calibration(testing::load_test_arm(kRight));
  EXPECT_THROW(LeaderSession session(o), std::runtime_error);  // the left leader, the right one's file
  o.arm = link::Arm::kRight;
  EXPECT_NO_THROW(LeaderSession session(o));
}

}  // namespace
}  // namespace airec::host
