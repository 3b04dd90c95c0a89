#include "cli/model_command.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "airec/core/gravity_model.hpp"
#include "calibration/gravity_calibration.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {
namespace {

struct ModelOptions {
  std::string urdf_path;
  std::string q_text;
  std::string calib_path;  // a gravity calibration (`airec calib fit`): its parameters instead of the URDF's
  bool json = false;
};

// Parses "a,b,c" into numbers; returns false with a message naming the offending field.
bool parse_number_list(const std::string& text, std::vector<double>& values, std::string& error) {
  values.clear();
  std::stringstream ss(text);
  std::string field;
  int index = 0;
  while (std::getline(ss, field, ',')) {
    ++index;
    const auto first = field.find_first_not_of(" \t");
    const auto last = field.find_last_not_of(" \t");
    const std::string trimmed = first == std::string::npos ? "" : field.substr(first, last - first + 1);
    char* end = nullptr;
    const double v = std::strtod(trimmed.c_str(), &end);
    if (trimmed.empty() || end == nullptr || *end != '\0' || !std::isfinite(v)) {
      error = "value " + std::to_string(index) + " of --q ('" + trimmed + "') is not a finite number";
      return false;
    }
    values.push_back(v);
  }
  if (!text.empty() && text.back() == ',') {
    error = "--q ends with a comma: value " + std::to_string(index + 1) + " is missing";
    return false;
  }
  return true;
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string vec_json(const core::Vec3<double>& v) {
  return "[" + fmt(v.x()) + ", " + fmt(v.y()) + ", " + fmt(v.z()) + "]";
}

bool load(const ModelOptions& o, UrdfArm& arm) {
  UrdfLoadResult r = load_urdf_arm_file(o.urdf_path);
  if (!r.ok) {
    std::cerr << "airec model: " << r.error << "\n";
    return false;
  }
  arm = std::move(r.arm);
  return true;
}

int run_info(const ModelOptions& o) {
  UrdfArm arm;
  if (!load(o, arm)) return 2;
  const auto& m = arm.model;
  double total_mass = 0.0;
  for (int i = 0; i < m.joint_count; ++i) total_mass += m.joints[static_cast<std::size_t>(i)].link_mass_kg;
  if (o.json) {
    std::cout << "{\n  \"robot\": \"" << json_escape(arm.robot_name) << "\",\n  \"base_link\": \""
              << json_escape(arm.base_link) << "\",\n  \"joint_count\": " << m.joint_count
              << ",\n  \"moving_mass_kg\": " << fmt(total_mass) << ",\n  \"joints\": [\n";
    for (int i = 0; i < m.joint_count; ++i) {
      const auto& j = m.joints[static_cast<std::size_t>(i)];
      std::cout << "    {\"name\": \"" << json_escape(j.name.c_str()) << "\", \"child_link\": \""
                << json_escape(j.child_link.c_str()) << "\", \"axis\": " << vec_json(j.axis)
                << ", \"origin_xyz_m\": " << vec_json(j.origin_xyz_m)
                << ", \"lower_rad\": " << fmt(j.lower_rad) << ", \"upper_rad\": " << fmt(j.upper_rad)
                << ", \"max_velocity_rad_s\": " << fmt(j.max_velocity_rad_s)
                << ", \"max_effort_Nm\": " << fmt(j.max_effort_Nm)
                << ", \"link_mass_kg\": " << fmt(j.link_mass_kg)
                << ", \"link_com_m\": " << vec_json(j.link_com_m) << "}" << (i + 1 < m.joint_count ? "," : "")
                << "\n";
    }
    std::cout << "  ],\n  \"gripper\": ";
    if (arm.has_gripper) {
      std::cout << "{\"name\": \"" << json_escape(arm.gripper.name) << "\", \"type\": \"" << arm.gripper.type
                << "\", \"lower\": " << fmt(arm.gripper.lower) << ", \"upper\": " << fmt(arm.gripper.upper)
                << "}";
    } else {
      std::cout << "null";
    }
    std::cout << "\n}\n";
    return 0;
  }
  std::printf("robot      %s\nbase link  %s\njoints     %d (revolute chain; gripper handled apart)\n",
              arm.robot_name.c_str(), arm.base_link.c_str(), m.joint_count);
  std::printf("moving mass %.4f kg (links, with everything fixed to them lumped in)\n\n", total_mass);
  std::printf("%-3s %-14s %-16s %-10s %-10s %-9s %-9s %-9s %s\n", "#", "joint", "axis", "lower_rad",
              "upper_rad", "vel_rad_s", "effort_Nm", "mass_kg", "com_m (in joint frame)");
  for (int i = 0; i < m.joint_count; ++i) {
    const auto& j = m.joints[static_cast<std::size_t>(i)];
    char axis[48];
    std::snprintf(axis, sizeof axis, "%+.3g %+.3g %+.3g", j.axis.x(), j.axis.y(), j.axis.z());
    std::printf("q%-2d %-14s %-16s %-10.4f %-10.4f %-9.3f %-9.3f %-9.4f %+.4f %+.4f %+.4f\n", i + 1,
                j.name.c_str(), axis, j.lower_rad, j.upper_rad, j.max_velocity_rad_s, j.max_effort_Nm,
                j.link_mass_kg, j.link_com_m.x(), j.link_com_m.y(), j.link_com_m.z());
  }
  if (arm.has_gripper) {
    std::printf("\ngripper    %s (%s, %.4g .. %.4g; its mass at zero position is lumped into q%d)\n",
                arm.gripper.name.c_str(), arm.gripper.type.c_str(), arm.gripper.lower, arm.gripper.upper,
                m.joint_count);
  } else {
    std::printf("\ngripper    none (no joint whose name contains 'gripper')\n");
  }
  for (const auto& note : arm.notes) std::printf("note: %s\n", note.c_str());
  return 0;
}

int run_gravity(const ModelOptions& o) {
  UrdfArm arm;
  if (!load(o, arm)) return 2;
  std::vector<double> values;
  std::string error;
  if (!parse_number_list(o.q_text, values, error)) {
    std::cerr << "airec model gravity: " << error << "\n";
    return 2;
  }
  const int n = arm.model.joint_count;
  if (static_cast<int>(values.size()) != n) {
    std::cerr << "airec model gravity: --q has " << values.size() << " value(s) but the arm in "
              << o.urdf_path << " has " << n << " joints (" << arm.joint_names.front() << " .. "
              << arm.joint_names.back() << "); give one angle in rad per joint, in chain order\n";
    return 2;
  }
  core::GravityModel<double> gravity;
  const core::Status s = gravity.configure(arm.model);
  if (s != core::Status::kOk) {
    std::cerr << "airec model gravity: " << core::to_string(s) << "\n";
    return 2;
  }
  const bool calibrated = !o.calib_path.empty();
  if (calibrated) {
    try {
      const GravityCalibration calibration = load_gravity_calibration(o.calib_path);
      check_matches_arm(calibration, arm, o.calib_path);
      gravity = calibrated_gravity_model(arm, calibration);
    } catch (const std::exception& e) {
      std::cerr << "airec model gravity: " << e.what() << "\n";
      return 2;
    }
  }
  core::JointVec<double> q = core::JointVec<double>::Zero();
  for (int i = 0; i < n; ++i) q[i] = values[static_cast<std::size_t>(i)];
  // The torque is computed anyway (the model is defined everywhere), but a posture the arm cannot take is
  // most often a sign flipped or a joint skipped: say so.
  for (int i = 0; i < n; ++i) {
    const auto& j = arm.model.joints[static_cast<std::size_t>(i)];
    if (q[i] < j.lower_rad || q[i] > j.upper_rad)
      std::fprintf(
          stderr, "airec model gravity: warning: %s = %.9g rad is outside its URDF limits [%.9g, %.9g] rad\n",
          arm.joint_names[static_cast<std::size_t>(i)].c_str(), q[i], j.lower_rad, j.upper_rad);
  }
  core::JointVec<double> tau;
  gravity.torques_Nm(q, tau);
  if (o.json) {
    std::cout << "{\"unit\": \"N.m\", \"model\": \""
              << (calibrated ? "calibrated: " + json_escape(o.calib_path) : std::string("urdf nominal"))
              << "\", \"gravity_torque\": {";
    for (int i = 0; i < n; ++i) {
      std::cout << (i ? ", " : "") << "\"" << json_escape(arm.joint_names[static_cast<std::size_t>(i)])
                << "\": " << fmt(tau[i]);
    }
    std::cout << "}}\n";
  } else {
    const std::string source =
        calibrated ? "the calibrated model in " + o.calib_path : std::string("the URDF's nominal masses");
    std::printf("# tau_g from %s\n", source.c_str());
    for (int i = 0; i < n; ++i)
      std::printf("%s %.9g N·m\n", arm.joint_names[static_cast<std::size_t>(i)].c_str(), tau[i]);
  }
  return 0;
}

}  // namespace

void add_model_command(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<ModelOptions>();
  CLI::App* model = app.add_subcommand("model", "Inspect an arm model (URDF) as the control core sees it");
  model->require_subcommand(1);

  CLI::App* info = model->add_subcommand(
      "info",
      "Print the arm chain: joints in order, axes, limits, velocity and effort limits, link masses and "
      "centres of\n"
      "mass (fixed links lumped in; the gripper at its zero position lumped into the last link).");
  info->add_option("--urdf", options->urdf_path, "URDF file of one arm")->required();
  info->add_flag("--json", options->json, "Machine-readable output");
  info->callback([options, &exit_code] { exit_code = run_info(*options); });

  CLI::App* gravity =
      model->add_subcommand("gravity",
                            "Print the gravity torque tau_g(q) in N.m per joint: the torque each joint must "
                            "apply to hold the arm still\n"
                            "at posture q (gravity along -z of the URDF's root link). Example:\n"
                            "  airec model gravity --urdf models/leader_arm.urdf --q 0,0.5,0,-1.2,0,0,0,0");
  gravity->add_option("--urdf", options->urdf_path, "URDF file of one arm")->required();
  gravity
      ->add_option("--q", options->q_text,
                   "Joint angles in rad, comma-separated, one per joint in chain order")
      ->required();
  gravity->add_option("--calib", options->calib_path,
                      "A gravity calibration file (`airec calib fit`): the calibrated tau_g, refused if made "
                      "for another URDF (default: none, the URDF's nominal masses)");
  gravity->add_flag("--json", options->json, "Machine-readable output");
  gravity->callback([options, &exit_code] { exit_code = run_gravity(*options); });
}

}  // namespace airec::host
