// The follower robot's MJCF (models/follower_robot.xml): it loads, names its joints, actuators and cameras as
// the Dynamixel follower will address them, every servo moves its joint to a position target, and the left
// gripper holds the box while the arm lifts it. The position servo here is a PID on the joint in the test
// (the next step puts sim_hal's servos in position mode on the same <motor> actuators).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

const std::string kRobotPath = std::string(AIREC_MODELS_DIR) + "/follower_robot.xml";

ModelPtr load_robot() {
  std::array<char, 1024> error{};
  ModelPtr m(mj_loadXML(kRobotPath.c_str(), nullptr, error.data(), static_cast<int>(error.size())));
  EXPECT_TRUE(m) << error.data();
  EXPECT_STREQ(error.data(), "") << "MuJoCo warned while loading " << kRobotPath;
  return m;
}

std::vector<std::string> arm_joints(const std::string& side) {
  std::vector<std::string> names;
  for (int i = 1; i <= 8; ++i) names.push_back(side + "_joint" + std::to_string(i));
  names.push_back(side + "_gripper");
  return names;
}

int joint_id(const mjModel* m, const std::string& name) {
  const int j = mj_name2id(m, mjOBJ_JOINT, name.c_str());
  EXPECT_GE(j, 0) << "no joint " << name;
  return j;
}

// A position-mode servo per actuated joint, PID as the Dynamixel's position controller:
// tau = kp e + ki integral(e) - kd dq, shared by the joint's actuators (the tandem's two servos) and clamped
// by MuJoCo to each servo's stall torque. Gains from the joint's own inertia M_jj (mass matrix diagonal,
// armature included) for a natural frequency of 20 rad/s, critically damped, so one rule fits a 0.01 kg m^2
// wrist and the torso's 76 kg; the integral removes the gravity offset within about a second (2026-12-21).
struct PositionServos {
  static constexpr double kOmega_rad_s = 20.0;
  static constexpr double kIntegralRate_per_s = 2.0;
  static constexpr double kGripForce_N = 20.0;

  const mjModel* m;
  std::vector<double> target;    // per joint id
  std::vector<double> integral;  // per joint id

  explicit PositionServos(const mjModel* model)
      : m(model), target(static_cast<std::size_t>(model->njnt), 0.0), integral(target.size(), 0.0) {}

  void hold_current(const mjData* d) {
    for (int j = 0; j < m->njnt; ++j) target[static_cast<std::size_t>(j)] = d->qpos[m->jnt_qposadr[j]];
  }
  void apply(mjData* d) {
    for (int a = 0; a < m->nu; ++a) {
      const int j = m->actuator_trnid[2 * a];
      const int dof = m->jnt_dofadr[j];
      const double inertia = d->qM[m->dof_Madr[dof]];
      const double kp = kOmega_rad_s * kOmega_rad_s * inertia, kd = 2.0 * kOmega_rad_s * inertia;
      int on_joint = 0;
      for (int b = 0; b < m->nu; ++b) on_joint += m->actuator_trnid[2 * b] == j;
      const std::size_t jj = static_cast<std::size_t>(j);
      const double error = target[jj] - d->qpos[m->jnt_qposadr[j]];
      if (a == 0 || m->actuator_trnid[2 * (a - 1)] != j) integral[jj] += error * m->opt.timestep;
      double tau = kp * (error + kIntegralRate_per_s * integral[jj]) - kd * d->qvel[dof];
      // The gripper squeezes with a limited force, as the follower runs its gripper servo in current-based
      // position mode (a Goal Current below the stall current); 20 N holds the 0.1 kg box with margin.
      if (std::string(mj_id2name(m, mjOBJ_JOINT, j)).find("gripper") != std::string::npos)
        tau = std::clamp(tau, -kGripForce_N, kGripForce_N);
      d->ctrl[a] = tau / (m->actuator_gear[6 * a] * on_joint);
    }
  }
  void run(mjData* d, int steps) {
    for (int i = 0; i < steps; ++i) {
      apply(d);
      mj_step(m, d);
    }
  }
};

void reset_to_key(const mjModel* m, mjData* d, const char* key) {
  const int k = mj_name2id(m, mjOBJ_KEY, key);
  ASSERT_GE(k, 0) << "no keyframe " << key;
  mj_resetDataKeyframe(m, d, k);
  mj_forward(m, d);
}

TEST(FollowerRobotModel, LoadsWithTheFollowersJointsActuatorsAndCameras) {
  ModelPtr m = load_robot();
  ASSERT_TRUE(m);
  std::vector<std::string> joints = {"torso_lift", "head_pan", "head_tilt"};
  for (const char* side : {"left", "right"}) {
    for (const std::string& j : arm_joints(side)) joints.push_back(j);
    joints.push_back(std::string(side) + "_gripper_coupled");
  }
  for (const std::string& j : joints) {
    const int id = joint_id(m.get(), j);
    if (id >= 0) {
      EXPECT_TRUE(m->jnt_limited[id]) << j;
    }
  }
  EXPECT_EQ(m->jnt_type[joint_id(m.get(), "torso_lift")], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_type[joint_id(m.get(), "left_gripper")], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_type[joint_id(m.get(), "head_tilt")], mjJNT_HINGE);
  EXPECT_EQ(m->njnt, static_cast<int>(joints.size()) + 1) << "the robot's joints and the object's free joint";

  // One <motor> per servo: the tandem shoulder has two (gear +1 / -1), the coupled finger none.
  std::vector<std::string> actuators = {"torso_lift", "head_pan", "head_tilt"};
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    for (const char* a : {"_joint1_a", "_joint1_b", "_joint2", "_joint3", "_joint4", "_joint5", "_joint6",
                          "_joint7", "_joint8", "_gripper"})
      actuators.push_back(s + a);
  }
  EXPECT_EQ(m->nu, static_cast<int>(actuators.size()));
  for (const std::string& a : actuators) {
    const int id = mj_name2id(m.get(), mjOBJ_ACTUATOR, a.c_str());
    ASSERT_GE(id, 0) << "no actuator " << a;
    EXPECT_EQ(m->actuator_gaintype[id], mjGAIN_FIXED) << a;
    EXPECT_EQ(m->actuator_biastype[id], mjBIAS_NONE) << a << " must be a plain <motor>";
    EXPECT_TRUE(m->actuator_ctrllimited[id]) << a;
  }
  EXPECT_EQ(m->actuator_gear[6 * mj_name2id(m.get(), mjOBJ_ACTUATOR, "right_joint1_b")], -1.0);
  for (const char* cam : {"head", "left_wrist", "right_wrist"})
    EXPECT_GE(mj_name2id(m.get(), mjOBJ_CAMERA, cam), 0) << "no camera " << cam;
  EXPECT_EQ(m->vis.global.offwidth, 640);
  EXPECT_EQ(m->vis.global.offheight, 480);
}

TEST(FollowerRobotModel, RightArmIsTheMirrorImageOfTheLeft) {
  ModelPtr m = load_robot();
  ASSERT_TRUE(m);
  DataPtr d(mj_makeData(m.get()));
  const std::array<double, 8> q = {-0.7, 0.3, 0.4, -1.1, 0.2, 0.5, -0.3, 0.6};
  for (int i = 0; i < 8; ++i) {
    d->qpos[m->jnt_qposadr[joint_id(m.get(), "left_joint" + std::to_string(i + 1))]] = q[i];
    d->qpos[m->jnt_qposadr[joint_id(m.get(), "right_joint" + std::to_string(i + 1))]] = q[i];
  }
  mj_forward(m.get(), d.get());
  const double* l = d->site_xpos + 3 * mj_name2id(m.get(), mjOBJ_SITE, "left_ee_site");
  const double* r = d->site_xpos + 3 * mj_name2id(m.get(), mjOBJ_SITE, "right_ee_site");
  EXPECT_NEAR(l[0], r[0], 1e-12);
  EXPECT_NEAR(l[1], -r[1], 1e-12);
  EXPECT_NEAR(l[2], r[2], 1e-12);
  EXPECT_GT(l[1], 0.0) << "the left arm is on +y";
}

TEST(FollowerRobotModel, EveryServoTracksAPositionTarget) {
  ModelPtr m = load_robot();
  ASSERT_TRUE(m);
  DataPtr d(mj_makeData(m.get()));
  mj_forward(m.get(), d.get());
  PositionServos servos(m.get());
  servos.hold_current(d.get());
  // Targets well inside the limits, away from the table (the arms swing out sideways and forward).
  const std::vector<std::pair<std::string, double>> targets = {
      {"torso_lift", 0.2},     {"head_pan", 0.5},     {"head_tilt", 0.6},     {"left_joint1", -0.5},
      {"left_joint2", 0.4},    {"left_joint3", 0.3},  {"left_joint4", -0.8},  {"left_joint5", 0.4},
      {"left_joint6", 0.3},    {"left_joint7", -0.3}, {"left_joint8", 0.5},   {"left_gripper", 0.015},
      {"right_joint1", -0.5},  {"right_joint2", 0.4}, {"right_joint3", -0.3}, {"right_joint4", -0.8},
      {"right_joint5", -0.4},  {"right_joint6", 0.3}, {"right_joint7", 0.3},  {"right_joint8", -0.5},
      {"right_gripper", 0.015}};
  for (const auto& [joint, value] : targets)
    servos.target[static_cast<std::size_t>(joint_id(m.get(), joint))] = value;
  servos.run(d.get(), 3000);  // 3 s
  for (const auto& [joint, value] : targets) {
    const int j = joint_id(m.get(), joint);
    const double q = d->qpos[m->jnt_qposadr[j]];
    const double tolerance = m->jnt_type[j] == mjJNT_SLIDE ? 0.001 : 0.01;  // 1 mm, 0.6 degrees
    EXPECT_NEAR(q, value, tolerance) << joint;
  }
  // The coupled finger follows the actuated one.
  for (const char* side : {"left", "right"}) {
    const std::string s = side;
    EXPECT_NEAR(d->qpos[m->jnt_qposadr[joint_id(m.get(), s + "_gripper_coupled")]],
                d->qpos[m->jnt_qposadr[joint_id(m.get(), s + "_gripper")]], 1e-3)
        << side;
  }
}

TEST(FollowerRobotModel, LeftGripperHoldsTheBoxWhileTheArmLiftsIt) {
  ModelPtr m = load_robot();
  ASSERT_TRUE(m);
  DataPtr d(mj_makeData(m.get()));
  reset_to_key(m.get(), d.get(), "pregrasp");
  const int object = mj_name2id(m.get(), mjOBJ_BODY, "object");
  const int tcp = mj_name2id(m.get(), mjOBJ_SITE, "left_ee_site");
  ASSERT_GE(object, 0);
  PositionServos servos(m.get());
  servos.hold_current(d.get());
  // Settle: the arm sags under gravity until the servos' integral has taken up the load (about 1 s), the box
  // rests on the table between the open fingers.
  servos.run(d.get(), 2000);
  const double z_rest = d->xpos[3 * object + 2];
  const double tcp_rest = d->site_xpos[3 * tcp + 2];

  const int gripper = joint_id(m.get(), "left_gripper");
  servos.target[static_cast<std::size_t>(gripper)] = 0.02;  // close fully: stops on the 30 mm box
  servos.run(d.get(), 1500);
  const double finger = d->qpos[m->jnt_qposadr[gripper]];
  const double coupled = d->qpos[m->jnt_qposadr[joint_id(m.get(), "left_gripper_coupled")]];
  std::printf("closed: finger %.2f mm, TCP moved %.1f mm, box quat %.3f %.3f %.3f %.3f\n", 1e3 * finger,
              1e3 * (d->site_xpos[3 * tcp + 2] - tcp_rest), d->xquat[4 * object], d->xquat[4 * object + 1],
              d->xquat[4 * object + 2], d->xquat[4 * object + 3]);
  EXPECT_NEAR(finger + coupled, 0.010, 0.001) << "the fingers stop on the box: 40 - 30 mm";
  EXPECT_NEAR(finger, coupled, 0.001) << "both fingers moved";
  EXPECT_NEAR(d->xpos[3 * object + 2], z_rest, 0.003) << "closing does not lift or drop the box";

  // Lift: raise the upper arm by 0.25 rad and bend the wrist back so the hand stays about vertical.
  servos.target[static_cast<std::size_t>(joint_id(m.get(), "left_joint1"))] -= 0.25;
  servos.target[static_cast<std::size_t>(joint_id(m.get(), "left_joint6"))] += 0.02;
  servos.run(d.get(), 2000);
  const double tcp_rise = d->site_xpos[3 * tcp + 2] - tcp_rest;
  const double box_rise = d->xpos[3 * object + 2] - z_rest;
  std::printf("lift: TCP rose %.1f mm, box rose %.1f mm\n", 1e3 * tcp_rise, 1e3 * box_rise);
  EXPECT_GT(tcp_rise, 0.05);
  EXPECT_NEAR(box_rise, tcp_rise, 0.01) << "the box rises with the gripper (slip under 10 mm)";
  // Held for another second: it does not slide out.
  const double z_held = d->xpos[3 * object + 2];
  servos.run(d.get(), 1000);
  EXPECT_NEAR(d->xpos[3 * object + 2], z_held, 0.003);
}

TEST(FollowerRobotModel, BoxRestsOnTheTableWithoutTheGripper) {
  ModelPtr m = load_robot();
  ASSERT_TRUE(m);
  DataPtr d(mj_makeData(m.get()));
  reset_to_key(m.get(), d.get(), "pregrasp");
  const int object = mj_name2id(m.get(), mjOBJ_BODY, "object");
  const double z0 = d->xpos[3 * object + 2];
  PositionServos servos(m.get());
  servos.hold_current(d.get());
  servos.run(d.get(), 1000);
  EXPECT_NEAR(d->xpos[3 * object + 2], z0, 0.002) << "the keyframe puts the box on the table, not in it";
}

}  // namespace
