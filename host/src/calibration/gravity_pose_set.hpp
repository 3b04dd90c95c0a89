// The poses `airec calib capture` measures the arm's gravity torques in (docs/calibration.md, "Capturing
// gravity samples"): chosen so that the stacked regressor of every row identifies what `calib fit` estimates,
// the link masses and first moments (core::GravityModel::regressor), a torque offset per joint and a Coulomb
// friction per joint (the direction of approach).
//
// How: random candidates inside the joint limits less a margin, kept only if the collision stand-in below
// passes, then a greedy D-optimal selection: each step adds the candidate that most increases
// log det(A + ridge I), A the information matrix Phi^T Phi of the rows chosen so far with every column scaled
// to unit RMS over the candidates (so that masses in kg and first moments in kg.m weigh alike). A pose gives
// two rows, [Y(q) I +I] and [Y(q) I -I] (regressor, offset, direction): their information is
// 2 [Y I]^T [Y I] plus a constant 2 I on the direction columns, so the direction columns change no choice and
// the search runs on [Y I] alone. Then one pass of exchanges lowers the condition number (D-optimality
// weighs every direction alike and can leave one combination weak): each chosen pose is offered
// exchange_tries random unchosen candidates, the first that lowers it takes its place. 2026-12-22, the
// leader, 24 poses: condition number 21.6 after the greedy choice, 18.6 after the exchanges; 50 random
// admissible sets of 24: 24.0 at best, 32.9 median. The chosen poses are then ordered to keep moves short
// (nearest neighbour, then 2-opt, in the largest joint step: a move's duration at a bounded joint speed).
//
// Collision stand-in until libccd collision (issue 15): the arm as a polyline through its joint origins and
// the last link's centre of mass (the hand). Every point beyond the shoulder (shoulder_radius_m from the
// first joint) stays on the side of the base plane (z = 0 of the base frame: the mount, the table) it is on
// in the zero posture, base_clearance_m from it, and segments with at least chain_gap_m of chain between them
// stay segment_clearance_m apart. Candidates must pass it at their capture via points too. Conservative for
// the shipped arms' slim links (it refuses some reachable poses); not a model of volumes.
//
// Deterministic: the same model, options and seed give the same poses on every machine (a fixed-algorithm
// generator, no std::uniform_real_distribution).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "airec/core/arm_model.hpp"

namespace airec::host {

struct PoseSetOptions {
  int pose_count = 200;
  std::uint64_t seed = 1;
  double margin_rad = 0.15;  // candidates stay this far inside each joint's limits
  // Candidates drawn per pose wanted (at least kMinCandidates in all). 2026-12-22: 10 (2000 for 200 poses)
  // selects the leader's default set in ~1.3 s on a loaded 2-core machine, condition number 16.5.
  int candidates_per_pose = 10;
  double ridge = 1e-3;
  // After the greedy choice: random unchosen candidates offered to each chosen pose, the first that lowers
  // the condition number taking its place (0: none). See choose_gravity_poses.
  int exchange_tries = 20;  // on the unit-scaled information matrix: keeps unidentifiable directions finite
  double base_clearance_m = 0.05;
  double shoulder_radius_m = 0.1;  // points this close to the first joint are the shoulder's (not checked)
  double segment_clearance_m = 0.04;
  // The capture's approach (CaptureSettings::delta_rad): each pose's via points q -+ delta pass the collision
  // stand-in too. The moves between poses are not checked.
  double approach_delta_rad = 0.1;
  // Segments closer along the chain than this are neighbours (a wrist's short links always are close).
  double chain_gap_m = 0.08;
};

inline constexpr int kMinCandidates = 400;

// How well a pose set identifies the parameters: from the singular values of the stacked, column-scaled rows
// ([Y I +I] and [Y I -I] per pose, columns scaled to unit RMS over these poses, zero columns dropped).
struct PoseSetQuality {
  int columns = 0;                // the non-zero columns
  int rank = 0;                   // singular values above 1e-8 of the largest: the identifiable combinations
  double condition_number = 0.0;  // largest / smallest of those
  double log_det = 0.0;           // log det(Phi^T Phi + ridge I), the selection's criterion
};

struct PoseSet {
  std::vector<std::vector<double>> q_rad;  // in visiting order, one angle per joint of the model
  PoseSetQuality quality;
  int candidates = 0;  // drawn and collision-free
  // FNV-1a 64 of the options and every angle (as %.9g): what a resumed capture compares.
  std::string fingerprint;
};

// Throws std::invalid_argument for a pose count below 1, a negative margin, or limits too narrow for the
// margin; std::runtime_error if too few collision-free candidates are found.
PoseSet choose_gravity_poses(const core::ArmModel<double>& model, const PoseSetOptions& options);

// The collision stand-in above; false with the reason in *why (when given).
bool pose_clear_of_collisions(const core::ArmModel<double>& model, const std::vector<double>& q_rad,
                              const PoseSetOptions& options, std::string* why = nullptr);

// The same for the pose and its capture via points (q -+ approach_delta_rad, clamped to the limits): what a
// candidate must pass.
bool pose_and_approach_clear(const core::ArmModel<double>& model, const std::vector<double>& q_rad,
                             const PoseSetOptions& options, std::string* why = nullptr);

PoseSetQuality pose_set_quality(const core::ArmModel<double>& model,
                                const std::vector<std::vector<double>>& poses, double ridge = 1e-3);

// The largest joint step of a move from a to b (rad).
double largest_joint_step_rad(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace airec::host
