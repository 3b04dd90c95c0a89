// The MuJoCo plant: loading and port mapping, gravity (falls without torque, held by exactly the gravity
// torque), the actuator's limits, current kinematics after a step, determinism. The tests drive the ports
// with torques they compute themselves; no servo model is involved.
#include "airec/sim/mujoco_plant.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace airec::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A posture with the upper arm raised forward and the elbow bent, well inside every limit, where gravity
// loads the shoulder and elbow far above the joints' 0.08 N.m friction.
const std::vector<JointAngle> kRaisedPosture = {
    {"joint1", -0.9}, {"joint2", 0.2},  {"joint3", 0.3}, {"joint4", -1.0},
    {"joint5", 0.2},  {"joint6", -0.4}, {"joint7", 0.1}, {"joint8", 0.1},
};

std::vector<double> positions(const MujocoArmPlant& plant) {
  const auto q = plant.joint_positions_rad();
  return {q.begin(), q.end()};
}

double max_abs_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

std::string write_temp_file(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

template <typename F>
std::string load_error_message(F&& make_config) {
  try {
    MujocoArmPlant plant(make_config());
  } catch (const PlantLoadError& e) {
    return e.what();
  }
  return "";
}

TEST(MujocoPlant, LoadsTheLeaderWithOnePortPerActuator) {
  MujocoArmPlant plant;
  ASSERT_EQ(plant.motors().size(), 9u);
  EXPECT_DOUBLE_EQ(plant.timestep_s(), 0.001);
  EXPECT_EQ(plant.dof_count(), 9);
  EXPECT_DOUBLE_EQ(plant.time_s(), 0.0);
  plant.set_posture(kRaisedPosture);
  const std::vector<std::string> names = leader_actuator_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const int dof = plant.dof_of_joint(names[i]);
    EXPECT_EQ(plant.motors()[i].position_rad, plant.joint_positions_rad()[static_cast<std::size_t>(dof)])
        << names[i];
  }
}

TEST(MujocoPlant, EachPortDrivesItsOwnJointWithTheActuatorsSign) {
  const std::vector<std::string> names = leader_actuator_names();
  for (std::size_t k = 0; k < names.size(); ++k) {
    MujocoArmPlant plant;  // hanging at rest: gravity torque about 0.01 N.m at most
    plant.motors()[k].torque_command_Nm = 0.3;
    for (int i = 0; i < 20; ++i) plant.step();
    const auto dq = plant.joint_velocities_rad_s();
    const std::size_t driven = static_cast<std::size_t>(plant.dof_of_joint(names[k]));
    EXPECT_GT(dq[driven], 0.0) << names[k] << " did not turn the positive way";
    // Other joints move through the coupling of the chain, but less than the driven one.
    for (std::size_t j = 0; j < dq.size(); ++j) {
      if (j != driven) {
        EXPECT_LT(std::abs(dq[j]), std::abs(dq[driven])) << names[k] << " moved dof " << j << " more";
      }
    }
    EXPECT_DOUBLE_EQ(plant.motors()[k].velocity_rad_s, dq[driven]);
  }
}

TEST(MujocoPlant, LoadErrorsSayWhichFileAndWhy) {
  const std::string missing = load_error_message([] {
    MujocoPlantConfig c;
    c.mjcf_path = "/nonexistent/arm.xml";
    return c;
  });
  EXPECT_NE(missing.find("/nonexistent/arm.xml"), std::string::npos) << missing;

  const std::string broken_path =
      write_temp_file("airec_broken_arm.xml", "<mujoco><worldbody><body></mujoco>");
  const std::string broken = load_error_message([&] {
    MujocoPlantConfig c;
    c.mjcf_path = broken_path;
    return c;
  });
  EXPECT_NE(broken.find("MuJoCo could not load"), std::string::npos) << broken;
  EXPECT_NE(broken.find(broken_path), std::string::npos) << broken;
  std::printf("  MuJoCo's message for a broken file: %s\n", broken.c_str());

  const std::string no_actuator = load_error_message([] {
    MujocoPlantConfig c;
    c.actuator_names.push_back("joint9");
    return c;
  });
  EXPECT_NE(no_actuator.find("joint9"), std::string::npos) << no_actuator;

  const std::string no_site = load_error_message([] {
    MujocoPlantConfig c;
    c.end_effector_site = "tcp";
    return c;
  });
  EXPECT_NE(no_site.find("tcp"), std::string::npos) << no_site;

  const std::string position_servo_path = write_temp_file(
      "airec_position_actuator.xml",
      "<mujoco><worldbody><body><joint name='j' type='hinge'/><geom size='0.1'/><site name='ee_site'/></body>"
      "</worldbody><actuator><position name='j' joint='j' kp='5'/></actuator></mujoco>");
  const std::string not_motor = load_error_message([&] {
    MujocoPlantConfig c;
    c.mjcf_path = position_servo_path;
    c.actuator_names = {"j"};
    return c;
  });
  EXPECT_NE(not_motor.find("not a <motor>"), std::string::npos) << not_motor;
}

// A scene's loose object (a free joint) is allowed after the robot's joints: the follower robot with its box.
// The ports read their joints through qpos at the joint's dof, so that index must still hold for every
// hinge and slide; the box falls under gravity while the arm's ports see their own joints.
TEST(MujocoPlant, LoadsTheFollowerRobotSceneWithItsLooseObject) {
  MujocoPlantConfig c;
  c.mjcf_path = std::string(AIREC_MODELS_DIR) + "/follower_robot.xml";
  c.actuator_names = {"torso_lift", "left_joint1_a", "left_joint1_b", "left_joint2", "head_pan"};
  c.end_effector_site = "left_ee_site";
  MujocoArmPlant plant(c);
  ASSERT_EQ(plant.motors().size(), 5u);
  const int object_dofs = 6;  // the box's free joint: 7 coordinates, 6 dofs
  EXPECT_EQ(plant.joint_positions_rad().size(), static_cast<std::size_t>(plant.dof_count()) + 1);
  plant.set_posture({{"left_joint2", 0.3}, {"head_pan", -0.2}, {"torso_lift", 0.1}});
  EXPECT_DOUBLE_EQ(plant.motors()[3].position_rad, 0.3);
  EXPECT_DOUBLE_EQ(plant.motors()[4].position_rad, -0.2);
  // The torso's port is its servo's angle: 0.1 m of lift through the ball screw's gear (1 / lever).
  EXPECT_NEAR(plant.motors()[0].position_rad, 0.1 * 104.72, 1e-9);
  EXPECT_DOUBLE_EQ(plant.motors()[1].position_rad, -plant.motors()[2].position_rad) << "the tandem pair";
  for (const char* joint : {"left_joint2", "head_pan", "torso_lift"})
    EXPECT_LT(plant.dof_of_joint(joint), plant.dof_count() - object_dofs) << joint << ": before the object";
  EXPECT_DOUBLE_EQ(plant.joint_positions_rad()[static_cast<std::size_t>(plant.dof_of_joint("left_joint2"))],
                   0.3);
  for (int i = 0; i < 50; ++i) plant.step();  // the box settles on the table; nothing blows up
  for (const double q : plant.joint_positions_rad()) EXPECT_TRUE(std::isfinite(q));
}

TEST(MujocoPlant, RefusesAHingeAfterAFreeJointAndAMotorOnAFreeJoint) {
  const std::string object_first = write_temp_file(
      "airec_object_first.xml",
      "<mujoco><worldbody><body name='box'><freejoint name='box_free'/><geom size='0.1'/></body>"
      "<body><joint name='j' type='hinge'/><geom size='0.1'/><site name='ee_site'/></body></worldbody>"
      "<actuator><motor name='j' joint='j'/></actuator></mujoco>");
  const std::string misaligned = load_error_message([&] {
    MujocoPlantConfig c;
    c.mjcf_path = object_first;
    c.actuator_names = {"j"};
    return c;
  });
  EXPECT_NE(misaligned.find("'j' comes after a free or ball joint"), std::string::npos) << misaligned;

  const std::string motor_on_free = write_temp_file(
      "airec_motor_on_free.xml",
      "<mujoco><worldbody><body><joint name='j' type='hinge'/><geom size='0.1'/><site name='ee_site'/></body>"
      "<body name='box'><freejoint name='box_free'/><geom size='0.1'/></body></worldbody>"
      "<actuator><motor name='push' joint='box_free'/></actuator></mujoco>");
  const std::string loose_motor = load_error_message([&] {
    MujocoPlantConfig c;
    c.mjcf_path = motor_on_free;
    c.actuator_names = {"push"};
    return c;
  });
  EXPECT_NE(loose_motor.find("not a hinge or slide joint"), std::string::npos) << loose_motor;
}

TEST(MujocoPlant, SetPostureRefusesUnknownJointsAndUnreachableAngles) {
  MujocoArmPlant plant;
  EXPECT_THROW(plant.set_posture({{"elbow", 0.1}}), std::invalid_argument);
  EXPECT_THROW(plant.set_posture({{"joint4", 0.5}}), std::out_of_range);  // joint4 stops at 0.1
  EXPECT_THROW(plant.set_posture({{"joint1", kNaN}}), std::out_of_range);
  plant.set_posture({{"joint4", -0.5}});
  EXPECT_DOUBLE_EQ(plant.joint_positions_rad()[static_cast<std::size_t>(plant.dof_of_joint("joint4"))], -0.5);
}

TEST(MujocoPlant, WithoutTorqueTheArmFallsTowardTheHangingPosture) {
  MujocoArmPlant plant;
  plant.set_posture(kRaisedPosture);
  const std::vector<double> raised = positions(plant);
  const double z_raised = plant.end_effector_position_m().z();
  const double shoulder_gravity_Nm = plant.gravity_torque_Nm()[plant.dof_of_joint("joint1")];
  // Friction alone (0.08 N.m) must not be able to hold the arm, or this test would prove nothing.
  ASSERT_GT(std::abs(shoulder_gravity_Nm), 0.3);
  for (int i = 0; i < 3000; ++i) plant.step();
  const std::vector<double> after = positions(plant);
  const double z_after = plant.end_effector_position_m().z();
  std::printf("  shoulder gravity %.3f N.m; joint1 %.3f -> %.3f rad; hand z %.4f -> %.4f m\n",
              shoulder_gravity_Nm, raised[0], after[0], z_raised, z_after);
  EXPECT_LT(std::abs(after[0]), 0.5 * std::abs(raised[0]));  // the shoulder swung down toward 0
  EXPECT_LT(z_after, z_raised - 0.05);
  // Hanging straight down the hand is at -(sum of the link offsets) = -0.3489 m; it cannot go lower.
  EXPECT_GE(z_after, -0.3490);
}

TEST(MujocoPlant, ExactlyTheGravityTorqueHoldsARaisedPosture) {
  // Holds the raised posture for 1 s with `fraction` of the gravity torque, recomputed each step at the
  // current posture; returns the largest joint drift.
  auto drift_rad = [](double fraction) {
    MujocoArmPlant plant;
    plant.set_posture(kRaisedPosture);
    const std::vector<double> start = positions(plant);
    double worst = 0.0;
    for (int i = 0; i < 1000; ++i) {
      const std::vector<double> tau = plant.port_gravity_torque_Nm();
      for (std::size_t k = 0; k < tau.size(); ++k) plant.motors()[k].torque_command_Nm = fraction * tau[k];
      plant.step();
      worst = std::max(worst, max_abs_difference(positions(plant), start));
    }
    return worst;
  };
  const double exact = drift_rad(1.0), near_miss = drift_rad(0.9), none = drift_rad(0.0);
  std::printf(
      "  drift over 1 s: %.2e rad with the gravity torque, %.2e rad with 90 %% of it, %.3f rad without\n",
      exact, near_miss, none);
  EXPECT_LT(exact, 1e-3);
  // The controls: a 10 % error in the torque (0.13 N.m at the shoulder, above its 0.08 N.m friction) and no
  // torque at all both let the posture go.
  EXPECT_GT(near_miss, 1e-3);
  EXPECT_GT(none, 0.05);
}

TEST(MujocoPlant, GravityQueryLeavesTheLiveStateUntouched) {
  MujocoArmPlant plant;
  plant.set_posture(kRaisedPosture);
  for (int i = 0; i < 100; ++i) plant.step();  // moving: qvel is not zero
  const mjData& d = plant.data();
  const std::vector<double> qvel(d.qvel, d.qvel + plant.dof_count());
  const std::vector<double> bias(d.qfrc_bias, d.qfrc_bias + plant.dof_count());
  const std::vector<double> site(d.site_xpos, d.site_xpos + 3);
  const Eigen::VectorXd tau = plant.gravity_torque_Nm();
  EXPECT_EQ(std::memcmp(qvel.data(), d.qvel, qvel.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(bias.data(), d.qfrc_bias, bias.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(site.data(), d.site_xpos, site.size() * sizeof(double)), 0);
  // And it is gravity alone: the live bias includes the velocity terms, the query does not.
  EXPECT_GT((tau - Eigen::Map<const Eigen::VectorXd>(bias.data(), plant.dof_count())).norm(), 0.0);
}

TEST(MujocoPlant, CommandsBeyondTheCtrlRangeAreClampedAndNonFiniteOnesRefused) {
  MujocoArmPlant over, at_limit, below;
  over.motors()[1].torque_command_Nm = 100.0;
  at_limit.motors()[1].torque_command_Nm = 4.1;  // XM430-W350 stall torque, the MJCF's ctrlrange
  below.motors()[1].torque_command_Nm = 2.0;
  for (int i = 0; i < 10; ++i) {
    over.step();
    at_limit.step();
    below.step();
  }
  EXPECT_EQ(positions(over), positions(at_limit));
  EXPECT_NE(positions(below), positions(at_limit));
  EXPECT_EQ(over.data().ctrl[1], 4.1);
  over.motors()[0].torque_command_Nm = kNaN;
  EXPECT_THROW(over.step(), std::domain_error);
}

TEST(MujocoPlant, KinematicsAndJacobianDescribeTheStateAfterAStep) {
  MujocoArmPlant plant;
  plant.set_posture(kRaisedPosture);
  for (int i = 0; i < 200; ++i) plant.step();  // falling: a stale pose would be a step behind
  const Eigen::Vector3d x = plant.end_effector_position_m();
  const Eigen::Matrix3d r = plant.end_effector_orientation();
  const Eigen::MatrixXd jacobian = plant.end_effector_jacobian();

  // The same posture set directly (no stepping) must give the same pose and Jacobian.
  MujocoArmPlant fresh;
  std::vector<JointAngle> posture;
  // The arm joints only: the trigger may sit a hair below its soft limit after stepping, which set_posture
  // refuses, and the site on link8 does not depend on it.
  std::vector<std::string> names = leader_actuator_names();
  names.pop_back();
  for (const std::string& name : names)
    posture.push_back(
        {name, plant.joint_positions_rad()[static_cast<std::size_t>(plant.dof_of_joint(name))]});
  fresh.set_posture(posture);
  EXPECT_LT((fresh.end_effector_position_m() - x).norm(), 1e-12);
  EXPECT_LT((fresh.end_effector_orientation() - r).norm(), 1e-12);
  EXPECT_LT((fresh.end_effector_jacobian() - jacobian).norm(), 1e-12);

  // The Jacobian's translational rows against central differences of the site position.
  const double h = 1e-6;
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::vector<JointAngle> plus = posture, minus = posture;
    plus[k].angle_rad += h;
    minus[k].angle_rad -= h;
    fresh.set_posture(plus);
    const Eigen::Vector3d xp = fresh.end_effector_position_m();
    fresh.set_posture(minus);
    const Eigen::Vector3d xm = fresh.end_effector_position_m();
    const Eigen::Vector3d numeric = (xp - xm) / (2 * h);
    EXPECT_LT((numeric - jacobian.block<3, 1>(0, plant.dof_of_joint(names[k]))).norm(), 1e-7) << names[k];
  }
}

TEST(MujocoPlant, SameInputsGiveBitIdenticalStates) {
  auto run = [](double amplitude_Nm) {
    auto plant = std::make_unique<MujocoArmPlant>();
    plant->set_posture(kRaisedPosture);
    for (int i = 0; i < 2000; ++i) {
      for (std::size_t k = 0; k < plant->motors().size(); ++k)
        plant->motors()[k].torque_command_Nm = amplitude_Nm * std::sin(0.01 * i + static_cast<double>(k));
      plant->step();
    }
    return plant;
  };
  const auto a = run(0.5), b = run(0.5), c = run(0.5 + 1e-9);
  const int nq = a->dof_count();
  EXPECT_EQ(std::memcmp(a->data().qpos, b->data().qpos, sizeof(double) * static_cast<std::size_t>(nq)), 0);
  EXPECT_EQ(std::memcmp(a->data().qvel, b->data().qvel, sizeof(double) * static_cast<std::size_t>(nq)), 0);
  EXPECT_EQ(a->time_s(), b->time_s());
  // The control: a difference in the ninth digit of the input shows in the state.
  EXPECT_NE(std::memcmp(a->data().qpos, c->data().qpos, sizeof(double) * static_cast<std::size_t>(nq)), 0);
}

TEST(MujocoPlant, ResetReturnsToTheHangingPostureAtRest) {
  MujocoArmPlant plant;
  plant.set_posture(kRaisedPosture);
  for (int i = 0; i < 50; ++i) plant.step();
  plant.reset();
  EXPECT_EQ(plant.time_s(), 0.0);
  for (double q : plant.joint_positions_rad()) EXPECT_EQ(q, 0.0);
  for (double dq : plant.joint_velocities_rad_s()) EXPECT_EQ(dq, 0.0);
  for (const MotorPort& port : plant.motors()) EXPECT_EQ(port.position_rad, 0.0);
}

}  // namespace
}  // namespace airec::sim
