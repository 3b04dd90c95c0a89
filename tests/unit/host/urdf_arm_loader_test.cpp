#include "model/urdf_arm_loader.hpp"

#include <gtest/gtest.h>

#include <random>

#include "test_arms.hpp"

namespace airec::host {
namespace {

const char* kTwoJointArm = R"(<?xml version="1.0"?>
<robot name="two">
  <link name="base_link"/>
  <link name="link1"><inertial><origin xyz="0 0 -0.1"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="bracket"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="link2"><inertial><origin xyz="0 0 0"/><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="finger"><inertial><origin xyz="0 0 0"/><mass value="0.25"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="2" effort="4.1" velocity="4.8"/></joint>
  <joint name="fix" type="fixed"><parent link="link1"/><child link="bracket"/><origin xyz="0 0 -0.2"/></joint>
  <joint name="joint2" type="revolute"><parent link="bracket"/><child link="link2"/>
    <origin xyz="0 0 -0.1" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 3"/>
    <limit lower="-2" upper="2" effort="4.1" velocity="4.8"/></joint>
  <joint name="gripper_finger" type="prismatic"><parent link="link2"/><child link="finger"/>
    <origin xyz="0 0 -0.1"/><axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="1" velocity="0.1"/></joint>
</robot>)";

TEST(UrdfArmLoader, LumpsFixedLinksAndTheGripper) {
  const UrdfLoadResult r = load_urdf_arm_string(kTwoJointArm);
  ASSERT_TRUE(r.ok) << r.error;
  const auto& m = r.arm.model;
  ASSERT_EQ(m.joint_count, 2);
  EXPECT_STREQ(m.joints[0].name.c_str(), "joint1");
  EXPECT_STREQ(m.joints[1].name.c_str(), "joint2");
  // link1 (1 kg at z=-0.1) + bracket (1 kg at (0.1, 0, -0.2)) -> 2 kg at (0.05, 0, -0.15)
  EXPECT_DOUBLE_EQ(m.joints[0].link_mass_kg, 2.0);
  EXPECT_NEAR((m.joints[0].link_com_m - Eigen::Vector3d(0.05, 0, -0.15)).norm(), 0.0, 1e-12);
  // joint2's origin seen from link1's frame: through the bracket.
  EXPECT_NEAR((m.joints[1].origin_xyz_m - Eigen::Vector3d(0, 0, -0.3)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(m.joints[1].axis.norm(), 1.0, 1e-12);
  // link2 (0.5 kg at 0) + finger at zero position (0.25 kg at z=-0.1) -> 0.75 kg at z=-1/30
  EXPECT_DOUBLE_EQ(m.joints[1].link_mass_kg, 0.75);
  EXPECT_NEAR(m.joints[1].link_com_m.z(), -0.1 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.joints[0].lower_rad, -1.0);
  EXPECT_DOUBLE_EQ(m.joints[0].max_effort_Nm, 4.1);
  EXPECT_TRUE(r.arm.has_gripper);
  EXPECT_EQ(r.arm.gripper.name, "gripper_finger");
  EXPECT_EQ(r.arm.gripper.type, "prismatic");
  EXPECT_DOUBLE_EQ(r.arm.gripper.upper, 0.04);
}

TEST(UrdfArmLoader, ReadsRandomChainsOfEveryLength) {
  std::mt19937_64 rng(1);
  for (int n = 1; n <= 8; ++n) {
    test::RandomUrdfOptions o;
    o.joint_count = n;
    const UrdfLoadResult r = load_urdf_arm_string(test::random_urdf(rng, o));
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.arm.model.joint_count, n);
  }
}

TEST(UrdfArmLoader, RefusesWhatItCannotRepresentWithAClearMessage) {
  std::mt19937_64 rng(2);
  test::RandomUrdfOptions nine;
  nine.joint_count = 9;
  auto r = load_urdf_arm_string(test::random_urdf(rng, nine), "nine.urdf");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("more than 8 revolute joints"), std::string::npos) << r.error;

  r = load_urdf_arm_string("<robot name='x'><link name='a'/>", "broken.urdf");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("broken.urdf: not a valid URDF"), std::string::npos) << r.error;

  r = load_urdf_arm_string("<robot name='x'><link name='a'/></robot>", "empty.urdf");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no revolute joint"), std::string::npos) << r.error;

  const std::string branch = R"(<robot name="y"><link name="a"/><link name="b"/><link name="c"/>
    <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <joint name="j2" type="revolute"><parent link="a"/><child link="c"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>)";
  r = load_urdf_arm_string(branch, "branch.urdf");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("branches"), std::string::npos) << r.error;

  const std::string floating = R"(<robot name="y"><link name="a"/><link name="b"/>
    <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>)";
  r = load_urdf_arm_string(floating, "floating.urdf");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("floating"), std::string::npos) << r.error;

  r = load_urdf_arm_file("/nonexistent/arm.urdf");
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("cannot open"), std::string::npos);
}

TEST(UrdfArmLoader, ShippedModelsLoad) {
  for (const char* name : {"/leader_arm.urdf", "/follower_arm.urdf"}) {
    const UrdfLoadResult r = load_urdf_arm_file(std::string(AIREC_MODELS_DIR) + name);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.arm.model.joint_count, 8);
    for (int i = 0; i < 8; ++i) {
      EXPECT_EQ(r.arm.joint_names[static_cast<std::size_t>(i)], "joint" + std::to_string(i + 1));
      EXPECT_GT(r.arm.model.joints[static_cast<std::size_t>(i)].link_mass_kg, 0.0);
    }
    EXPECT_TRUE(r.arm.has_gripper);
  }
}

}  // namespace
}  // namespace airec::host
