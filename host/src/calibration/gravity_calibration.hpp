// An arm's identified gravity model (`airec calib fit` makes it, `calib neutral` adds the gravity-neutral
// posture, everything that computes gravity reads it: `model gravity --calib`, `calib blob --calib`, the
// bridge and the simulator's `--calib`). Per link the mass and first moment (the core's GravityParameters,
// in the URDF chain's order, the identified combinations from the data and the rest from the URDF prior),
// per joint a torque offset, a Coulomb friction and a current->torque scale, and the fit's report. The file
// is TOML (docs/calibration.md, "Gravity calibration file"); it names the URDF it was fitted against by
// robot name, joint names and a hash of the kinematics, so it is never applied to another arm.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "airec/core/gravity_model.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {

inline constexpr const char* kGravityCalibrationFormat = "airec-gravity-calibration-1";

struct JointTorqueTerms {
  double offset_Nm = 0.0;     // tau_measured*scale = tau_g + offset + direction*coulomb
  double coulomb_Nm = 0.0;    // >= 0: static friction, seen as the gap between the two approach directions
  double torque_scale = 1.0;  // true torque per measured torque (a torque constant's error), > 0
};

struct IdentifiedParameter {
  std::string name;  // "m3" (kg), "hx3" / "hy3" / "hz3" (kg.m, link 3's first moment in its own frame)
  double value = 0.0;
  double std_dev = 0.0;  // from ceres::Covariance at the solution; the prior's width where data says nothing
  bool identifiable =
      true;  // false: it lies (partly) in the regressor's null space; its value is the prior's
};

struct GravityFitReport {
  int sample_count = 0;
  std::vector<double> residual_rms_Nm;  // per joint, at the solution, on the fitted data
  double condition_number = 0.0;        // of the column-scaled stacked regressor's identifiable part
  int identifiable_count = 0;           // rank of the stacked regressor
  // Each non-identifiable direction, e.g. "m8 + 0.5 hx8 (not seen: link 8 ...)", for the operator.
  std::vector<std::string> unidentifiable_combinations;
  std::vector<IdentifiedParameter> parameters;  // the gravity parameters with their uncertainties
};

struct NeutralPostureResult {
  std::vector<double> q_rad;          // the gravity-neutral posture nearest the preferred one, within limits
  std::vector<double> preferred_rad;  // what was asked for
  double lambda = 0.0;                // the weight of |q - q_pref|^2
  std::vector<double> tau_g_Nm;       // the calibrated tau_g there
  std::vector<double> shc_limit_Nm;   // the SHC limit L per joint it implies (docs/calibration.md)
};

struct GravityCalibration {
  std::string robot_name;                // the URDF's <robot name>
  std::vector<std::string> joint_names;  // chain order
  std::string kinematics_hash;           // of the URDF chain's joint origins, axes and limits (16 hex digits)
  std::string created_utc;
  std::string data_source;  // the CSV it was fitted on (name and content hash)
  core::GravityParameters<double> gravity{};
  std::vector<JointTorqueTerms> joints;  // one per joint
  GravityFitReport report;
  std::optional<NeutralPostureResult> neutral;
};

// FNV-1a 64 over the chain's joint names, origins, axes and limits, 16 hex digits: what a calibration was
// fitted for; a URDF whose hash differs is another arm (or an edited one) and is refused.
std::string kinematics_hash(const UrdfArm& arm);

// The file: write gives TOML text, every value commented with its unit. read throws std::runtime_error
// naming the file, the line and the key for anything malformed, unknown or out of range (it comes from
// outside). check_matches_arm throws unless the calibration was made for this URDF (robot, joints, hash).
std::string gravity_calibration_toml(const GravityCalibration& calibration);
GravityCalibration parse_gravity_calibration(const std::string& toml_text, const std::string& source_name);
GravityCalibration load_gravity_calibration(const std::string& path);
void save_gravity_calibration(const GravityCalibration& calibration, const std::string& path);
void check_matches_arm(const GravityCalibration& calibration, const UrdfArm& arm, const std::string& source);

// The calibrated tau_g(q) (no friction, no offset: what gravity feed-forward and the neutral posture use).
core::GravityModel<double> calibrated_gravity_model(const UrdfArm& arm,
                                                    const GravityCalibration& calibration);

}  // namespace airec::host
