#include "calibration/gravity_calibration_blob.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "airec/core/neutral_posture.hpp"
#include "calibration/calibration_blob_io.hpp"
#include "calibration/neutral_posture_solver.hpp"

namespace airec::host {

std::vector<std::string> apply_gravity_calibration(const GravityCalibration& calibration, const UrdfArm& arm,
                                                   const std::string& source, BlobNeutralSource neutral,
                                                   core::CalibrationData& data) {
  check_matches_arm(calibration, arm, source);
  const int n = arm.model.joint_count;
  if (data.arm.joint_count != n) throw std::logic_error("the blob's data is for another arm");
  data.gravity.link_count = n;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    data.gravity.links[k].mass_kg = static_cast<float>(calibration.gravity.links[k].mass_kg);
    data.gravity.links[k].first_moment_kg_m = calibration.gravity.links[k].first_moment_kg_m.cast<float>();
  }
  if (neutral == BlobNeutralSource::kCalibration) {
    if (!calibration.neutral)
      throw std::runtime_error(source +
                               ": has no [neutral]: run `airec calib neutral` on it, or give --neutral");
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      data.shc.neutral_rad[i] = static_cast<float>(calibration.neutral->q_rad[k]);
      data.shc.joints[k].limit_Nm = static_cast<float>(calibration.neutral->shc_limit_Nm[k]);
    }
  }
  int joint = -1;
  const core::BlobStatus checked = core::check_calibration_data(data, &joint);
  if (checked != core::BlobStatus::kOk) {
    const std::string name = joint >= 0 ? arm.joint_names[static_cast<std::size_t>(joint)] : "";
    throw std::runtime_error(
        source + ": the calibrated blob would be refused: " + describe_blob_status(checked, joint, name));
  }
  std::vector<std::string> notes;
  const core::GravityModel<double> gravity = calibrated_gravity_model(arm, calibration);
  const core::JointVec<double> qn = data.shc.neutral_rad.cast<double>();
  const auto report = core::check_neutral_posture(gravity, qn, 0.0, kGravityNeutralTolerance_Nm);
  if (report.status == core::Status::kOk && !report.gravity_neutral) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "the neutral posture is not gravity neutral with the calibrated model: |tau_g| up to %.4f "
                  "N.m at joint %d (`airec calib neutral` finds one that is)",
                  report.max_abs_gravity_torque_Nm, report.max_gravity_joint + 1);
    notes.emplace_back(text);
  }
  return notes;
}

}  // namespace airec::host
