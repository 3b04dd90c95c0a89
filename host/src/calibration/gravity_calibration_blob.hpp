// A gravity calibration file into the leader's calibration blob (`airec calib blob --calib`, the simulated
// leader's session): the blob's gravity parameters become the calibration's and, unless the caller gives its
// own neutral posture, its neutral posture and SHC limits the calibration's [neutral]. Kept apart from the
// file (gravity_calibration.cpp) and from the blob's making from a URDF (calibration_blob_io.cpp).
#pragma once

#include <string>
#include <vector>

#include "airec/core/calibration_blob.hpp"
#include "calibration/gravity_calibration.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {

enum class BlobNeutralSource {
  kCalibration,  // [neutral] q_rad and shc_limit_Nm (refused if the file has no [neutral])
  kGiven,        // the data's own (the caller's --neutral, the paper's default L)
};

// Checks the calibration is for `arm` (check_matches_arm), then writes it into `data` (made from the same
// arm). Returns notes for the user (how far from gravity neutral the blob's neutral posture is, with the
// calibrated model). Throws std::runtime_error naming `source` if the calibration does not fit the arm or
// the result would be refused by the firmware (check_calibration_data).
std::vector<std::string> apply_gravity_calibration(const GravityCalibration& calibration, const UrdfArm& arm,
                                                   const std::string& source, BlobNeutralSource neutral,
                                                   core::CalibrationData& data);

}  // namespace airec::host
