// The gravity calibration's pose set (calibration/gravity_pose_set.hpp): inside the limits with the margin,
// clear of the collision stand-in, the same for the same seed, better conditioned than as many random poses,
// and ordered for shorter moves than it was chosen in.
#include "calibration/gravity_pose_set.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "model/urdf_arm_loader.hpp"

namespace airec::host {
namespace {

core::ArmModel<double> arm(const std::string& file) {
  const UrdfLoadResult r = load_urdf_arm_file(std::string(AIREC_MODELS_DIR) + "/" + file);
  EXPECT_TRUE(r.ok) << r.error;
  return r.arm.model;
}

double path_length(const std::vector<std::vector<double>>& poses) {
  double sum = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) sum += largest_joint_step_rad(poses[i - 1], poses[i]);
  return sum;
}

TEST(GravityPoseSet, InsideTheLimitsWithTheMarginClearAndTheSameForTheSameSeed) {
  for (const char* file : {"leader_arm.urdf", "follower_arm.urdf"}) {
    const core::ArmModel<double> model = arm(file);
    PoseSetOptions o;
    o.pose_count = 24;
    const PoseSet a = choose_gravity_poses(model, o);
    ASSERT_EQ(a.q_rad.size(), 24u) << file;
    for (const auto& q : a.q_rad) {
      ASSERT_EQ(q.size(), static_cast<std::size_t>(model.joint_count));
      for (int j = 0; j < model.joint_count; ++j) {
        const auto& spec = model.joints[static_cast<std::size_t>(j)];
        EXPECT_GE(q[static_cast<std::size_t>(j)], spec.lower_rad + o.margin_rad) << file << " joint " << j;
        EXPECT_LE(q[static_cast<std::size_t>(j)], spec.upper_rad - o.margin_rad) << file << " joint " << j;
      }
      std::string why;
      EXPECT_TRUE(pose_clear_of_collisions(model, q, o, &why)) << why;
      EXPECT_TRUE(pose_and_approach_clear(model, q, o, &why)) << why;
    }
    const PoseSet again = choose_gravity_poses(model, o);
    EXPECT_EQ(again.q_rad, a.q_rad);
    EXPECT_EQ(again.fingerprint, a.fingerprint);
    o.seed = 2;
    const PoseSet other = choose_gravity_poses(model, o);
    EXPECT_NE(other.q_rad, a.q_rad);
    EXPECT_NE(other.fingerprint, a.fingerprint);
  }
}

TEST(GravityPoseSet, BetterConditionedThanAsManyRandomPoses) {
  const core::ArmModel<double> model = arm("leader_arm.urdf");
  PoseSetOptions o;
  o.pose_count = 24;
  const PoseSet chosen = choose_gravity_poses(model, o);
  std::mt19937_64 rng(12345);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<std::vector<double>> random;
    while (random.size() < 24) {
      std::vector<double> q;
      for (int j = 0; j < model.joint_count; ++j) {
        const auto& spec = model.joints[static_cast<std::size_t>(j)];
        std::uniform_real_distribution<double> u(spec.lower_rad + o.margin_rad,
                                                 spec.upper_rad - o.margin_rad);
        q.push_back(u(rng));
      }
      if (pose_and_approach_clear(model, q, o)) random.push_back(q);  // what a candidate must pass
    }
    const PoseSetQuality r = pose_set_quality(model, random, o.ridge);
    EXPECT_EQ(r.rank, chosen.quality.rank) << "trial " << trial;
    EXPECT_LT(chosen.quality.condition_number, r.condition_number) << "trial " << trial;
    EXPECT_GT(chosen.quality.log_det, r.log_det) << "trial " << trial;
  }
  // Every link past the first shows in the data: more combinations than the offsets and directions alone.
  EXPECT_GT(chosen.quality.rank, 2 * model.joint_count + model.joint_count);
}

TEST(GravityPoseSet, OrderedForShorterMovesThanShuffled) {
  const core::ArmModel<double> model = arm("leader_arm.urdf");
  PoseSetOptions o;
  o.pose_count = 30;
  const PoseSet set = choose_gravity_poses(model, o);
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<std::vector<double>> shuffled = set.q_rad;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    EXPECT_LT(path_length(set.q_rad), path_length(shuffled));
  }
}

TEST(GravityPoseSet, RefusesWhatCannotBeChosen) {
  const core::ArmModel<double> model = arm("leader_arm.urdf");
  PoseSetOptions o;
  o.pose_count = 0;
  EXPECT_THROW(choose_gravity_poses(model, o), std::invalid_argument);
  o.pose_count = 4;
  o.margin_rad = 2.0;  // wider than half of joint2's range
  EXPECT_THROW(choose_gravity_poses(model, o), std::invalid_argument);
}

}  // namespace
}  // namespace airec::host
