// A gravity calibration as `calib fit` would write one, for the tests of everything that reads it: the URDF's
// nominal gravity parameters (optionally scaled per link, as a real arm differs from its URDF), torque terms
// and a report with every field set to something other than its default.
#pragma once

#include <stdexcept>
#include <string>

#include "calibration/gravity_calibration.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host::testing {

inline UrdfArm load_test_arm(const std::string& path) {
  UrdfLoadResult r = load_urdf_arm_file(path);
  if (!r.ok) throw std::runtime_error(r.error);
  return r.arm;
}

// mass_factor multiplies every link's mass and first moment (1: the URDF's own values).
inline GravityCalibration nominal_gravity_calibration(const UrdfArm& arm, double mass_factor = 1.0) {
  GravityCalibration c;
  c.robot_name = arm.robot_name;
  c.joint_names = arm.joint_names;
  c.kinematics_hash = kinematics_hash(arm);
  c.created_utc = "2026-12-22T08:00:00Z";
  c.data_source = "samples.csv (fnv 0123456789abcdef)";
  c.gravity = core::GravityParameters<double>::from_model(arm.model);
  const int n = arm.model.joint_count;
  for (int k = 0; k < n; ++k) {
    auto& link = c.gravity.links[static_cast<std::size_t>(k)];
    link.mass_kg *= mass_factor;
    link.first_moment_kg_m *= mass_factor;
    JointTorqueTerms t;
    t.offset_Nm = 0.001 * (k + 1) - 0.004;
    t.coulomb_Nm = 0.002 * (k + 1);
    t.torque_scale = 1.0 + 0.01 * k;
    c.joints.push_back(t);
    c.report.residual_rms_Nm.push_back(0.0005 * (k + 1));
    const std::string index = std::to_string(k + 1);
    c.report.parameters.push_back({"m" + index, link.mass_kg, 0.001 * (k + 1), k != 0});
    c.report.parameters.push_back({"hx" + index, link.first_moment_kg_m.x(), 1e-4, true});
    c.report.parameters.push_back({"hy" + index, link.first_moment_kg_m.y(), 2e-4, k % 2 == 0});
    c.report.parameters.push_back({"hz" + index, link.first_moment_kg_m.z(), 3e-4, false});
  }
  c.report.sample_count = 400;
  c.report.condition_number = 42.5;
  c.report.identifiable_count = 3 * n - 1;
  c.report.unidentifiable_combinations = {"m1 (link 1: its axis is vertical)", "hz1 + \"quoted\" \\ text"};
  return c;
}

}  // namespace airec::host::testing
