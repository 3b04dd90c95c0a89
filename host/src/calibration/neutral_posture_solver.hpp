// `airec calib neutral`'s maths (docs/calibration.md, "Neutral posture"): the gravity-neutral posture nearest
// a preferred one, within the joint limits less a margin, from the calibrated gravity model, solved with
// Ceres (bounds on q; the cost is neutral_posture_cost.hpp's), and the SHC limits it implies. File I/O and
// the command line are the caller's (cli/calib_neutral_command.cpp).
#pragma once

#include <string>
#include <vector>

#include "airec/core/actuator.hpp"
#include "calibration/gravity_calibration.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {

// lambda's default: small enough that the preference costs |tau_g| only ~lambda * |dq| / |dtau/dq| (the
// leader's wrist, the least loaded joint, moves its torque by ~1e-2 N.m/rad: ~1e-6 N.m, far below a Goal
// Current LSB of 4.8 mN.m; 1e-6 left 8e-5 N.m there), large enough to pin the directions gravity does not
// see and to choose among the neutral postures the one nearest the preferred (2026-12-22).
inline constexpr double kDefaultNeutralLambda = 1e-8;  // N.m^2/rad^2
// q stays this far inside each joint's limits: SHC's default gains saturate ~0.1 rad from neutral
// (core::default_shc_config), so the whole linear part of the homing pull is inside the range (2026-12-22).
inline constexpr double kDefaultNeutralLimitMargin_rad = 0.1;
// |tau_g,i(q)| at most this is gravity neutral: a fifth of the XM430's Goal Current LSB (4.8 mN.m), the same
// tolerance `calib blob` notes against.
inline constexpr double kGravityNeutralTolerance_Nm = 1e-3;

struct NeutralSolveOptions {
  std::vector<double> preferred_rad;  // one per joint; the start of the search (clamped into the bounds)
  double lambda = kDefaultNeutralLambda;
  double limit_margin_rad = kDefaultNeutralLimitMargin_rad;
  core::ActuatorSpec actuator = core::kXm430W350;  // every joint's servo: its stall torque sizes L
  int random_starts = 32;  // besides the preferred posture and zero (solver.cpp says why)
};

struct NeutralSolveOutcome {
  NeutralPostureResult result;
  std::vector<double> lower_rad, upper_rad;  // the bounds q was kept in (limits less the margin)
  std::vector<bool> at_bound;                // joint i ended on a bound (within 1e-9 rad)
  std::vector<int> not_neutral;              // joints with |tau_g| > kGravityNeutralTolerance_Nm
  std::vector<int> limit_capped;             // joints whose L wanted more than the servo's stall torque
  int iterations = 0;                        // over every start
  std::string solver_summary;                // Ceres' one-line report
};

// L_i for SHC about a posture with gravity torque tau_g,i there: the paper's default
// (kDefaultShcLimitFraction of the stall torque) plus |tau_g,i|, at most the stall torque. With alpha = 0
// (symmetric band) the joint holds its own gravity torque out of L and still has the default pull left toward
// neutral both ways; a gravity-neutral joint gets the default. capped (if given) lists the joints held at the
// stall torque.
std::vector<double> shc_limits_about(const std::vector<double>& tau_g_Nm, const core::ActuatorSpec& actuator,
                                     std::vector<int>* capped = nullptr);

// Throws std::invalid_argument for options that do not fit the arm (count, non-finite, lambda < 0, a joint
// range narrower than twice the margin), std::runtime_error if Ceres fails.
NeutralSolveOutcome solve_neutral_posture(const UrdfArm& arm, const GravityCalibration& calibration,
                                          const NeutralSolveOptions& options);

}  // namespace airec::host
