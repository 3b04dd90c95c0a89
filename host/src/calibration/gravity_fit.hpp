// Identifying an arm's gravity model from its own measurements (`airec calib fit`, `calib validate`;
// docs/calibration.md, "The fit"): the samples of gravity_samples.hpp, the arm's kinematics from its URDF,
// and Ceres. Per sample and joint the data term of gravity_torque_cost.hpp; the URDF's masses and first
// moments as a prior (parameter_prior_cost.hpp); masses and frictions bounded below by 0 and the torque scale
// to [0.5, 2]; a Huber loss so that a bumped or misread pose cannot drag the fit. Before solving, the stacked
// regressor says what the data can identify: its rank against the rank a rich pose set reaches, the
// combinations no pose moves (reported, held at the prior), and its condition number. Data that cannot
// identify what the arm's kinematics allow is refused, naming the parameters, and no calibration comes out of
// a failed fit.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "calibration/gravity_calibration.hpp"
#include "calibration/gravity_samples.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {

struct GravityFitOptions {
  bool fit_offset = true;         // per-joint torque offset o
  bool fit_friction = true;       // per-joint Coulomb friction F from the two approach directions
  bool fit_torque_scale = false;  // per-joint current->torque scale k (only through the prior: see the doc)
  // The prior's widths: a mass within prior_fraction of the URDF's (at least min_mass_width_kg), each first
  // moment component within prior_fraction of the link's |h| plus the mass width times min_length_width_m.
  double prior_fraction = 0.3;
  double min_mass_width_kg = 0.01;
  double min_length_width_m = 0.02;
  double torque_scale_width = 0.1;  // the prior on k: 1 +- this
  // Huber's threshold, in standard deviations of the torque noise (estimated from the data).
  double huber_threshold_sigma = 2.5;
  // A singular value below this fraction of the largest counts as zero (column-scaled regressor).
  double rank_tolerance = 1e-7;
};

// What the data can tell apart. Parameters in the order theta (4 per link: m, hx, hy, hz), then one offset
// per joint, then one friction per joint (those fitted).
struct IdentifiabilityReport {
  std::vector<std::string> parameter_names;
  int rank = 0;             // of this data's stacked regressor
  int structural_rank = 0;  // reached by a rich pose set of this arm: what any data could identify
  double condition_number = 0.0;
  std::vector<bool> identifiable;  // per parameter: outside the data's null space
  // Parameters the arm's kinematics let a good pose set identify but this data does not (a failed fit).
  std::vector<std::string> missing;
  std::vector<std::string> null_combinations;  // "0.71 hx3 - 0.71 hy4"-style text, one per null direction
};

// The stacked design matrix of the samples (rows: sample-major, joint-minor) for the parameters above.
Eigen::MatrixXd stacked_design_matrix(const core::GravityModel<double>& gravity,
                                      const std::vector<GravitySample>& samples,
                                      const GravityFitOptions& options);
IdentifiabilityReport analyse_identifiability(const UrdfArm& arm, const std::vector<GravitySample>& samples,
                                              const GravityFitOptions& options);

struct GravityFitResult {
  bool ok = false;
  std::string error;  // why no calibration (the parameters the data cannot identify, too few samples, ...)
  GravityCalibration calibration;
  IdentifiabilityReport identifiability;
  double noise_sigma_Nm = 0.0;                    // the torque noise estimated from the data (robust)
  double solve_time_s = 0.0;                      // Ceres' solve and covariance, wall time
  std::vector<std::vector<double>> predicted_Nm;  // per sample, per joint: the model's measured torque
};

GravityFitResult fit_gravity(const UrdfArm& arm, const GravitySampleSet& data,
                             const GravityFitOptions& options);

// The torque the servos would report at q after approaching from `direction`: (tau_g + o + d F) / k.
std::vector<double> predicted_measured_torque_Nm(const core::GravityModel<double>& gravity,
                                                 const GravityCalibration& calibration,
                                                 const std::vector<double>& q_rad, int direction);

struct JointValidation {
  std::string joint;
  double rms_error_Nm = 0.0;
  double max_abs_error_Nm = 0.0;
  double mean_error_Nm = 0.0;         // bias: predicted - measured
  double nominal_rms_error_Nm = 0.0;  // the URDF model's (no offset, no friction) on the same samples
};

// Torque prediction error per joint on (held-out) samples.
std::vector<JointValidation> validate_gravity(const UrdfArm& arm, const GravityCalibration& calibration,
                                              const GravitySampleSet& data);

// predicted vs measured torque, one panel per joint, as a self-contained SVG document.
std::string predicted_vs_measured_svg(const GravitySampleSet& data,
                                      const std::vector<std::vector<double>>& predicted_Nm,
                                      const std::string& title);

}  // namespace airec::host
