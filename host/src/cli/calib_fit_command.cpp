#include "cli/calib_fit_command.hpp"
#include "cli/calib_neutral_command.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/fnv1a.hpp"
#include "calibration/gravity_calibration.hpp"
#include "calibration/gravity_fit.hpp"
#include "calibration/gravity_samples.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {
namespace {

struct FitOptions {
  std::string urdf_path;
  std::string data_path;
  std::string out_path;
  std::string calib_path;
  std::string plot_path;
  std::string torque_constants_text;
  bool no_offset = false;
  bool no_friction = false;
  bool fit_torque_scale = false;
  double prior_fraction = 0.3;
  double huber_sigma = 2.5;
  double max_rms_Nm = 0.0;  // validate: 0 = report only
};

bool load_arm(const std::string& path, UrdfArm& arm, const char* command) {
  UrdfLoadResult r = load_urdf_arm_file(path);
  if (!r.ok) {
    std::cerr << "airec calib " << command << ": " << r.error << "\n";
    return false;
  }
  arm = std::move(r.arm);
  return true;
}

bool parse_torque_constants(const std::string& text, std::size_t joints, std::vector<double>& out,
                            std::string& error) {
  out.clear();
  if (text.empty()) return true;
  if (!parse_angle_list(text, "--torque-constant-Nm-per-A", out, error)) return false;
  for (const double v : out)
    if (v <= 0.0) {
      error = "--torque-constant-Nm-per-A: every value must be > 0 N.m/A";
      return false;
    }
  if (out.size() == 1) out.assign(joints, out.front());
  if (out.size() != joints) {
    error = "--torque-constant-Nm-per-A: " + std::to_string(out.size()) + " values for " +
            std::to_string(joints) + " joints (give one for all, or one per joint)";
    return false;
  }
  return true;
}

bool load_samples(const FitOptions& o, const UrdfArm& arm, GravitySampleSet& set, const char* command) {
  GravitySampleReadOptions read;
  read.expected_joints = arm.joint_names;
  std::string error;
  if (!parse_torque_constants(o.torque_constants_text, arm.joint_names.size(), read.torque_constant_Nm_per_A,
                              error)) {
    std::cerr << "airec calib " << command << ": " << error << "\n";
    return false;
  }
  try {
    set = load_gravity_samples(o.data_path, read);
  } catch (const GravitySampleError& e) {
    std::cerr << "airec calib " << command << ": " << e.what() << "\n";
    return false;
  }
  if (set.samples.empty()) {
    std::cerr << "airec calib " << command << ": " << o.data_path << ": no samples (a header only)\n";
    return false;
  }
  return true;
}

// FNV-1a 64 of a file's bytes, 16 hex digits: which data a calibration came from.
std::string file_hash(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  Fnv1a64 h;
  char c;
  while (f.get(c)) h.byte(static_cast<std::uint8_t>(c));
  return h.hex();
}

void print_fit_report(const GravityFitResult& r, const UrdfArm& arm, const GravitySampleSet& data) {
  const GravityCalibration& c = r.calibration;
  const IdentifiabilityReport& id = r.identifiability;
  int up = 0;
  for (const auto& s : data.samples) up += s.direction > 0;
  std::printf("samples    %zu (%d approached from below, %zu from above), %zu joints\n", data.samples.size(),
              up, data.samples.size() - static_cast<std::size_t>(up), arm.joint_names.size());
  std::printf("noise      %.4f N.m (robust estimate from the residuals)\n", r.noise_sigma_Nm);
  std::printf("identified %d of %zu parameters (this arm's kinematics allow %d), condition number %.1f\n",
              id.rank, id.parameter_names.size(), id.structural_rank, id.condition_number);
  if (!id.null_combinations.empty()) {
    std::printf("not identifiable from any pose (held at the URDF prior):\n");
    for (const auto& n : id.null_combinations) std::printf("  %s\n", n.c_str());
  }
  std::printf("solve      %.3f s (Ceres and the covariance)\n\n", r.solve_time_s);
  std::printf("%-10s %14s %12s %14s %12s\n", "joint", "residual_Nm", "offset_Nm", "coulomb_Nm", "tau_scale");
  for (std::size_t j = 0; j < c.joints.size(); ++j)
    std::printf("%-10s %14.4f %+12.4f %14.4f %12.4f\n", c.joint_names[j].c_str(), c.report.residual_rms_Nm[j],
                c.joints[j].offset_Nm, c.joints[j].coulomb_Nm, c.joints[j].torque_scale);
  std::printf("\n%-8s %12s %12s %s\n", "param", "value", "std_dev", "");
  for (const IdentifiedParameter& p : c.report.parameters)
    std::printf("%-8s %+12.5f %12.5f %s\n", p.name.c_str(), p.value, p.std_dev,
                p.identifiable ? "" : "(in a combination the data cannot see: leans on the URDF prior)");
}

int run_fit(const FitOptions& o) {
  if (!(o.prior_fraction >= 0.01 && o.prior_fraction <= 10.0)) {
    std::cerr << "airec calib fit: --prior-fraction " << o.prior_fraction << " is outside 0.01..10\n";
    return 2;
  }
  if (!(o.huber_sigma >= 0.5 && o.huber_sigma <= 100.0)) {
    std::cerr << "airec calib fit: --huber-sigma " << o.huber_sigma << " is outside 0.5..100\n";
    return 2;
  }
  UrdfArm arm;
  if (!load_arm(o.urdf_path, arm, "fit")) return 2;
  GravitySampleSet data;
  if (!load_samples(o, arm, data, "fit")) return 2;
  GravityFitOptions fit;
  fit.fit_offset = !o.no_offset;
  fit.fit_friction = !o.no_friction;
  fit.fit_torque_scale = o.fit_torque_scale;
  fit.prior_fraction = o.prior_fraction;
  fit.huber_threshold_sigma = o.huber_sigma;
  GravityFitResult r;
  try {
    r = fit_gravity(arm, data, fit);
  } catch (const std::exception& e) {
    std::cerr << "airec calib fit: " << e.what() << "\n";
    return 2;
  }
  if (!r.ok) {
    std::cerr << "airec calib fit: " << o.data_path << ": " << r.error << "\nno calibration written\n";
    return 2;
  }
  r.calibration.kinematics_hash = kinematics_hash(arm);
  r.calibration.data_source = o.data_path + " (fnv1a64 " + file_hash(o.data_path) + ")";
  print_fit_report(r, arm, data);
  try {
    save_gravity_calibration(r.calibration, o.out_path);
  } catch (const std::exception& e) {
    std::cerr << "airec calib fit: " << e.what() << "\n";
    return 1;
  }
  std::printf("\nwrote %s\n", o.out_path.c_str());
  if (!o.plot_path.empty()) {
    std::ofstream f(o.plot_path, std::ios::binary | std::ios::trunc);
    f << predicted_vs_measured_svg(data, r.predicted_Nm, arm.robot_name + " (fit data)");
    if (!f) {
      std::cerr << "airec calib fit: cannot write " << o.plot_path << "\n";
      return 1;
    }
    std::printf("wrote %s\n", o.plot_path.c_str());
  }
  return 0;
}

int run_validate(const FitOptions& o) {
  UrdfArm arm;
  if (!load_arm(o.urdf_path, arm, "validate")) return 2;
  GravityCalibration c;
  try {
    c = load_gravity_calibration(o.calib_path);
    check_matches_arm(c, arm, o.calib_path);
  } catch (const std::exception& e) {
    std::cerr << "airec calib validate: " << e.what() << "\n";
    return 2;
  }
  GravitySampleSet data;
  if (!load_samples(o, arm, data, "validate")) return 2;
  const std::vector<JointValidation> v = validate_gravity(arm, c, data);
  std::printf("%zu samples of %s against %s\n\n", data.samples.size(), o.data_path.c_str(),
              o.calib_path.c_str());
  std::printf("%-10s %12s %12s %12s %16s\n", "joint", "rms_Nm", "max_Nm", "bias_Nm", "urdf_rms_Nm");
  bool within = true;
  for (const JointValidation& j : v) {
    std::printf("%-10s %12.4f %12.4f %+12.4f %16.4f\n", j.joint.c_str(), j.rms_error_Nm, j.max_abs_error_Nm,
                j.mean_error_Nm, j.nominal_rms_error_Nm);
    if (o.max_rms_Nm > 0.0 && j.rms_error_Nm > o.max_rms_Nm) within = false;
  }
  std::printf("\n(urdf_rms_Nm: the URDF's nominal model, no offset or friction, on the same samples)\n");
  if (!o.plot_path.empty()) {
    core::GravityModel<double> g = calibrated_gravity_model(arm, c);
    std::vector<std::vector<double>> predicted;
    for (const auto& s : data.samples)
      predicted.push_back(predicted_measured_torque_Nm(g, c, s.q_rad, s.direction));
    std::ofstream f(o.plot_path, std::ios::binary | std::ios::trunc);
    f << predicted_vs_measured_svg(data, predicted, arm.robot_name + " (held-out data)");
  }
  if (!within) {
    std::printf("FAIL: a joint's rms error is above --max-rms-Nm %.4f\n", o.max_rms_Nm);
    return 1;
  }
  return 0;
}

void add_data_options(CLI::App& cmd, FitOptions& o) {
  cmd.add_option("--urdf", o.urdf_path, "URDF of the arm (its chain's joint names are the CSV's columns)")
      ->required();
  cmd.add_option("--data", o.data_path,
                 "Gravity samples, CSV (`airec calib capture`; docs/calibration.md \"Gravity samples, CSV\")")
      ->required();
  cmd.add_option(
      "--torque-constant-Nm-per-A", o.torque_constants_text,
      "N.m per A, one for all joints or one per joint: lets current_<joint> columns (A) stand in for "
      "tau_<joint> (default: none, current columns refused)");
  cmd.add_option("--plot", o.plot_path,
                 "Also write predicted vs measured torque per joint as an SVG (default: none)");
}

}  // namespace

void add_calib_fit_commands(CLI::App& calib, int& exit_code) {
  auto o = std::make_shared<FitOptions>();
  CLI::App* fit =
      calib.add_subcommand("fit",
                           "Identify the arm's gravity model from its own samples (Ceres): the identifiable "
                           "link masses and first\n"
                           "moments (the rest held at the URDF, a weighted prior), per joint a torque offset "
                           "and Coulomb friction\n"
                           "(from the two approach directions), optionally a current->torque scale. Robust "
                           "(Huber) loss, masses >= 0.\n"
                           "Prints residuals, standard deviations (ceres::Covariance), the condition number "
                           "and what the data cannot\n"
                           "identify; exit 2 and no file when the data cannot identify what the arm allows.\n"
                           "Example:\n"
                           "  airec calib fit --urdf models/leader_arm.urdf --data left.csv --out "
                           "left_gravity.toml --plot left.svg");
  add_data_options(*fit, *o);
  fit->add_option("--out", o->out_path, "The calibration file to write (TOML)")->required();
  fit->add_flag("--no-offset", o->no_offset, "Do not fit a per-joint torque offset (default: fit it)");
  fit->add_flag("--no-friction", o->no_friction,
                "Do not fit Coulomb friction (default: fit it; needs both approach directions)");
  fit->add_flag(
      "--fit-torque-scale", o->fit_torque_scale,
      "Fit a per-joint current->torque scale, 1 +- 0.1 prior (default: off; it trades off against the "
      "masses, so only the prior pins it)");
  fit->add_option(
      "--prior-fraction", o->prior_fraction,
      "How far the URDF's masses and first moments are trusted, as a fraction, 0.01..10 (default 0.3)");
  fit->add_option("--huber-sigma", o->huber_sigma,
                  "Huber loss threshold in noise standard deviations, 0.5..100 (default 2.5)");
  fit->callback([o, &exit_code] { exit_code = run_fit(*o); });

  CLI::App* validate = calib.add_subcommand(
      "validate",
      "Torque prediction error per joint of a gravity calibration on held-out samples (and the URDF "
      "model's,\n"
      "for comparison). Exit 1 if --max-rms-Nm is given and a joint exceeds it.\n"
      "Example:\n"
      "  airec calib validate --urdf models/leader_arm.urdf --calib left_gravity.toml --data held_out.csv");
  add_data_options(*validate, *o);
  validate->add_option("--calib", o->calib_path, "The gravity calibration (`airec calib fit`)")->required();
  validate
      ->add_option("--max-rms-Nm", o->max_rms_Nm,
                   "Fail (exit 1) when a joint's rms error exceeds this, N.m (default 0: report only)")
      ->check(CLI::NonNegativeNumber);
  validate->callback([o, &exit_code] { exit_code = run_validate(*o); });
}

}  // namespace airec::host
