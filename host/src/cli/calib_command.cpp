#include "cli/calib_command.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "airec/core/actuator.hpp"
#include "calibration/calibration_blob_io.hpp"
#include "calibration/gravity_calibration.hpp"
#include "calibration/gravity_calibration_blob.hpp"
#include "calibration/joint_calibration.hpp"
#include "cli/calib_capture_command.hpp"
#include "cli/calib_fit_command.hpp"
#include "cli/calib_joints_command.hpp"
#include "cli/calib_neutral_command.hpp"

namespace airec::host {
namespace {

struct CalibOptions {
  std::string urdf_path;
  std::string neutral_text;
  std::string out_path;
  std::string format = "bin";
  std::string cpp_name = "kLeaderCalibrationBlob";
  bool feedforward = false;
  double alpha = 0.0;
  int servo_model = core::kXm430W350.model_number;
  int first_id = 1;
  std::int64_t serial = -1;  // -1: the current Unix time
  std::string blob_path;
  std::string joints_path;  // a leader joint calibration (`calib joints`): its servos' IDs, zeros, directions
  std::string calib_path;   // a gravity calibration (`calib fit`, `calib neutral`): gravity, neutral, L
};

// The command that reproduces a blob, every option spelled out: the provenance line of a generated header.
std::string reproducing_command(const CalibOptions& o, std::uint64_t serial) {
  std::string c = "airec calib blob --urdf " + o.urdf_path;
  if (!o.neutral_text.empty()) c += " --neutral " + o.neutral_text;
  if (!o.calib_path.empty()) c += " --calib " + o.calib_path;
  if (o.feedforward) c += " --feedforward";
  char alpha[32];
  std::snprintf(alpha, sizeof alpha, "%.9g", o.alpha);
  c += std::string(" --alpha ") + alpha + " --servo-model " + std::to_string(o.servo_model) + " --first-id " +
       std::to_string(o.first_id) + " --serial " + std::to_string(serial) + " --format " + o.format;
  if (o.format == "cpp") c += " --cpp-name " + o.cpp_name;
  if (!o.joints_path.empty()) c += " --joints " + o.joints_path;
  return c + " --out " + o.out_path;
}

// The leader's measured zeros and directions (`airec calib joints --leader-blob`) into the blob's servos,
// joint by joint; false with a message if the file does not fit this arm.
bool apply_leader_joint_calibration(const std::string& path, core::CalibrationData& data,
                                    std::string& error) {
  JointCalibration calibration;
  try {
    calibration = load_joint_calibration(path);
  } catch (const std::exception& e) {
    error = e.what();
    return false;
  }
  if (calibration.side != "leader") {
    error = path + " is a " + calibration.side + " arm's calibration; --joints takes a leader's";
    return false;
  }
  for (int j = 0; j < data.arm.joint_count; ++j) {
    const ServoCalibration* found = nullptr;
    for (const auto& s : calibration.servos)
      if (s.joint == j) found = &s;
    if (found == nullptr) {
      error = path + ": no servo for joint " + std::to_string(j + 1) + " (" +
              data.arm.joints[static_cast<std::size_t>(j)].name.c_str() + ")";
      return false;
    }
    auto& servo = data.servos[static_cast<std::size_t>(j)];
    servo.id = found->id;
    servo.angle_map.zero_ticks = found->map.zero_ticks;
    servo.angle_map.direction = found->map.direction;
  }
  return true;
}

int run_blob(const CalibOptions& o) {
  CalibrationBlobOptions options;
  std::string error;
  if (o.neutral_text.empty() && o.calib_path.empty()) {
    std::cerr << "airec calib blob: --neutral is required (or --calib with a [neutral] table)\n";
    return 2;
  }
  if (!o.neutral_text.empty() && !parse_angle_list(o.neutral_text, "--neutral", options.neutral_rad, error)) {
    std::cerr << "airec calib blob: " << error << "\n";
    return 2;
  }
  // The gravity calibration, if any: checked against the URDF before anything is built from either.
  UrdfLoadResult loaded = load_urdf_arm_file(o.urdf_path);
  if (!loaded.ok) {
    std::cerr << "airec calib blob: " << loaded.error << "\n";
    return 2;
  }
  std::optional<GravityCalibration> gravity_calibration;
  if (!o.calib_path.empty()) {
    try {
      gravity_calibration = load_gravity_calibration(o.calib_path);
      check_matches_arm(*gravity_calibration, loaded.arm, o.calib_path);
    } catch (const std::exception& e) {
      std::cerr << "airec calib blob: " << e.what() << "\n";
      return 2;
    }
    if (o.neutral_text.empty()) {
      if (!gravity_calibration->neutral) {
        std::cerr << "airec calib blob: " << o.calib_path
                  << " has no [neutral]: run `airec calib neutral` on it, or give --neutral\n";
        return 2;
      }
      options.neutral_rad = gravity_calibration->neutral->q_rad;
    }
  }
  if (o.format != "bin" && o.format != "cpp") {
    std::cerr << "airec calib blob: --format is bin or cpp, not '" << o.format << "'\n";
    return 2;
  }
  if (o.servo_model < 0 || o.servo_model > 0xFFFF) {
    std::cerr << "airec calib blob: --servo-model " << o.servo_model << " is not a Model Number\n";
    return 2;
  }
  options.gravity_feedforward = o.feedforward;
  options.limit_shift_alpha = o.alpha;
  options.servo_model_number = static_cast<std::uint16_t>(o.servo_model);
  options.first_servo_id = o.first_id;
  options.created_serial =
      o.serial >= 0 ? static_cast<std::uint64_t>(o.serial) : static_cast<std::uint64_t>(std::time(nullptr));
  CalibrationBuildResult built = calibration_data_from_arm(loaded.arm, options);
  if (!built.ok) {
    std::cerr << "airec calib blob: " << o.urdf_path << ": " << built.error << "\n";
    return 2;
  }
  if (gravity_calibration) {
    // The URDF's note on gravity neutrality is about the nominal masses: the calibrated model's replaces it.
    std::erase_if(built.notes, [](const std::string& n) {
      return n.rfind("the neutral posture is not gravity neutral", 0) == 0;
    });
    try {
      const auto notes = apply_gravity_calibration(
          *gravity_calibration, loaded.arm, o.calib_path,
          o.neutral_text.empty() ? BlobNeutralSource::kCalibration : BlobNeutralSource::kGiven, built.data);
      built.notes.insert(built.notes.begin(), notes.begin(), notes.end());
    } catch (const std::exception& e) {
      std::cerr << "airec calib blob: " << e.what() << "\n";
      return 2;
    }
    std::cerr << "note: gravity parameters from " << o.calib_path << " (calibrated)"
              << (o.neutral_text.empty() ? ", neutral posture and SHC limits from its [neutral]" : "")
              << "\n";
  }
  for (const auto& note : built.notes) std::cerr << "note: " << note << "\n";
  CalibrationBuildResult calibrated = built;
  if (!o.joints_path.empty()) {
    if (!apply_leader_joint_calibration(o.joints_path, calibrated.data, error)) {
      std::cerr << "airec calib blob: " << error << "\n";
      return 2;
    }
  }
  core::BlobStatus status = core::BlobStatus::kOk;
  const std::vector<std::uint8_t> bytes = encode_calibration_blob_bytes(calibrated.data, status);
  if (status != core::BlobStatus::kOk) {
    std::cerr << "airec calib blob: " << describe_blob_status(status, -1) << "\n";
    return 1;
  }
  std::ofstream out(o.out_path, std::ios::binary | std::ios::trunc);
  if (o.format == "bin") {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  } else {
    out << calibration_blob_cpp_header(bytes, o.cpp_name,
                                       reproducing_command(o, calibrated.data.created_serial));
  }
  out.close();
  if (!out) {
    std::cerr << "airec calib blob: " << o.out_path << ": cannot write the file\n";
    return 1;
  }
  std::printf("wrote %s: %zu bytes, %d joints, serial %llu, CRC-32 0x%08x\n", o.out_path.c_str(),
              bytes.size(), calibrated.data.arm.joint_count,
              static_cast<unsigned long long>(calibrated.data.created_serial),
              core::crc32_iso_hdlc(std::span(bytes).subspan(core::blob_layout::kHeaderBytes)));
  return 0;
}

void print_header(const std::vector<std::uint8_t>& b) {
  if (b.size() < core::blob_layout::kHeaderBytes) {
    std::printf("file       %zu bytes (shorter than a header)\n", b.size());
    return;
  }
  auto u32 = [&](std::size_t at) {
    return static_cast<std::uint32_t>(b[at] | (b[at + 1] << 8) | (b[at + 2] << 16)) |
           (static_cast<std::uint32_t>(b[at + 3]) << 24);
  };
  std::printf(
      "file       %zu bytes; header: magic %02x %02x %02x %02x, version %u, size %u, CRC-32 0x%08x "
      "(computed 0x%08x)\n",
      b.size(), b[0], b[1], b[2], b[3], static_cast<unsigned>(b[4] | (b[5] << 8)),
      u32(core::blob_layout::kTotalSize), u32(core::blob_layout::kCrc),
      core::crc32_iso_hdlc(std::span(b).subspan(core::blob_layout::kHeaderBytes)));
}

int run_show(const CalibOptions& o) {
  const BlobFileResult r = read_calibration_blob_file(o.blob_path);
  if (!r.read_ok) {
    std::cerr << "airec calib show: " << r.error << "\n";
    return 2;
  }
  print_header(r.bytes);
  if (r.status != core::BlobStatus::kOk) {
    std::printf("status     REFUSED: %s\n", describe_blob_status(r.status, r.offending_joint).c_str());
    std::cerr << "airec calib show: " << r.error << "\n";
    return 2;
  }
  const core::CalibrationData& d = r.data;
  std::printf("status     ok (the firmware would boot from it)\n");
  std::printf("arm        %s, %d joints, serial %llu\n", d.arm.name.c_str(), d.arm.joint_count,
              static_cast<unsigned long long>(d.created_serial));
  std::printf("gravity    %+.4f %+.4f %+.4f m/s^2\n", static_cast<double>(d.arm.gravity_m_s2.x()),
              static_cast<double>(d.arm.gravity_m_s2.y()), static_cast<double>(d.arm.gravity_m_s2.z()));
  std::printf("SHC        alpha %.3f, gravity feed-forward %s\n\n",
              static_cast<double>(d.shc.limit_shift_alpha), d.shc.gravity_feedforward ? "on" : "off");
  std::printf("%-3s %-10s %-8s %-8s %-8s %-7s %-9s %-7s %-7s %-7s %-3s | %-3s %-5s %-6s %-3s %-5s %s\n", "#",
              "joint", "lower", "upper", "neutral", "mass", "m_grav", "Kp", "Kd", "L_Nm", "on", "id", "model",
              "zero", "dir", "I_lim", "I_lim_A");
  for (int i = 0; i < d.arm.joint_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& j = d.arm.joints[k];
    const auto& s = d.shc.joints[k];
    const auto& servo = d.servos[k];
    // The Current Limit in amperes through the servo model's LSB (2.69 mA on the XM series); "?" for a model
    // the core does not know (the firmware would refuse it).
    const core::ActuatorSpec* spec = core::find_actuator_spec(servo.model_number);
    char current_limit_A[24] = "?";
    if (spec != nullptr)
      std::snprintf(
          current_limit_A, sizeof current_limit_A, "%.3f A",
          static_cast<double>(servo.current_limit_lsb) * static_cast<double>(spec->current_lsb_mA) / 1000.0);
    std::printf(
        "q%-2d %-10s %-+8.4f %-+8.4f %-+8.4f %-7.4f %-9.4f %-7.3f %-7.4f %-7.4f %-3s | %-3u %-5u %-6d %-+3d "
        "%-5u %s\n",
        i + 1, j.name.c_str(), static_cast<double>(j.lower_rad), static_cast<double>(j.upper_rad),
        static_cast<double>(d.shc.neutral_rad[i]), static_cast<double>(j.link_mass_kg),
        static_cast<double>(d.gravity.links[k].mass_kg), static_cast<double>(s.kp_Nm_per_rad),
        static_cast<double>(s.kd_Nm_s_per_rad), static_cast<double>(s.limit_Nm), s.enabled ? "yes" : "no",
        servo.id, servo.model_number, servo.angle_map.zero_ticks, servo.angle_map.direction,
        servo.current_limit_lsb, current_limit_A);
  }
  return 0;
}

}  // namespace

void add_calib_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<CalibOptions>();
  CLI::App* calib =
      app.add_subcommand("calib", "Make and inspect calibration blobs (what the leader firmware boots from)");
  calib->require_subcommand(1);

  CLI::App* blob = calib->add_subcommand("blob",
                                         "Write a calibration blob from a URDF: the arm, its nominal gravity "
                                         "parameters, the paper's SHC defaults\n"
                                         "(L = 5 % of stall torque), the neutral posture, one servo per "
                                         "joint (IDs first-id.., zero at tick 2048). With --calib: the "
                                         "calibrated gravity\n"
                                         "parameters, and its neutral posture and SHC limits.\n"
                                         "Examples:\n"
                                         "  airec calib blob --urdf models/leader_arm.urdf --neutral "
                                         "0,0,0,0,0,0,0,0 --feedforward --out arm.blob\n"
                                         "  airec calib blob --urdf models/leader_arm.urdf --calib "
                                         "leader_gravity.toml --feedforward --out arm.blob");
  blob->add_option("--urdf", options->urdf_path, "URDF file of one arm")->required();
  blob->add_option("--neutral", options->neutral_text,
                   "Neutral posture in rad, one per joint, comma-separated (required without --calib; "
                   "default with --calib: its [neutral] posture and SHC limits)");
  blob->add_option("--out", options->out_path, "Output file")->required();
  blob->add_flag("--feedforward", options->feedforward, "Gravity feed-forward on (the weightless leader)");
  blob->add_option("--alpha", options->alpha, "SHC band shift by tau_g(qn), 0..1 (default 0)");
  blob->add_option("--servo-model", options->servo_model,
                   "Dynamixel Model Number at every joint (default 1020, XM430-W350)");
  blob->add_option("--first-id", options->first_id, "Dynamixel ID of joint 1 (default 1)");
  blob->add_option("--serial", options->serial,
                   "Creation serial stored in the blob (default: Unix time now)");
  blob->add_option("--format", options->format,
                   "bin (the blob) or cpp (a C++ header for a firmware image); default bin");
  blob->add_option("--cpp-name", options->cpp_name,
                   "Variable name for --format cpp (default kLeaderCalibrationBlob)");
  blob->add_option("--joints", options->joints_path,
                   "A leader joint calibration file (`airec calib joints --leader-blob`): each joint's servo "
                   "ID, zero and direction from it instead of the defaults (default: none)");
  blob->add_option("--calib", options->calib_path,
                   "A gravity calibration file (`airec calib fit`): the blob's gravity parameters from it, "
                   "and its [neutral] unless --neutral is given; refused if made for another URDF (default: "
                   "none, the URDF's nominal masses)");
  blob->callback([options, &exit_code] { exit_code = run_blob(*options); });

  CLI::App* show = calib->add_subcommand(
      "show", "Decode a calibration blob, check it as the firmware does and print it (exit 2 if refused)");
  show->add_option("FILE", options->blob_path, "Calibration blob")->required();
  show->callback([options, &exit_code] { exit_code = run_show(*options); });

  add_calib_joints_commands(*calib, exit_code);
  add_calib_fit_commands(*calib, exit_code);
  add_calib_neutral_command(*calib, exit_code);
  add_calib_capture_command(*calib, exit_code);
}

}  // namespace airec::host
