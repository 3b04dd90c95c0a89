#include "calibration/gravity_fit.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <sstream>

#include <ceres/ceres.h>

#include "calibration/gravity_torque_cost.hpp"
#include "calibration/joint_calibration.hpp"
#include "calibration/parameter_prior_cost.hpp"

namespace airec::host {
namespace {

constexpr int kPerLink = core::kGravityParametersPerLink;

core::JointVec<double> joint_vec(const std::vector<double>& q_rad) {
  core::JointVec<double> q = core::JointVec<double>::Zero();
  for (std::size_t i = 0; i < q_rad.size() && i < static_cast<std::size_t>(core::kMaxJoints); ++i)
    q[static_cast<Eigen::Index>(i)] = q_rad[i];
  return q;
}

// The joints' rows of the gravity regressor at q: n x 4n.
Eigen::MatrixXd regressor_at(const core::GravityModel<double>& gravity, const std::vector<double>& q_rad) {
  const int n = gravity.joint_count();
  core::ChainPose<double> pose;
  core::compute_chain_pose(gravity.model(), joint_vec(q_rad), pose, false);
  core::GravityRegressor<double> y;
  gravity.regressor(pose, y);
  return y.topLeftCorner(n, kPerLink * n);
}

std::vector<std::string> parameter_names(int n, const GravityFitOptions& o) {
  std::vector<std::string> names;
  for (int l = 1; l <= n; ++l) {
    const std::string s = std::to_string(l);
    names.insert(names.end(), {"m" + s, "hx" + s, "hy" + s, "hz" + s});
  }
  if (o.fit_offset)
    for (int j = 1; j <= n; ++j) names.push_back("offset" + std::to_string(j));
  if (o.fit_friction)
    for (int j = 1; j <= n; ++j) names.push_back("coulomb" + std::to_string(j));
  return names;
}

core::GravityModel<double> nominal_model(const UrdfArm& arm) {
  core::GravityModel<double> g;
  if (g.configure(arm.model) != core::Status::kOk)
    throw std::runtime_error("the URDF's arm is not a valid chain for the gravity model");
  return g;
}

struct RankAnalysis {
  int rank = 0;
  double condition_number = 0.0;
  std::vector<bool> identifiable;
  std::vector<std::string> null_combinations;
};

RankAnalysis analyse_rank(const Eigen::MatrixXd& w, const std::vector<std::string>& names, double tolerance) {
  RankAnalysis r;
  const Eigen::Index p = w.cols();
  r.identifiable.assign(static_cast<std::size_t>(p), false);
  // Column scaling: metres and kilograms, N.m offsets: each column to unit norm, so the singular values
  // compare directions, not units. A zero column is a parameter no pose moves.
  std::vector<Eigen::Index> live;
  for (Eigen::Index c = 0; c < p; ++c) {
    if (w.col(c).norm() > 1e-12) {
      live.push_back(c);
    } else {
      r.null_combinations.push_back(names[static_cast<std::size_t>(c)] + " (no pose moves it)");
    }
  }
  if (live.empty()) return r;
  Eigen::MatrixXd scaled(w.rows(), static_cast<Eigen::Index>(live.size()));
  for (std::size_t k = 0; k < live.size(); ++k)
    scaled.col(static_cast<Eigen::Index>(k)) = w.col(live[k]) / w.col(live[k]).norm();
  // Full V: with fewer rows than columns the thin V lacks the null directions, which are what is reported.
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double s_max = s.size() > 0 ? s[0] : 0.0;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s[i] > tolerance * s_max) ++r.rank;
  r.condition_number = r.rank > 0 ? s_max / s[r.rank - 1] : 0.0;
  const Eigen::MatrixXd& v = svd.matrixV();
  const Eigen::Index live_count = static_cast<Eigen::Index>(live.size());
  for (Eigen::Index k = 0; k < live_count; ++k) {
    double in_null = 0.0;
    for (Eigen::Index c = r.rank; c < live_count; ++c) in_null += v(k, c) * v(k, c);
    r.identifiable[static_cast<std::size_t>(live[static_cast<std::size_t>(k)])] = std::sqrt(in_null) < 1e-3;
  }
  for (Eigen::Index c = r.rank; c < live_count; ++c) {
    std::vector<std::pair<double, Eigen::Index>> terms;
    for (Eigen::Index k = 0; k < live_count; ++k)
      if (std::fabs(v(k, c)) > 0.05) terms.emplace_back(v(k, c), live[static_cast<std::size_t>(k)]);
    std::sort(terms.begin(), terms.end(),
              [](const auto& a, const auto& b) { return std::fabs(a.first) > std::fabs(b.first); });
    const double sign = terms.empty() || terms.front().first > 0 ? 1.0 : -1.0;
    std::string text;
    for (std::size_t t = 0; t < terms.size() && t < 6; ++t) {
      const double coefficient = sign * terms[t].first;
      char buf[96];
      std::snprintf(buf, sizeof buf, "%s%.2f %s",
                    t == 0 ? (coefficient < 0 ? "-" : "") : (coefficient < 0 ? " - " : " + "),
                    std::fabs(coefficient), names[static_cast<std::size_t>(terms[t].second)].c_str());
      text += buf;
    }
    if (terms.size() > 6) text += " + ...";
    r.null_combinations.push_back(text + " (column-scaled)");
  }
  return r;
}

// Postures spread over the joint limits, both directions: what a rich capture reaches.
std::vector<GravitySample> rich_pose_set(const UrdfArm& arm, int count) {
  std::mt19937_64 rng(12345);
  std::vector<GravitySample> out;
  const int n = arm.model.joint_count;
  for (int k = 0; k < count; ++k) {
    GravitySample s;
    s.pose = k;
    s.direction = (k % 2 == 0) ? 1 : -1;
    for (int j = 0; j < n; ++j) {
      const auto& spec = arm.model.joints[static_cast<std::size_t>(j)];
      std::uniform_real_distribution<double> u(std::max(spec.lower_rad, -3.0), std::min(spec.upper_rad, 3.0));
      s.q_rad.push_back(u(rng));
    }
    s.tau_Nm.assign(static_cast<std::size_t>(n), 0.0);
    out.push_back(std::move(s));
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string fmt(double v, const char* f = "%.4g") {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

Eigen::MatrixXd stacked_design_matrix(const core::GravityModel<double>& gravity,
                                      const std::vector<GravitySample>& samples, const GravityFitOptions& o) {
  const int n = gravity.joint_count();
  const int p = kPerLink * n + (o.fit_offset ? n : 0) + (o.fit_friction ? n : 0);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(samples.size()) * n, p);
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const Eigen::MatrixXd y = regressor_at(gravity, samples[s].q_rad);
    const Eigen::Index row = static_cast<Eigen::Index>(s) * n;
    w.block(row, 0, n, kPerLink * n) = y;
    int col = kPerLink * n;
    if (o.fit_offset) {
      for (int j = 0; j < n; ++j) w(row + j, col + j) = 1.0;
      col += n;
    }
    if (o.fit_friction)
      for (int j = 0; j < n; ++j) w(row + j, col + j) = samples[s].direction;
  }
  return w;
}

namespace {

// analyse_identifiability for the samples' design matrix w (stacked_design_matrix), which the fit reuses.
IdentifiabilityReport identifiability_of(const UrdfArm& arm, const core::GravityModel<double>& gravity,
                                         const Eigen::MatrixXd& w, const GravityFitOptions& o) {
  IdentifiabilityReport report;
  report.parameter_names = parameter_names(arm.model.joint_count, o);
  const RankAnalysis data = analyse_rank(w, report.parameter_names, o.rank_tolerance);
  const RankAnalysis rich = analyse_rank(stacked_design_matrix(gravity, rich_pose_set(arm, 400), o),
                                         report.parameter_names, o.rank_tolerance);
  report.rank = data.rank;
  report.structural_rank = rich.rank;
  report.condition_number = data.condition_number;
  report.identifiable = data.identifiable;
  report.null_combinations = data.null_combinations;
  for (std::size_t i = 0; i < report.parameter_names.size(); ++i)
    if (rich.identifiable[i] && !data.identifiable[i]) report.missing.push_back(report.parameter_names[i]);
  return report;
}

}  // namespace

IdentifiabilityReport analyse_identifiability(const UrdfArm& arm, const std::vector<GravitySample>& samples,
                                              const GravityFitOptions& o) {
  const core::GravityModel<double> gravity = nominal_model(arm);
  return identifiability_of(arm, gravity, stacked_design_matrix(gravity, samples, o), o);
}

std::vector<double> predicted_measured_torque_Nm(const core::GravityModel<double>& gravity,
                                                 const GravityCalibration& c,
                                                 const std::vector<double>& q_rad, int direction) {
  core::JointVec<double> tau;
  gravity.torques_Nm(joint_vec(q_rad), tau);
  const int n = gravity.joint_count();
  std::vector<double> out(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const JointTorqueTerms& t = c.joints[static_cast<std::size_t>(j)];
    out[static_cast<std::size_t>(j)] = (tau[j] + t.offset_Nm + direction * t.coulomb_Nm) / t.torque_scale;
  }
  return out;
}

GravityFitResult fit_gravity(const UrdfArm& arm, const GravitySampleSet& data, const GravityFitOptions& o) {
  GravityFitResult result;
  const int n = arm.model.joint_count;
  const auto nj = static_cast<std::size_t>(n);
  if (data.joint_names != arm.joint_names) {
    result.error = "the samples' joints are not the URDF chain's";
    return result;
  }
  const std::vector<GravitySample>& samples = data.samples;
  bool has_up = false, has_down = false;
  for (const auto& s : samples) (s.direction > 0 ? has_up : has_down) = true;
  if (o.fit_friction && !(has_up && has_down)) {
    result.error =
        "Coulomb friction needs poses approached from both directions (capture does both); the data has " +
        std::string(has_up     ? "only +1"
                    : has_down ? "only -1"
                               : "no") +
        " rows. Fit without it: --no-friction";
    return result;
  }
  const core::GravityModel<double> nominal = nominal_model(arm);
  // The design matrix: its rank says what the data identify, its rows are the residuals' regressors.
  const Eigen::MatrixXd w = stacked_design_matrix(nominal, samples, o);
  result.identifiability = identifiability_of(arm, nominal, w, o);
  const IdentifiabilityReport& id = result.identifiability;
  if (!id.missing.empty() || id.rank < id.structural_rank) {
    std::string list;
    for (const auto& m : id.missing) list += (list.empty() ? "" : ", ") + m;
    result.error = std::to_string(samples.size()) + " samples identify " + std::to_string(id.rank) +
                   " of the " + std::to_string(id.structural_rank) +
                   " parameter combinations this arm's kinematics allow (too few or degenerate poses)" +
                   (list.empty() ? "" : "; not identified: " + list) +
                   ". Capture more poses spread over the joint ranges (airec calib capture --poses 200)";
    return result;
  }

  // A first, plain least-squares pass (minimum norm over the identifiable directions) estimates the torque
  // noise, robustly: sigma = 1.4826 MAD of its residuals, corrected for the fitted degrees of freedom.
  Eigen::VectorXd b(w.rows());
  for (std::size_t s = 0; s < samples.size(); ++s)
    for (int j = 0; j < n; ++j)
      b[static_cast<Eigen::Index>(s) * n + j] = samples[s].tau_Nm[static_cast<std::size_t>(j)];
  Eigen::BDCSVD<Eigen::MatrixXd> svd(w, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(o.rank_tolerance);
  const Eigen::VectorXd residual = w * svd.solve(b) - b;
  std::vector<double> abs_residual(static_cast<std::size_t>(residual.size()));
  for (Eigen::Index i = 0; i < residual.size(); ++i)
    abs_residual[static_cast<std::size_t>(i)] = std::fabs(residual[i]);
  const double dof_correction = std::sqrt(static_cast<double>(w.rows()) /
                                          std::max<double>(1.0, static_cast<double>(w.rows() - id.rank)));
  const double sigma = std::max(1.4826 * median(abs_residual) * dof_correction, 1e-4);
  result.noise_sigma_Nm = sigma;

  // The problem, every term in standard deviations.
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> theta(static_cast<std::size_t>(kPerLink * n)), theta_prior, width;
  const core::GravityParameters<double> urdf = core::GravityParameters<double>::from_model(arm.model);
  for (int l = 0; l < n; ++l) {
    const auto& link = urdf.links[static_cast<std::size_t>(l)];
    const double mass_width = std::max(o.prior_fraction * link.mass_kg, o.min_mass_width_kg);
    const double moment_width =
        o.prior_fraction * link.first_moment_kg_m.norm() + mass_width * o.min_length_width_m;
    theta_prior.insert(theta_prior.end(), {link.mass_kg, link.first_moment_kg_m.x(),
                                           link.first_moment_kg_m.y(), link.first_moment_kg_m.z()});
    width.insert(width.end(), {mass_width, moment_width, moment_width, moment_width});
  }
  theta = theta_prior;
  std::vector<double> offset(nj, 0.0), friction(nj, 0.0), scale(nj, 1.0);
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  for (std::size_t si = 0; si < samples.size(); ++si) {
    const GravitySample& s = samples[si];
    for (int j = 0; j < n; ++j) {
      const Eigen::Index at = static_cast<Eigen::Index>(si) * n + j;
      std::vector<double> row(static_cast<std::size_t>(kPerLink * n));
      for (int c = 0; c < kPerLink * n; ++c) row[static_cast<std::size_t>(c)] = w(at, c);
      const auto k = static_cast<std::size_t>(j);
      problem.AddResidualBlock(new GravityTorqueCost(std::move(row), s.tau_Nm[k], s.direction, sigma),
                               new ceres::HuberLoss(o.huber_threshold_sigma), theta.data(), &offset[k],
                               &friction[k], &scale[k]);
    }
  }
  problem.AddResidualBlock(new ParameterPriorCost(theta_prior, width), nullptr, theta.data());
  for (int l = 0; l < n; ++l) problem.SetParameterLowerBound(theta.data(), kPerLink * l, 0.0);
  for (std::size_t j = 0; j < nj; ++j) {
    if (!o.fit_offset) problem.SetParameterBlockConstant(&offset[j]);
    if (o.fit_friction) {
      problem.SetParameterLowerBound(&friction[j], 0, 0.0);
    } else {
      problem.SetParameterBlockConstant(&friction[j]);
    }
    if (o.fit_torque_scale) {
      problem.AddResidualBlock(new ParameterPriorCost({1.0}, {o.torque_scale_width}), nullptr, &scale[j]);
      problem.SetParameterLowerBound(&scale[j], 0, 0.5);
      problem.SetParameterUpperBound(&scale[j], 0, 2.0);
    } else {
      problem.SetParameterBlockConstant(&scale[j]);
    }
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 100;
  solver_options.function_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = 1;  // deterministic
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable() || summary.termination_type == ceres::FAILURE) {
    result.error = "the solver failed: " + summary.message;
    return result;
  }

  // Standard deviations at the solution.
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = ceres::DENSE_SVD;
  covariance_options.num_threads = 1;
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{theta.data(), theta.data()}};
  for (std::size_t j = 0; j < nj; ++j) {
    blocks.emplace_back(&offset[j], &offset[j]);
    blocks.emplace_back(&friction[j], &friction[j]);
    blocks.emplace_back(&scale[j], &scale[j]);
  }
  std::vector<double> theta_cov(theta.size() * theta.size(), 0.0);
  std::vector<double> offset_sd(nj, 0.0), friction_sd(nj, 0.0), scale_sd(nj, 0.0);
  if (covariance.Compute(blocks, &problem)) {
    covariance.GetCovarianceBlock(theta.data(), theta.data(), theta_cov.data());
    for (std::size_t j = 0; j < nj; ++j) {
      double v = 0.0;
      if (o.fit_offset && covariance.GetCovarianceBlock(&offset[j], &offset[j], &v))
        offset_sd[j] = std::sqrt(std::max(v, 0.0));
      if (o.fit_friction && covariance.GetCovarianceBlock(&friction[j], &friction[j], &v))
        friction_sd[j] = std::sqrt(std::max(v, 0.0));
      if (o.fit_torque_scale && covariance.GetCovarianceBlock(&scale[j], &scale[j], &v))
        scale_sd[j] = std::sqrt(std::max(v, 0.0));
    }
  } else {
    result.error = "the covariance of the solution could not be computed (a singular problem)";
    return result;
  }
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  GravityCalibration& c = result.calibration;
  c.robot_name = arm.robot_name;
  c.joint_names = arm.joint_names;
  c.created_utc = utc_now_iso8601();
  c.gravity.link_count = n;
  for (int l = 0; l < n; ++l) {
    auto& link = c.gravity.links[static_cast<std::size_t>(l)];
    const auto at = static_cast<std::size_t>(kPerLink * l);
    link.mass_kg = theta[at];
    link.first_moment_kg_m = core::Vec3<double>(theta[at + 1], theta[at + 2], theta[at + 3]);
  }
  c.joints.resize(nj);
  for (std::size_t j = 0; j < nj; ++j) c.joints[j] = {offset[j], friction[j], scale[j]};

  GravityFitReport& r = c.report;
  r.sample_count = static_cast<int>(samples.size());
  r.condition_number = id.condition_number;
  r.identifiable_count = id.rank;
  r.unidentifiable_combinations = id.null_combinations;
  for (std::size_t i = 0; i < theta.size(); ++i)
    r.parameters.push_back({id.parameter_names[i], theta[i],
                            std::sqrt(std::max(theta_cov[i * theta.size() + i], 0.0)),
                            static_cast<bool>(id.identifiable[i])});
  (void)offset_sd;
  (void)friction_sd;
  (void)scale_sd;

  core::GravityModel<double> calibrated = nominal;
  if (calibrated.set_parameters(c.gravity) != core::Status::kOk) {
    result.error = "the fitted parameters are not finite";
    return result;
  }
  r.residual_rms_Nm.assign(nj, 0.0);
  for (const auto& s : samples) {
    std::vector<double> p = predicted_measured_torque_Nm(calibrated, c, s.q_rad, s.direction);
    for (std::size_t j = 0; j < nj; ++j) r.residual_rms_Nm[j] += (p[j] - s.tau_Nm[j]) * (p[j] - s.tau_Nm[j]);
    result.predicted_Nm.push_back(std::move(p));
  }
  for (double& v : r.residual_rms_Nm)
    v = std::sqrt(v / static_cast<double>(std::max<std::size_t>(samples.size(), 1)));
  result.ok = true;
  return result;
}

std::vector<JointValidation> validate_gravity(const UrdfArm& arm, const GravityCalibration& c,
                                              const GravitySampleSet& data) {
  const core::GravityModel<double> nominal = nominal_model(arm);
  core::GravityModel<double> calibrated = nominal;
  if (calibrated.set_parameters(c.gravity) != core::Status::kOk)
    throw std::runtime_error("the calibration's parameters are not finite");
  const std::size_t n = static_cast<std::size_t>(arm.model.joint_count);
  std::vector<JointValidation> out(n);
  for (std::size_t j = 0; j < n; ++j) out[j].joint = arm.joint_names[j];
  for (const auto& s : data.samples) {
    const std::vector<double> p = predicted_measured_torque_Nm(calibrated, c, s.q_rad, s.direction);
    core::JointVec<double> tau_nominal;
    nominal.torques_Nm(joint_vec(s.q_rad), tau_nominal);
    for (std::size_t j = 0; j < n; ++j) {
      const double e = p[j] - s.tau_Nm[j];
      out[j].rms_error_Nm += e * e;
      out[j].mean_error_Nm += e;
      out[j].max_abs_error_Nm = std::max(out[j].max_abs_error_Nm, std::fabs(e));
      const double en = tau_nominal[static_cast<Eigen::Index>(j)] - s.tau_Nm[j];
      out[j].nominal_rms_error_Nm += en * en;
    }
  }
  const double count = static_cast<double>(std::max<std::size_t>(data.samples.size(), 1));
  for (auto& v : out) {
    v.rms_error_Nm = std::sqrt(v.rms_error_Nm / count);
    v.mean_error_Nm /= count;
    v.nominal_rms_error_Nm = std::sqrt(v.nominal_rms_error_Nm / count);
  }
  return out;
}

std::string predicted_vs_measured_svg(const GravitySampleSet& data,
                                      const std::vector<std::vector<double>>& predicted,
                                      const std::string& title) {
  const std::size_t n = data.joint_names.size();
  const int columns = 4;
  const int panel = 240;
  const int rows = static_cast<int>((n + columns - 1) / columns);
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << columns * panel << "\" height=\""
      << rows * panel + 40 << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
      << "<text x=\"8\" y=\"20\" font-size=\"14\">" << title
      << " — predicted (y) vs measured (x) torque, N·m; blue: approached from below, red: from "
         "above</text>\n";
  for (std::size_t j = 0; j < n; ++j) {
    double lo = 1e300, hi = -1e300, sq = 0.0;
    for (std::size_t s = 0; s < data.samples.size(); ++s) {
      const double m = data.samples[s].tau_Nm[j], p = predicted[s][j];
      lo = std::min({lo, m, p});
      hi = std::max({hi, m, p});
      sq += (p - m) * (p - m);
    }
    if (!(hi > lo)) {
      lo -= 0.01;
      hi += 0.01;
    }
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
    const int x0 = static_cast<int>(j % columns) * panel + 30,
              y0 = static_cast<int>(j / columns) * panel + 50;
    const int size = panel - 45;
    auto px = [&](double v) { return x0 + (v - lo) / (hi - lo) * size; };
    auto py = [&](double v) { return y0 + size - (v - lo) / (hi - lo) * size; };
    const double rms = std::sqrt(sq / static_cast<double>(std::max<std::size_t>(data.samples.size(), 1)));
    svg << "<rect x=\"" << x0 << "\" y=\"" << y0 << "\" width=\"" << size << "\" height=\"" << size
        << "\" fill=\"none\" stroke=\"#999\"/>\n"
        << "<line x1=\"" << px(lo) << "\" y1=\"" << py(lo) << "\" x2=\"" << px(hi) << "\" y2=\"" << py(hi)
        << "\" stroke=\"#bbb\"/>\n"
        << "<text x=\"" << x0 << "\" y=\"" << y0 - 6 << "\">" << data.joint_names[j] << "  rms "
        << fmt(rms, "%.3g") << " N·m  [" << fmt(lo + pad, "%.3g") << ", " << fmt(hi - pad, "%.3g")
        << "]</text>\n";
    for (std::size_t s = 0; s < data.samples.size(); ++s)
      svg << "<circle cx=\"" << fmt(px(data.samples[s].tau_Nm[j]), "%.1f") << "\" cy=\""
          << fmt(py(predicted[s][j]), "%.1f") << "\" r=\"1.8\" fill=\""
          << (data.samples[s].direction > 0 ? "#1f5fbf" : "#c0392b") << "\"/>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace airec::host
