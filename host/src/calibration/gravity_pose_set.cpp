#include "calibration/gravity_pose_set.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

#include "airec/core/gravity_model.hpp"
#include "airec/core/kinematics.hpp"
#include "calibration/fnv1a.hpp"

namespace airec::host {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Points of the arm's polyline closer than this are one point (a wrist's coincident joint origins).
constexpr double kMergePoints_m = 0.01;
// A column whose RMS is below this carries nothing (a first moment along a joint's own axis, ...).
constexpr double kZeroColumn = 1e-12;
// Singular values below this fraction of the largest are unidentifiable combinations (1e-8: far above the
// ~1e-15 of an exact null direction, far below any identifiable one of the shipped arms).
constexpr double kRankTolerance = 1e-8;

double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

core::JointVec<double> joint_vec(const std::vector<double>& q) {
  core::JointVec<double> v = core::JointVec<double>::Zero();
  for (std::size_t i = 0; i < q.size() && i < static_cast<std::size_t>(core::kMaxJoints); ++i) v(i) = q[i];
  return v;
}

// [Y(q) I]: n rows, 4n regressor columns then n offset columns.
MatrixXd regressor_and_offset(const core::GravityModel<double>& gravity, const std::vector<double>& q) {
  const int n = gravity.joint_count();
  core::ChainPose<double> pose;
  core::compute_chain_pose(gravity.model(), joint_vec(q), pose, false);
  core::GravityRegressor<double> y;
  gravity.regressor(pose, y);
  MatrixXd rows = MatrixXd::Zero(n, 5 * n);
  rows.leftCols(4 * n) = y.topLeftCorner(n, 4 * n);
  rows.rightCols(n).setIdentity();
  return rows;
}

core::GravityModel<double> configured(const core::ArmModel<double>& model) {
  core::GravityModel<double> g;
  if (g.configure(model) != core::Status::kOk)
    throw std::invalid_argument("the arm model is not valid for the gravity model");
  return g;
}

// Closest distance between segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection 5.1.9).
double segment_distance(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                        const Eigen::Vector3d& q2) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 1e-18 && e <= 1e-18) return r.norm();
  if (a <= 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).norm();
}

// The polyline: joint origins then the hand (the last link's centre of mass).
std::vector<Eigen::Vector3d> arm_points(const core::ArmModel<double>& model, const std::vector<double>& q) {
  core::ChainPose<double> pose;
  core::compute_chain_pose(model, joint_vec(q), pose, true);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < model.joint_count; ++i)
    points.push_back(pose.origin_world_m[static_cast<std::size_t>(i)]);
  points.push_back(pose.com_world_m[static_cast<std::size_t>(model.joint_count - 1)]);
  return points;
}

// Orders the poses for short moves: nearest neighbour from the pose nearest the middle of the ranges, then
// 2-opt on the open path (reversing a stretch when that shortens the two moves at its ends).
void order_for_short_moves(const core::ArmModel<double>& model, std::vector<std::vector<double>>& poses) {
  const std::size_t n = poses.size();
  if (n < 3) return;
  std::vector<double> middle;
  for (int j = 0; j < model.joint_count; ++j) {
    const auto& spec = model.joints[static_cast<std::size_t>(j)];
    middle.push_back(0.5 * (spec.lower_rad + spec.upper_rad));
  }
  std::vector<std::vector<double>> path;
  std::vector<bool> used(n, false);
  std::vector<double> at = middle;
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t best = n;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < n; ++c) {
      if (used[c]) continue;
      const double d = largest_joint_step_rad(at, poses[c]);
      if (d < best_d) best_d = d, best = c;
    }
    used[best] = true;
    path.push_back(poses[best]);
    at = poses[best];
  }
  auto d = [&](std::size_t a, std::size_t b) { return largest_joint_step_rad(path[a], path[b]); };
  for (int pass = 0; pass < 50; ++pass) {
    bool improved = false;
    for (std::size_t i = 1; i + 1 < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        // Reverse path[i..j]: the moves (i-1, i) and (j, j+1) become (i-1, j) and (i, j+1).
        const double before = d(i - 1, i) + (j + 1 < n ? d(j, j + 1) : 0.0);
        const double after = d(i - 1, j) + (j + 1 < n ? d(i, j + 1) : 0.0);
        if (after < before - 1e-12) {
          std::reverse(path.begin() + static_cast<std::ptrdiff_t>(i),
                       path.begin() + static_cast<std::ptrdiff_t>(j) + 1);
          improved = true;
        }
      }
    }
    if (!improved) break;
  }
  poses = std::move(path);
}

}  // namespace

double largest_joint_step_rad(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

bool pose_clear_of_collisions(const core::ArmModel<double>& model, const std::vector<double>& q_rad,
                              const PoseSetOptions& options, std::string* why) {
  const std::vector<Eigen::Vector3d> zero = arm_points(model, std::vector<double>(q_rad.size(), 0.0));
  const std::vector<Eigen::Vector3d> points = arm_points(model, q_rad);
  // The base plane (z = 0 of the base frame, through the mount): every point farther than shoulder_radius_m
  // from the first joint stays on the side it is on in the zero posture, base_clearance_m from it; the
  // shoulder's own points turn with it and are left alone. A hanging arm stays below its mount, a standing
  // one above its table.
  for (std::size_t i = 1; i < points.size(); ++i) {
    if ((zero[i] - zero[0]).norm() < options.shoulder_radius_m) continue;
    const double side = zero[i].z() > 0.0 ? 1.0 : -1.0;
    if (side * points[i].z() < options.base_clearance_m) {
      if (why != nullptr)
        *why = (i + 1 < points.size() ? "joint " + std::to_string(i + 1) + "'s origin"
                                      : std::string("the hand")) +
               " comes within the base plane's clearance";
      return false;
    }
  }
  std::vector<Eigen::Vector3d> merged;
  for (const auto& p : points)
    if (merged.empty() || (p - merged.back()).norm() >= kMergePoints_m) merged.push_back(p);
  for (std::size_t a = 0; a + 1 < merged.size(); ++a) {
    double between_m = 0.0;  // the chain's length between segment a's end and segment b's start
    for (std::size_t b = a + 2; b + 1 < merged.size(); ++b) {
      between_m += (merged[b] - merged[b - 1]).norm();
      if (between_m < options.chain_gap_m) continue;
      if (segment_distance(merged[a], merged[a + 1], merged[b], merged[b + 1]) <
          options.segment_clearance_m) {
        if (why != nullptr)
          *why =
              "arm segments " + std::to_string(a + 1) + " and " + std::to_string(b + 1) + " come too close";
        return false;
      }
    }
  }
  return true;
}

bool pose_and_approach_clear(const core::ArmModel<double>& model, const std::vector<double>& q_rad,
                             const PoseSetOptions& options, std::string* why) {
  if (!pose_clear_of_collisions(model, q_rad, options, why)) return false;
  if (options.approach_delta_rad <= 0.0) return true;
  for (const double sign : {-1.0, 1.0}) {
    std::vector<double> via = q_rad;
    for (std::size_t j = 0; j < via.size(); ++j) {
      const auto& spec = model.joints[j];
      via[j] = std::clamp(via[j] + sign * options.approach_delta_rad, spec.lower_rad, spec.upper_rad);
    }
    if (!pose_clear_of_collisions(model, via, options, why)) {
      if (why != nullptr) *why = (sign < 0 ? "the via point below: " : "the via point above: ") + *why;
      return false;
    }
  }
  return true;
}

PoseSetQuality pose_set_quality(const core::ArmModel<double>& model,
                                const std::vector<std::vector<double>>& poses, double ridge) {
  const core::GravityModel<double> gravity = configured(model);
  const int n = gravity.joint_count();
  const int cols = 6 * n;  // regressor, offset, direction
  MatrixXd phi(static_cast<Eigen::Index>(2 * poses.size()) * n, cols);
  Eigen::Index row = 0;
  for (const auto& q : poses) {
    const MatrixXd psi = regressor_and_offset(gravity, q);
    for (const double direction : {1.0, -1.0}) {
      phi.block(row, 0, n, 5 * n) = psi;
      phi.block(row, 5 * n, n, n) = direction * MatrixXd::Identity(n, n);
      row += n;
    }
  }
  std::vector<Eigen::Index> kept;
  for (Eigen::Index c = 0; c < cols; ++c) {
    const double rms = phi.col(c).norm() / std::sqrt(static_cast<double>(phi.rows()));
    if (rms < kZeroColumn) continue;
    phi.col(c) /= rms;
    kept.push_back(c);
  }
  MatrixXd scaled(phi.rows(), static_cast<Eigen::Index>(kept.size()));
  for (std::size_t k = 0; k < kept.size(); ++k) scaled.col(static_cast<Eigen::Index>(k)) = phi.col(kept[k]);
  PoseSetQuality q;
  q.columns = static_cast<int>(kept.size());
  const Eigen::JacobiSVD<MatrixXd> svd(scaled);
  const VectorXd& s = svd.singularValues();
  double smallest = s(0);
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > kRankTolerance * s(0)) {
      ++q.rank;
      smallest = s(i);
    }
  q.condition_number = s(0) / smallest;
  const MatrixXd info =
      scaled.transpose() * scaled + ridge * MatrixXd::Identity(scaled.cols(), scaled.cols());
  q.log_det = 2.0 * info.llt().matrixL().toDenseMatrix().diagonal().array().log().sum();
  return q;
}

PoseSet choose_gravity_poses(const core::ArmModel<double>& model, const PoseSetOptions& options) {
  if (options.pose_count < 1) throw std::invalid_argument("the pose set needs at least one pose");
  if (!(options.margin_rad >= 0.0)) throw std::invalid_argument("the joint-limit margin must be >= 0");
  const int n = model.joint_count;
  for (int j = 0; j < n; ++j) {
    const auto& spec = model.joints[static_cast<std::size_t>(j)];
    if (spec.upper_rad - spec.lower_rad <= 2.0 * options.margin_rad)
      throw std::invalid_argument(std::string("joint ") + spec.name.c_str() +
                                  "'s range is narrower than twice the " + "margin (" +
                                  std::to_string(options.margin_rad) + " rad)");
  }
  const core::GravityModel<double> gravity = configured(model);

  // Candidates.
  const int wanted = std::max(kMinCandidates, options.candidates_per_pose * options.pose_count);
  std::mt19937_64 rng(options.seed);
  std::vector<std::vector<double>> candidates;
  const long attempts = 50L * wanted;
  for (long a = 0; a < attempts && static_cast<int>(candidates.size()) < wanted; ++a) {
    std::vector<double> q(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
      const auto& spec = model.joints[static_cast<std::size_t>(j)];
      const double lo = spec.lower_rad + options.margin_rad, hi = spec.upper_rad - options.margin_rad;
      q[static_cast<std::size_t>(j)] = lo + (hi - lo) * uniform01(rng);
    }
    const bool clear = pose_and_approach_clear(model, q, options);
    if (clear) candidates.push_back(std::move(q));
  }
  if (static_cast<int>(candidates.size()) < options.pose_count)
    throw std::runtime_error("only " + std::to_string(candidates.size()) + " collision-free poses in " +
                             std::to_string(attempts) + " draws; " + std::to_string(options.pose_count) +
                             " wanted (smaller clearances or margin?)");

  // Each candidate's [Y I], columns scaled to unit RMS over the candidates.
  std::vector<MatrixXd> rows;
  for (const auto& q : candidates) rows.push_back(regressor_and_offset(gravity, q));
  const int cols = 5 * n;
  VectorXd scale = VectorXd::Zero(cols);
  for (const auto& r : rows) scale += r.colwise().squaredNorm().transpose();
  for (int c = 0; c < cols; ++c) {
    const double rms = std::sqrt(scale(c) / static_cast<double>(rows.size() * static_cast<std::size_t>(n)));
    scale(c) = rms < kZeroColumn ? 0.0 : 1.0 / rms;
  }
  for (auto& r : rows) r = r * scale.asDiagonal();

  // Greedy D-optimal: the gain of adding rows R (twice: the two directions) is
  // log det(I + 2 R A^-1 R^T), A the information so far.
  MatrixXd info = options.ridge * MatrixXd::Identity(cols, cols);
  MatrixXd info_inv = MatrixXd::Identity(cols, cols) / options.ridge;
  std::vector<bool> chosen(candidates.size(), false);
  std::vector<std::size_t> picked;
  for (int k = 0; k < options.pose_count; ++k) {
    std::size_t best = candidates.size();
    double best_gain = -std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (chosen[c]) continue;
      const MatrixXd m = MatrixXd::Identity(n, n) + 2.0 * rows[c] * info_inv * rows[c].transpose();
      const double gain = 2.0 * m.llt().matrixL().toDenseMatrix().diagonal().array().log().sum();
      if (gain > best_gain) best_gain = gain, best = c;
    }
    chosen[best] = true;
    picked.push_back(best);
    info += 2.0 * rows[best].transpose() * rows[best];
    info_inv = info.llt().solve(MatrixXd::Identity(cols, cols));
  }

  // Exchanges: D-optimality weighs every direction alike, so one weak combination can stay weak and set the
  // condition number. Each chosen pose in turn is offered exchange_tries random unchosen candidates; the
  // first that lowers the condition number (pose_set_quality's, from the unscaled information matrix G:
  // the scaled matrix's singular values squared are the eigenvalues of S G S, S the column scaling) takes
  // its place.
  const int full = 6 * n;  // regressor, offset, direction
  auto gram_of = [&](std::size_t c) {
    const MatrixXd raw = rows[c] * scale.cwiseInverse().cwiseMin(1e300).asDiagonal();
    MatrixXd g = MatrixXd::Zero(full, full);
    g.topLeftCorner(cols, cols) = 2.0 * raw.transpose() * raw;
    g.bottomRightCorner(n, n) = 2.0 * MatrixXd::Identity(n, n);
    return g;
  };
  MatrixXd gram = MatrixXd::Zero(full, full);
  for (const std::size_t c : picked) gram += gram_of(c);
  std::vector<Eigen::Index> kept;  // the non-zero columns (zero ones are so for every pose)
  const double row_count = 2.0 * static_cast<double>(picked.size()) * n;
  for (Eigen::Index c = 0; c < full; ++c)
    if (std::sqrt(gram(c, c) / row_count) >= kZeroColumn) kept.push_back(c);
  std::vector<std::vector<double>> greedy;
  for (const std::size_t c : picked) greedy.push_back(candidates[c]);
  const int rank = pose_set_quality(model, greedy, options.ridge).rank;
  auto condition_squared = [&](const MatrixXd& g) {
    const auto k = static_cast<Eigen::Index>(kept.size());
    MatrixXd m(k, k);
    for (Eigen::Index a = 0; a < k; ++a)
      for (Eigen::Index b = 0; b < k; ++b)
        m(a, b) = g(kept[a], kept[b]) / std::sqrt(g(kept[a], kept[a]) * g(kept[b], kept[b]));
    const VectorXd e = Eigen::SelfAdjointEigenSolver<MatrixXd>(m, Eigen::EigenvaluesOnly).eigenvalues();
    return e(k - 1) / e(k - rank);  // ascending: the largest over the smallest identifiable one
  };
  double best_condition = condition_squared(gram);
  std::vector<std::size_t> unchosen;
  for (std::size_t c = 0; c < candidates.size(); ++c)
    if (!chosen[c]) unchosen.push_back(c);
  for (std::size_t k = 0; k < picked.size() && !unchosen.empty(); ++k) {
    const MatrixXd without = gram - gram_of(picked[k]);
    for (int t = 0; t < options.exchange_tries; ++t) {
      const std::size_t u =
          std::min(unchosen.size() - 1,
                   static_cast<std::size_t>(uniform01(rng) * static_cast<double>(unchosen.size())));
      const MatrixXd trial = without + gram_of(unchosen[u]);
      const double condition = condition_squared(trial);
      if (condition < best_condition) {
        best_condition = condition;
        gram = trial;
        std::swap(unchosen[u], picked[k]);
        break;
      }
    }
  }
  std::vector<std::vector<double>> poses;
  for (const std::size_t c : picked) poses.push_back(candidates[c]);

  order_for_short_moves(model, poses);
  PoseSet set;
  set.q_rad = poses;
  set.candidates = static_cast<int>(candidates.size());
  set.quality = pose_set_quality(model, poses, options.ridge);
  Fnv1a64 h;
  char text[256];
  std::snprintf(text, sizeof text, "%d %llu %.9g %d %.9g %.9g %.9g %.9g %.9g %d %.9g;", options.pose_count,
                static_cast<unsigned long long>(options.seed), options.margin_rad,
                options.candidates_per_pose, options.ridge, options.base_clearance_m,
                options.segment_clearance_m, options.chain_gap_m, options.approach_delta_rad,
                options.exchange_tries, options.shoulder_radius_m);
  h.text(text);
  for (const auto& q : poses)
    for (const double v : q) {
      std::snprintf(text, sizeof text, "%.9g,", v);
      h.text(text);
    }
  set.fingerprint = h.hex();
  return set;
}

}  // namespace airec::host
