// The leader arm as the test images see it (the self-test's in-image plant, the tick bench, the QEMU servo
// peer), next to them: the real board boots from its calibration blob and needs none of this.
//
// THIS IS A HAND-COPIED TABLE of models/leader_arm.urdf, as `airec model info --urdf models/leader_arm.urdf`
// printed it on 2026-12-12: 8 revolute joints, fixed links lumped in, the gripper trigger (at zero) lumped
// into link8. The images that boot take the calibration blob (leader_calibration_blob.hpp, from the same URDF)
// instead; the table stays for the in-image plant, the servo peer and the checks. The model itself is an approximation
// (docs/models.md). tests/firmware/arm_table_test.cpp checks this copy against the URDF on the host, so it
// cannot drift silently.
//
// Plain constexpr data (Eigen types are not literal types), turned into an ArmModel<float> at start-up.
#pragma once

#include <array>

#include "airec/core/actuator.hpp"
#include "airec/core/arm_model.hpp"
#include "airec/core/leader_core.hpp"
#include "app/leader_trigger.hpp"

namespace airec::firmware {

struct ArmJointRow {
  const char* name;
  const char* child_link;
  float origin_xyz_m[3];  // joint origin in the previous link (all rpy = 0 in this model)
  float axis[3];
  float lower_rad;
  float upper_rad;
  float max_velocity_rad_s;
  float max_effort_Nm;
  float link_mass_kg;
  float link_com_m[3];
};

inline constexpr const char* kLeaderArmName = "airec_leader_arm";
inline constexpr int kLeaderJointCount = 8;

// clang-format off
inline constexpr std::array<ArmJointRow, kLeaderJointCount> kLeaderArmTable = {{
  // name     child    origin_xyz_m                axis        lower  upper  vel    effort mass    com_m
  {"joint1", "link1", {0.0f, 0.0f,  0.0f},     {0, 1, 0}, -3.0f, 1.0f, 4.817f, 4.1f, 0.112f, {0.002f, -0.001f, -0.016f}},
  {"joint2", "link2", {0.0f, 0.0f, -0.0248f},  {1, 0, 0}, -1.6f, 1.6f, 4.817f, 4.1f, 0.102f, {-0.001f, 0.002f, -0.018f}},
  {"joint3", "link3", {0.0f, 0.0f, -0.027f},   {0, 0, 1}, -2.6f, 2.6f, 4.817f, 4.1f, 0.132f, {0.003f, 0.002f, -0.054f}},
  {"joint4", "link4", {0.0f, 0.0f, -0.0855f},  {0, 1, 0}, -2.6f, 0.1f, 4.817f, 4.1f, 0.102f, {-0.002f, -0.003f, -0.02f}},
  {"joint5", "link5", {0.0f, 0.0f, -0.0315f},  {0, 0, 1}, -2.6f, 2.6f, 4.817f, 4.1f, 0.122f, {0.001f, -0.002f, -0.05f}},
  {"joint6", "link6", {0.0f, 0.0f, -0.081f},   {0, 1, 0}, -1.6f, 1.6f, 4.817f, 4.1f, 0.097f, {-0.003f, 0.001f, -0.013f}},
  {"joint7", "link7", {0.0f, 0.0f, -0.0203f},  {1, 0, 0}, -1.6f, 1.6f, 4.817f, 4.1f, 0.097f, {0.002f, 0.003f, -0.013f}},
  {"joint8", "link8", {0.0f, 0.0f, -0.0203f},  {0, 0, 1}, -2.8f, 2.8f, 4.817f, 4.1f, 0.157f,
   {-0.000808917197f, 0.00448407643f, -0.0251464968f}},
}};
// clang-format on

// A reference posture and tau_g there, computed on the host in double from the URDF (`airec model gravity
// --urdf models/leader_arm.urdf --q 0.6,-0.4,0.3,-0.8,0.5,0.4,-0.3,0.2`, 2026-12-12). The image checks its
// float gravity model against these; the host test checks these against the URDF.
inline constexpr std::array<float, kLeaderJointCount> kReferencePosture_rad = {0.6f, -0.4f, 0.3f,  -0.8f,
                                                                               0.5f, 0.4f,  -0.3f, 0.2f};
inline constexpr std::array<float, kLeaderJointCount> kReferenceGravity_Nm = {
    0.431899019f,  -0.329797699f, -0.087514543f,  -0.0213629579f,
    0.0104559457f, 0.055501955f,  -0.0281498478f, 0.0034891495f};

// Fills `model` from the table. In place, because an ArmModel<float> is ~1.2 KiB: not a stack temporary.
template <typename Scalar>
void fill_leader_arm_model(core::ArmModel<Scalar>& model) {
  static_assert(kLeaderJointCount == core::kMaxJoints, "every joint entry is written below");
  model.name.assign(kLeaderArmName);
  model.joint_count = kLeaderJointCount;
  model.gravity_m_s2 = core::Vec3<Scalar>(Scalar(0), Scalar(0), static_cast<Scalar>(-9.81));
  for (int i = 0; i < kLeaderJointCount; ++i) {
    const ArmJointRow& row = kLeaderArmTable[static_cast<std::size_t>(i)];
    core::JointSpec<Scalar>& j = model.joints[static_cast<std::size_t>(i)];
    j.name.assign(row.name);
    j.child_link.assign(row.child_link);
    j.origin_xyz_m =
        core::Vec3<Scalar>(static_cast<Scalar>(row.origin_xyz_m[0]), static_cast<Scalar>(row.origin_xyz_m[1]),
                           static_cast<Scalar>(row.origin_xyz_m[2]));
    j.origin_rotation = core::Mat3<Scalar>::Identity();
    j.axis = core::Vec3<Scalar>(static_cast<Scalar>(row.axis[0]), static_cast<Scalar>(row.axis[1]),
                                static_cast<Scalar>(row.axis[2]));
    j.lower_rad = static_cast<Scalar>(row.lower_rad);
    j.upper_rad = static_cast<Scalar>(row.upper_rad);
    j.max_velocity_rad_s = static_cast<Scalar>(row.max_velocity_rad_s);
    j.max_effort_Nm = static_cast<Scalar>(row.max_effort_Nm);
    j.link_mass_kg = static_cast<Scalar>(row.link_mass_kg);
    j.link_com_m =
        core::Vec3<Scalar>(static_cast<Scalar>(row.link_com_m[0]), static_cast<Scalar>(row.link_com_m[1]),
                           static_cast<Scalar>(row.link_com_m[2]));
  }
}

// The leader's controller settings: an XM430-W350 at every joint, the paper's SHC defaults (L = 5 % of stall
// torque, saturating 0.1 rad from neutral), gravity feed-forward on (the leader is gravity-compensated, SHC
// adds the homing on top), neutral posture q = 0 (the arm hanging down; nearly gravity-neutral in this model,
// |tau_g| < 0.01 N.m). The calibration blob will carry a solved neutral posture instead.
template <typename Scalar>
void fill_leader_core_config(core::LeaderCoreConfig<Scalar>& config) {
  config.actuators.fill(core::kXm430W350);
  config.shc =
      core::default_shc_config<Scalar>(kLeaderJointCount, config.actuators, core::JointVec<Scalar>::Zero());
  config.shc.gravity_feedforward = true;
}

}  // namespace airec::firmware
