// `airec calib capture`'s measuring (calibration/gravity_capture.hpp) on the simulated leader as built
// (perturbed masses, current noise, the MJCF's Coulomb friction), over the same bytes a real adapter carries:
// every row's torque is the arm's true gravity torque there (MuJoCo's, with the perturbed masses) within the
// friction and the noise; the two directions reveal the friction; the rows read back with the URDF's joint
// names; a stop loses no finished row and a resumed run measures only the rest; a silent servo and a joint
// outside its limits are refused with the README's exit statuses.
#include "calibration/gravity_capture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "airec/dxl/control_table.hpp"
#include "calibration/gravity_pose_set.hpp"
#include "calibration/gravity_samples.hpp"
#include "model/urdf_arm_loader.hpp"
#include "sim/servo_chain.hpp"
#include "sim/servo_chain_transport.hpp"

namespace airec::host {
namespace {

// The MJCF's frictionloss (0.08 N.m) plus the averaged noise and the servo's 1-LSB rounding, with room.
constexpr double kTorqueTolerance_Nm = 0.08 + 0.03;

struct Rig {
  UrdfArm urdf;
  std::unique_ptr<ServoChain> chain;
  std::unique_ptr<ServoChainTransport> transport;
  CaptureArm arm;
  PoseSet poses;

  explicit Rig(int pose_count, bool follower = false) {
    const UrdfLoadResult r = load_urdf_arm_file(
        std::string(AIREC_SOURCE_DIR) + (follower ? "/models/follower_arm.urdf" : "/models/leader_arm.urdf"));
    EXPECT_TRUE(r.ok) << r.error;
    urdf = r.arm;
    ServoChainOptions c;
    c.arm = follower ? ServoChainArm::kFollower : ServoChainArm::kLeader;
    c.baud_bps = 4'000'000;
    c.mass_perturbation.seed = 3;
    c.current_noise_std_lsb = 2.0;
    chain = std::make_unique<ServoChain>(c);
    transport = std::make_unique<ServoChainTransport>(*chain, "sim leader");
    arm.joint_names = urdf.joint_names;
    for (int j = 0; j < urdf.model.joint_count; ++j) {
      arm.lower_rad.push_back(urdf.model.joints[static_cast<std::size_t>(j)].lower_rad);
      arm.upper_rad.push_back(urdf.model.joints[static_cast<std::size_t>(j)].upper_rad);
    }
    arm.servos = sim_capture_servos(follower);
    PoseSetOptions o;
    o.pose_count = pose_count;
    poses = choose_gravity_poses(urdf.model, o);
  }

  // The true holding torque per joint at the present posture.
  std::vector<double> truth() const {
    const Eigen::VectorXd g = chain->arm_plant()->gravity_torque_Nm();
    std::vector<double> t;
    for (const auto& name : urdf.joint_names) t.push_back(g(chain->arm_plant()->dof_of_joint(name)));
    return t;
  }
};

TEST(GravityCapture, RowsAreTheTrueGravityWithinFrictionAndNoiseAndTheDirectionsShowTheFriction) {
  Rig rig(12);
  GravityCapture capture(*rig.transport, rig.arm, CaptureSettings{});
  capture.bring_up();
  GravitySampleSet set;
  set.joint_names = rig.urdf.joint_names;
  std::vector<std::vector<double>> truths;
  const CaptureOutcome outcome = capture.run(
      rig.poses.q_rad, {},
      [&](const GravitySample& s) {
        set.samples.push_back(s);
        truths.push_back(rig.truth());
      },
      nullptr, nullptr);
  EXPECT_FALSE(outcome.stopped);
  ASSERT_EQ(outcome.rows_measured, 24);
  const std::size_t n = set.joint_names.size();
  std::vector<double> friction_sum(n, 0.0), load_sq(n, 0.0);
  for (std::size_t r = 0; r < set.samples.size(); ++r) {
    const GravitySample& s = set.samples[r];
    EXPECT_EQ(s.pose, static_cast<int>(r / 2));
    EXPECT_EQ(s.direction, r % 2 == 0 ? 1 : -1);
    for (std::size_t j = 0; j < n; ++j) {
      EXPECT_NEAR(s.tau_Nm[j], truths[r][j], kTorqueTolerance_Nm) << "row " << r << " " << set.joint_names[j];
      // Where the pose asked, within the servo's sag under load (a few ticks) and the approach's offset.
      EXPECT_NEAR(s.q_rad[j], rig.poses.q_rad[static_cast<std::size_t>(s.pose)][j], 0.05);
      friction_sum[j] += s.direction * s.tau_Nm[j];
      load_sq[j] += truths[r][j] * truths[r][j];
    }
  }
  int loaded = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (std::sqrt(load_sq[j] / 24.0) < 0.05) continue;  // a joint gravity barely loads
    ++loaded;
    EXPECT_GT(friction_sum[j] / 12.0, 0.02) << set.joint_names[j] << ": tau(+1) - tau(-1) on average";
  }
  EXPECT_GE(loaded, 4);

  // The CSV reads back with the URDF's joint names.
  std::string csv = gravity_samples_csv(set);
  GravitySampleReadOptions read;
  read.expected_joints = rig.urdf.joint_names;
  const GravitySampleSet back = parse_gravity_samples(csv, "capture.csv", read);
  ASSERT_EQ(back.samples.size(), 24u);
  EXPECT_EQ(back.joint_names, rig.urdf.joint_names);
  EXPECT_NEAR(back.samples[5].tau_Nm[1], set.samples[5].tau_Nm[1], 1e-6);
}

TEST(GravityCapture, TheFollowersTandemShoulderServosTorquesAdd) {
  Rig rig(3, true);
  GravityCapture capture(*rig.transport, rig.arm, CaptureSettings{});
  capture.bring_up();
  int rows = 0;
  capture.run(
      rig.poses.q_rad, {},
      [&](const GravitySample& s) {
        ++rows;
        const std::vector<double> truth = rig.truth();
        // models/follower_arm.xml's frictionloss: 0.2 N.m on the shoulder, 0.1 on joints 2-4, 0.08 beyond.
        for (std::size_t j = 0; j < truth.size(); ++j)
          EXPECT_NEAR(s.tau_Nm[j], truth[j], (j == 0 ? 0.2 : 0.1) + 0.04) << rig.urdf.joint_names[j];
      },
      nullptr, nullptr);
  EXPECT_EQ(rows, 6);
}

TEST(GravityCapture, NoGoalLeavesTheLimitsWhateverIsAsked) {
  Rig rig(2);
  GravityCapture capture(*rig.transport, rig.arm, CaptureSettings{});
  capture.bring_up();
  capture.move_to(std::vector<double>(rig.arm.joint_names.size(), 10.0), nullptr);
  for (std::size_t i = 0; i + 1 < rig.arm.servos.size(); ++i) {  // the joints' servos (the trigger is held)
    const CaptureServo& s = rig.arm.servos[i];
    const auto j = static_cast<std::size_t>(s.joint);
    const double goal =
        core::ticks_to_rad<double>(s.map, rig.chain->servo(i).register_signed(dxl::xm::kGoalPosition));
    EXPECT_LE(goal, rig.arm.upper_rad[j] + 1e-3) << rig.arm.joint_names[j];
    EXPECT_NEAR(capture.commanded_rad()[j], rig.arm.upper_rad[j], 1e-12);
  }
}

TEST(GravityCapture, AServoThatShutsDownIsARuntimeFailureNamingItsHardwareError) {
  Rig rig(2);
  GravityCapture capture(*rig.transport, rig.arm, CaptureSettings{});
  capture.bring_up();
  // A hand holds the arm where it is while joint2 is sent 1.4 rad away: the servo saturates and, after 2 s at
  // its largest current, shuts down on overload (sim::kOverloadTime_ns).
  const auto q = rig.chain->arm_plant()->joint_positions_rad();
  std::vector<double> here(q.begin(), q.end());
  here.back() = std::clamp(here.back(), 0.0, 0.6);  // the trigger resting a hair past its stop
  rig.chain->hold_pose(here);
  std::vector<double> far = capture.commanded_rad();
  far[1] = far[1] > 0.0 ? far[1] - 1.4 : far[1] + 1.4;
  try {
    capture.move_to(far, nullptr);
    capture.move_to(std::vector<double>(capture.commanded_rad().size(), 0.0), nullptr);
    FAIL() << "the overload was not reported";
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.exit_status(), 1);
    const std::string what = e.what();
    EXPECT_NE(what.find("servo ID 2 (joint2) reports a hardware error"), std::string::npos) << what;
    EXPECT_NE(what.find("overload"), std::string::npos) << what;
  }
}

TEST(GravityCapture, AJointThatDoesNotSettleIsARuntimeFailureNamingIt) {
  Rig rig(1);
  CaptureSettings settings;
  settings.settle_timeout_s = 0.5;
  settings.settle_spread_ticks = -1;  // no reading can be this still: every joint keeps "moving"
  GravityCapture capture(*rig.transport, rig.arm, settings);
  capture.bring_up();
  try {
    capture.run(
        rig.poses.q_rad, {}, [](const GravitySample&) {}, nullptr, nullptr);
    FAIL() << "a joint that never settled was not reported";
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.exit_status(), 1);
    const std::string what = e.what();
    EXPECT_NE(what.find("not still within 0.5"), std::string::npos) << what;
    EXPECT_NE(what.find("servo ID 1 (joint1)"), std::string::npos) << what;
  }
}

TEST(GravityCapture, AStopKeepsTheFinishedRowsAndAResumedRunMeasuresOnlyTheRest) {
  Rig rig(3);
  std::atomic<bool> stop{false};
  std::set<std::pair<int, int>> rows;
  {
    GravityCapture capture(*rig.transport, rig.arm, CaptureSettings{});
    capture.bring_up();
    const CaptureOutcome first = capture.run(
        rig.poses.q_rad, {},
        [&](const GravitySample& s) {
          rows.insert({s.pose, s.direction});
          if (rows.size() == 3) stop = true;  // as SIGINT would, right after the third row
        },
        nullptr, &stop);
    EXPECT_TRUE(first.stopped);
    EXPECT_EQ(first.rows_measured, 3);
    // Held where the stop found it: the goals stay inside the limits, the arm does not move on.
    const std::vector<double> held = capture.commanded_rad();
    rig.transport->sleep_ns(500'000'000);
    EXPECT_EQ(capture.commanded_rad(), held);
  }
  GravityCapture resumed(*rig.transport, rig.arm, CaptureSettings{});
  resumed.bring_up();
  std::vector<std::pair<int, int>> second;
  const CaptureOutcome rest = resumed.run(
      rig.poses.q_rad, rows,
      [&](const GravitySample& s) {
        second.push_back({s.pose, s.direction});
      },
      nullptr, nullptr);
  EXPECT_FALSE(rest.stopped);
  EXPECT_EQ(rest.rows_measured, 3);
  for (const auto& row : second) EXPECT_EQ(rows.count(row), 0u) << "row measured twice";
  for (const auto& row : second) rows.insert(row);
  EXPECT_EQ(rows.size(), 6u);
}

TEST(GravityCapture, ASilentServoIsARuntimeFailureNamingIt) {
  Rig rig(2);
  rig.chain->set_connected(3, false);  // ID 4, joint4
  GravityCapture capture(*rig.transport, rig.arm, CaptureSettings{});
  try {
    capture.bring_up();
    FAIL() << "a silent servo was not refused";
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.exit_status(), 1);
    EXPECT_NE(std::string(e.what()).find("servo ID 4 (joint4)"), std::string::npos) << e.what();
  }
}

TEST(GravityCapture, AJointReadingOutsideTheUrdfLimitsIsRefusedBeforeTorqueOn) {
  Rig rig(2);
  // A calibration one radian off on joint4 (range -2.6..0.1): the arm at rest near 0 reads ~+1 rad.
  rig.arm.servos[3].map.zero_ticks -= 652;
  GravityCapture capture(*rig.transport, rig.arm, CaptureSettings{});
  try {
    capture.bring_up();
    FAIL() << "a joint outside its limits was not refused";
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.exit_status(), 2);
    EXPECT_NE(std::string(e.what()).find("outside the URDF's limits"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(rig.chain->servo(3).torque_enabled());
}

}  // namespace
}  // namespace airec::host
