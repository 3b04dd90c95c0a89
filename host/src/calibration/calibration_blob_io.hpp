// Making and reading calibration blobs on the host: CalibrationData from a URDF (the arm, its nominal gravity
// parameters, the paper's SHC defaults, a neutral posture, one servo per joint), and blob files on disk. The
// calibration tool (planned) will start from the same CalibrationData and overwrite the gravity parameters
// and the neutral posture with identified ones. Format: common/include/airec/core/calibration_blob.hpp.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "airec/core/calibration_blob.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {

struct CalibrationBlobOptions {
  std::vector<double> neutral_rad;  // one per joint, in chain order; empty: all zero
  bool gravity_feedforward = false;
  double limit_shift_alpha = 0.0;
  std::uint16_t servo_model_number = core::kXm430W350.model_number;  // the same model at every joint
  int first_servo_id = 1;                                            // joint i has ID first_servo_id + i
  std::int32_t servo_zero_ticks = 2048;                              // the middle of one turn
  std::uint64_t created_serial = 0;                                  // e.g. Unix time of creation
};

struct CalibrationBuildResult {
  bool ok = false;
  std::string error;               // one sentence naming the problem (and the joint), if !ok
  std::vector<std::string> notes;  // things the user should know (not gravity neutral, loader notes)
  core::CalibrationData data{};
  double max_abs_neutral_gravity_Nm = 0.0;  // |tau_g(qn)|, the largest joint's (double, from the URDF)
};

CalibrationBuildResult calibration_data_from_arm(const UrdfArm& arm, const CalibrationBlobOptions& options);
CalibrationBuildResult calibration_data_from_urdf(const std::string& urdf_path,
                                                  const CalibrationBlobOptions& options);

// The blob's bytes, or an empty vector with status set if the data is refused.
std::vector<std::uint8_t> encode_calibration_blob_bytes(const core::CalibrationData& data,
                                                        core::BlobStatus& status);

// Returns false with error set (file, reason) if the data is refused or the file cannot be written.
bool write_calibration_blob_file(const std::string& path, const core::CalibrationData& data,
                                 std::string& error);

struct BlobFileResult {
  bool read_ok = false;  // the file could be read at all
  std::string error;     // why not, or why the blob was refused
  std::vector<std::uint8_t> bytes;
  core::BlobStatus status = core::BlobStatus::kTooShort;
  int offending_joint = -1;
  core::CalibrationData data{};  // valid only if status == kOk
};

BlobFileResult read_calibration_blob_file(const std::string& path);

// A C++ header holding the blob as `inline constexpr std::array<std::uint8_t, N> <variable>` in namespace
// airec::firmware, for an image that carries its calibration in flash. `provenance` (the command that made
// it) goes into the header's comment.
std::string calibration_blob_cpp_header(std::span<const std::uint8_t> bytes, const std::string& variable,
                                        const std::string& provenance);

// "joint 3 (joint3): neutral posture outside the joint limits"-style text; joint -1: the blob as a whole.
std::string describe_blob_status(core::BlobStatus status, int joint, const std::string& joint_name = "");

}  // namespace airec::host
