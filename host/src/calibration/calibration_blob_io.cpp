#include "calibration/calibration_blob_io.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

#include "airec/core/gravity_model.hpp"
#include "airec/core/leader_core.hpp"
#include "airec/core/neutral_posture.hpp"

namespace airec::host {
namespace {

// What the paper calls a gravity-neutral posture, for the note only (the blob accepts any posture in the
// limits; alpha = 1 makes SHC hold what gravity does not): 1 mN.m is a fifth of one Goal Current LSB.
constexpr double kGravityNeutralTolerance_Nm = 1e-3;

std::string joint_label(int joint, const std::string& name) {
  std::string out = "joint " + std::to_string(joint + 1);
  if (!name.empty()) out += " (" + name + ")";
  return out;
}

}  // namespace

std::string describe_blob_status(core::BlobStatus status, int joint, const std::string& joint_name) {
  const std::string what = core::to_string(status);
  return joint < 0 ? what : joint_label(joint, joint_name) + ": " + what;
}

CalibrationBuildResult calibration_data_from_arm(const UrdfArm& arm, const CalibrationBlobOptions& options) {
  CalibrationBuildResult r;
  core::ArmModel<double> model = arm.model;
  const core::Status s = core::validate_and_normalise(model);  // unit axes before they become floats
  if (s != core::Status::kOk) {
    r.error = std::string("the arm model is invalid: ") + core::to_string(s);
    return r;
  }
  const int n = model.joint_count;
  if (!options.neutral_rad.empty() && static_cast<int>(options.neutral_rad.size()) != n) {
    r.error = "the neutral posture has " + std::to_string(options.neutral_rad.size()) +
              " value(s) but the arm has " + std::to_string(n) + " joints; give one angle in rad per joint";
    return r;
  }
  const core::ActuatorSpec* spec = core::find_actuator_spec(options.servo_model_number);
  if (spec == nullptr) {
    r.error = "servo model number " + std::to_string(options.servo_model_number) +
              " is not one the core knows (1020 XM430-W350, 1130 XM540-W150)";
    return r;
  }
  if (options.first_servo_id < 0 || options.first_servo_id + n - 1 > core::kBlobMaxServoId) {
    r.error = "servo IDs " + std::to_string(options.first_servo_id) + ".." +
              std::to_string(options.first_servo_id + n - 1) + " are outside 0..252";
    return r;
  }
  core::JointVec<double> neutral = core::JointVec<double>::Zero();
  for (int i = 0; i < n && !options.neutral_rad.empty(); ++i)
    neutral[i] = options.neutral_rad[static_cast<std::size_t>(i)];

  core::CalibrationData& d = r.data;
  d.created_serial = options.created_serial;
  d.arm = model.cast<float>();
  for (auto& j : d.arm.joints) {  // derived at configure; not part of the blob
    j.principal_axis = -1;
    j.principal_axis_sign = 1.0f;
    j.origin_rotation_is_identity = false;
  }
  // Nominal gravity parameters from the URDF (in double, then rounded once), until identified ones replace
  // them.
  const core::GravityParameters<double> nominal = core::GravityParameters<double>::from_model(model);
  d.gravity.link_count = n;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    d.gravity.links[k].mass_kg = static_cast<float>(nominal.links[k].mass_kg);
    d.gravity.links[k].first_moment_kg_m = nominal.links[k].first_moment_kg_m.cast<float>();
  }
  std::array<core::ActuatorSpec, core::kMaxJoints> actuators{};
  actuators.fill(*spec);
  d.shc = core::default_shc_config<float>(n, actuators, neutral.cast<float>());
  d.shc.gravity_feedforward = options.gravity_feedforward;
  d.shc.limit_shift_alpha = static_cast<float>(options.limit_shift_alpha);
  for (int i = 0; i < n; ++i) {
    core::ServoCalibration& servo = d.servos[static_cast<std::size_t>(i)];
    servo.id = static_cast<std::uint8_t>(options.first_servo_id + i);
    servo.model_number = spec->model_number;
    servo.angle_map = core::ServoAngleMap{options.servo_zero_ticks, 1, spec->ticks_per_rev};
    servo.current_limit_lsb = static_cast<std::uint16_t>(spec->current_limit_lsb);
  }

  int joint = -1;
  const core::BlobStatus checked = core::check_calibration_data(d, &joint);
  if (checked != core::BlobStatus::kOk) {
    const std::string name = joint >= 0 ? d.arm.joints[static_cast<std::size_t>(joint)].name.c_str() : "";
    r.error = "the calibration would be refused: " + describe_blob_status(checked, joint, name);
    if (checked == core::BlobStatus::kValueOutOfRange)
      r.error += " (every joint needs a velocity limit > 0 and a plausible size; see docs/calibration.md)";
    return r;
  }

  // Report how far from gravity neutral the posture is, from the URDF in double.
  core::GravityModel<double> gravity;
  if (gravity.configure(model) == core::Status::kOk) {
    const auto report = core::check_neutral_posture(gravity, neutral, 0.0, kGravityNeutralTolerance_Nm);
    r.max_abs_neutral_gravity_Nm = report.max_abs_gravity_torque_Nm;
    if (report.status == core::Status::kOk && !report.gravity_neutral) {
      char text[200];
      std::snprintf(text, sizeof text,
                    "the neutral posture is not gravity neutral: |tau_g| up to %.4f N.m at joint %d; with "
                    "alpha = 0 SHC pulls unevenly there (alpha = 1 shifts the band by tau_g(qn))",
                    report.max_abs_gravity_torque_Nm, report.max_gravity_joint + 1);
      r.notes.emplace_back(text);
    }
  }
  for (const auto& note : arm.notes) r.notes.push_back(note);
  r.ok = true;
  return r;
}

CalibrationBuildResult calibration_data_from_urdf(const std::string& urdf_path,
                                                  const CalibrationBlobOptions& options) {
  const UrdfLoadResult loaded = load_urdf_arm_file(urdf_path);
  if (!loaded.ok) {
    CalibrationBuildResult r;
    r.error = loaded.error;
    return r;
  }
  CalibrationBuildResult r = calibration_data_from_arm(loaded.arm, options);
  if (!r.ok) r.error = urdf_path + ": " + r.error;
  return r;
}

std::vector<std::uint8_t> encode_calibration_blob_bytes(const core::CalibrationData& data,
                                                        core::BlobStatus& status) {
  std::vector<std::uint8_t> bytes(core::kCalibrationBlobMaxBytes);
  const core::BlobEncodeResult encoded = core::encode_calibration_blob(data, bytes);
  status = encoded.status;
  bytes.resize(encoded.ok() ? encoded.size_bytes : 0);
  return bytes;
}

bool write_calibration_blob_file(const std::string& path, const core::CalibrationData& data,
                                 std::string& error) {
  core::BlobStatus status = core::BlobStatus::kOk;
  const std::vector<std::uint8_t> bytes = encode_calibration_blob_bytes(data, status);
  if (status != core::BlobStatus::kOk) {
    error = "cannot encode the calibration: " + describe_blob_status(status, -1);
    return false;
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    error = path + ": cannot write the file";
    return false;
  }
  return true;
}

BlobFileResult read_calibration_blob_file(const std::string& path) {
  BlobFileResult r;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    r.error = path + ": cannot open the file";
    return r;
  }
  // A blob is at most kCalibrationBlobMaxBytes; read one byte more so that a longer file is a size mismatch,
  // not a silent truncation.
  r.bytes.resize(core::kCalibrationBlobMaxBytes + 1);
  in.read(reinterpret_cast<char*>(r.bytes.data()), static_cast<std::streamsize>(r.bytes.size()));
  r.bytes.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) {
    r.error = path + ": read error";
    return r;
  }
  r.read_ok = true;
  r.status = core::decode_calibration_blob(r.bytes, r.data, &r.offending_joint);
  if (r.status != core::BlobStatus::kOk)
    r.error = path + ": " + describe_blob_status(r.status, r.offending_joint);
  return r;
}

std::string calibration_blob_cpp_header(std::span<const std::uint8_t> bytes, const std::string& variable,
                                        const std::string& provenance) {
  std::ostringstream out;
  out << "// GENERATED FILE, do not edit. A calibration blob (docs/calibration.md), " << bytes.size()
      << " bytes, made by:\n//   " << provenance
      << "\n// Regenerate with that command when the URDF or the blob format changes; a host test compares "
         "the two.\n"
      << "#pragma once\n\n#include <array>\n#include <cstdint>\n\nnamespace airec::firmware {\n\n"
      << "inline constexpr std::array<std::uint8_t, " << bytes.size() << "> " << variable << " = {\n";
  char hex[8];
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i % 16 == 0) out << "   ";
    std::snprintf(hex, sizeof hex, " 0x%02x,", bytes[i]);
    out << hex;
    if (i % 16 == 15 || i + 1 == bytes.size()) out << "\n";
  }
  out << "};\n\n}  // namespace airec::firmware\n";
  return out.str();
}

}  // namespace airec::host
