// The gravity calibration file (docs/calibration.md, "Gravity calibration file"): written and read back to
// the same values, every kind of bad value refused naming the file, the line and the key, never applied to
// another arm, and the calibrated tau_g.
#include "calibration/gravity_calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "gravity_calibration_support.hpp"

namespace airec::host {
namespace {

const std::string kLeaderUrdf = std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf";

GravityCalibration with_neutral(GravityCalibration c) {
  NeutralPostureResult p;
  const std::size_t n = c.joint_names.size();
  for (std::size_t i = 0; i < n; ++i) {
    p.q_rad.push_back(0.1 * static_cast<double>(i) - 0.3);
    p.preferred_rad.push_back(0.05 * static_cast<double>(i));
    p.tau_g_Nm.push_back(1e-5 * static_cast<double>(i));
    p.shc_limit_Nm.push_back(0.205 + 0.001 * static_cast<double>(i));
  }
  p.lambda = 0.01;
  c.neutral = p;
  return c;
}

void expect_same(const GravityCalibration& a, const GravityCalibration& b) {
  constexpr double kTol = 1e-9;
  EXPECT_EQ(a.robot_name, b.robot_name);
  EXPECT_EQ(a.joint_names, b.joint_names);
  EXPECT_EQ(a.kinematics_hash, b.kinematics_hash);
  EXPECT_EQ(a.created_utc, b.created_utc);
  EXPECT_EQ(a.data_source, b.data_source);
  ASSERT_EQ(a.gravity.link_count, b.gravity.link_count);
  for (int k = 0; k < a.gravity.link_count; ++k) {
    const auto& x = a.gravity.links[static_cast<std::size_t>(k)];
    const auto& y = b.gravity.links[static_cast<std::size_t>(k)];
    EXPECT_NEAR(x.mass_kg, y.mass_kg, kTol);
    EXPECT_LT((x.first_moment_kg_m - y.first_moment_kg_m).norm(), kTol);
  }
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t i = 0; i < a.joints.size(); ++i) {
    EXPECT_NEAR(a.joints[i].offset_Nm, b.joints[i].offset_Nm, kTol);
    EXPECT_NEAR(a.joints[i].coulomb_Nm, b.joints[i].coulomb_Nm, kTol);
    EXPECT_NEAR(a.joints[i].torque_scale, b.joints[i].torque_scale, kTol);
  }
  ASSERT_EQ(a.report.residual_rms_Nm.size(), b.report.residual_rms_Nm.size());
  for (std::size_t i = 0; i < a.report.residual_rms_Nm.size(); ++i)
    EXPECT_NEAR(a.report.residual_rms_Nm[i], b.report.residual_rms_Nm[i], kTol);
  EXPECT_EQ(a.report.sample_count, b.report.sample_count);
  EXPECT_NEAR(a.report.condition_number, b.report.condition_number, kTol);
  EXPECT_EQ(a.report.identifiable_count, b.report.identifiable_count);
  EXPECT_EQ(a.report.unidentifiable_combinations, b.report.unidentifiable_combinations);
  ASSERT_EQ(a.report.parameters.size(), b.report.parameters.size());
  for (std::size_t i = 0; i < a.report.parameters.size(); ++i) {
    EXPECT_EQ(a.report.parameters[i].name, b.report.parameters[i].name);
    EXPECT_NEAR(a.report.parameters[i].value, b.report.parameters[i].value, kTol);
    EXPECT_NEAR(a.report.parameters[i].std_dev, b.report.parameters[i].std_dev, kTol);
    EXPECT_EQ(a.report.parameters[i].identifiable, b.report.parameters[i].identifiable);
  }
  ASSERT_EQ(a.neutral.has_value(), b.neutral.has_value());
  if (a.neutral) {
    const auto near_all = [&](const std::vector<double>& u, const std::vector<double>& v) {
      ASSERT_EQ(u.size(), v.size());
      for (std::size_t i = 0; i < u.size(); ++i) EXPECT_NEAR(u[i], v[i], kTol);
    };
    near_all(a.neutral->q_rad, b.neutral->q_rad);
    near_all(a.neutral->preferred_rad, b.neutral->preferred_rad);
    near_all(a.neutral->tau_g_Nm, b.neutral->tau_g_Nm);
    near_all(a.neutral->shc_limit_Nm, b.neutral->shc_limit_Nm);
    EXPECT_NEAR(a.neutral->lambda, b.neutral->lambda, kTol);
  }
}

// The text with the first line that starts with `prefix` after the `skip`-th such line replaced (or
// removed, if replacement is empty).
std::string edited(std::string text, const std::string& prefix, const std::string& replacement,
                   int skip = 0) {
  std::size_t at = 0;
  for (;;) {
    at = text.find("\n" + prefix, at);
    if (at == std::string::npos) throw std::logic_error("no line starts with " + prefix);
    if (skip-- == 0) break;
    ++at;
  }
  const std::size_t end = text.find('\n', at + 1);
  text.replace(at + 1, end - at - 1, replacement);
  return text;
}

std::string refusal(const std::string& text) {
  try {
    parse_gravity_calibration(text, "arm.toml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(accepted)";
}

class GravityCalibrationFile : public ::testing::Test {
 protected:
  UrdfArm arm_ = testing::load_test_arm(kLeaderUrdf);
  GravityCalibration calibration_ = with_neutral(testing::nominal_gravity_calibration(arm_, 1.2));
  std::string text_ = gravity_calibration_toml(calibration_);
};

TEST_F(GravityCalibrationFile, WrittenAndReadBackIsTheSame) {
  expect_same(calibration_, parse_gravity_calibration(text_, "arm.toml"));
  // Without the optional parts too: no uncertainties, no residuals, no neutral posture.
  GravityCalibration bare = calibration_;
  bare.neutral.reset();
  bare.report.parameters.clear();
  bare.report.residual_rms_Nm.clear();
  bare.report.unidentifiable_combinations.clear();
  const GravityCalibration again = parse_gravity_calibration(gravity_calibration_toml(bare), "bare.toml");
  expect_same(bare, again);
  EXPECT_FALSE(again.neutral.has_value());
}

TEST_F(GravityCalibrationFile, UncertaintiesNamedOtherwiseAreTakenInThetasOrder) {
  GravityCalibration renamed = calibration_;
  for (std::size_t i = 0; i < renamed.report.parameters.size(); ++i)
    renamed.report.parameters[i].name = "theta" + std::to_string(i);
  const GravityCalibration back = parse_gravity_calibration(gravity_calibration_toml(renamed), "r.toml");
  ASSERT_EQ(back.report.parameters.size(), calibration_.report.parameters.size());
  for (std::size_t i = 0; i < back.report.parameters.size(); ++i) {
    EXPECT_EQ(back.report.parameters[i].name, calibration_.report.parameters[i].name);  // m1, hx1, ...
    EXPECT_NEAR(back.report.parameters[i].std_dev, calibration_.report.parameters[i].std_dev, 1e-12);
    EXPECT_EQ(back.report.parameters[i].identifiable, calibration_.report.parameters[i].identifiable);
  }
}

TEST_F(GravityCalibrationFile, SavedAndLoadedIsTheSame) {
  const auto path = std::filesystem::temp_directory_path() / "airec_gravity_calibration_test.toml";
  save_gravity_calibration(calibration_, path.string());
  expect_same(calibration_, load_gravity_calibration(path.string()));
  std::filesystem::remove(path);
  EXPECT_THROW(load_gravity_calibration(path.string()), std::runtime_error);
}

TEST_F(GravityCalibrationFile, EveryValueIsCommentedWithItsUnit) {
  for (const char* unit : {"mass_kg = ", "# kg.m", "offset_Nm = ", "# N.m", "q_rad = ", "# rad"})
    EXPECT_NE(text_.find(unit), std::string::npos) << unit;
}

TEST_F(GravityCalibrationFile, BadValuesAreRefusedWithFileLineAndKey) {
  struct Case {
    std::string text;
    std::string says;
  };
  const Case cases[] = {
      {edited(text_, "format = ", "format = \"airec-gravity-calibration-2\""), "arm.toml:6: format: must be"},
      {edited(text_, "mass_kg = ", "mass_kg = -0.1", 2), "link[2].mass_kg: is -0.1 kg, must be within"},
      {edited(text_, "mass_kg = ", "mass_kg = nan"), "link[0].mass_kg: must be finite"},
      {edited(text_, "mass_kg = ", "mass_kg = \"heavy\""), "link[0].mass_kg: expected a number"},
      {edited(text_, "first_moment_kg_m = ", "first_moment_kg_m = [0.0, 5000.0, 0.0]", 1),
       "link[1].first_moment_kg_m: value 2 is 5000.0 kg.m"},
      {edited(text_, "first_moment_kg_m = ", "first_moment_kg_m = [0.0, 0.0]"),
       "link[0].first_moment_kg_m: has 2 value(s), expected 3"},
      {edited(text_, "first_moment_kg_m = ", "first_moment_kg_m = [0.0, inf, 0.0]"),
       "link[0].first_moment_kg_m: value 2 must be finite"},
      {edited(text_, "torque_scale = ", "torque_scale = 0.0", 3), "joint[3].torque_scale: is 0.0"},
      {edited(text_, "torque_scale = ", "torque_scale = -1", 3), "joint[3].torque_scale: is -1.0"},
      {edited(text_, "coulomb_Nm = ", "coulomb_Nm = -0.01", 4), "joint[4].coulomb_Nm: is -0.01 N.m"},
      {edited(text_, "q_rad = ", "q_rad = [0.0, 0.0, 0.0]"), "neutral.q_rad: has 3 value(s), expected 8"},
      {edited(text_, "shc_limit_Nm = ", "shc_limit_Nm = [0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.0]"),
       "neutral.shc_limit_Nm: value 8 is 0.0 N.m"},
      {edited(text_, "offset_Nm = ", "ofset_Nm = 0.0"),
       "joint[0].ofset_Nm: unknown key; did you mean offset_Nm?"},
      {edited(text_, "offset_Nm = ", ""), "joint[0].offset_Nm: required key is missing"},
      {edited(text_, "kinematics_hash = ", "kinematics_hash = \"xyz\""), "arm.kinematics_hash: must be 16"},
      {edited(text_, "name = ", "name = \"joint9\"", 1), "joint[1].name: is \"joint9\", expected \"joint2\""},
      {edited(text_, "joint = ", "joint = \"joint3\"", 1),
       "link[1].joint: is \"joint3\", expected \"joint2\""},
      {edited(text_, "sample_count = ", "sample_count = 1.5"), "report.sample_count: expected an integer"},
      {edited(text_, "identifiable = ", "identifiable = [true, true]"),
       "link[0].identifiable: has 2 value(s)"},
      {edited(text_, "joints = ", "joints = [\"joint1\", \"joint1\"]"),
       "arm.joints: \"joint1\" is listed twice"},
      {edited(text_, "lambda = ", "lambda = -1.0"), "neutral.lambda: is -1.0"},
      {edited(text_, "mass_kg = ", "mass_kg = [1"), "arm.toml:"},
  };
  for (const Case& c : cases) {
    const std::string why = refusal(c.text);
    EXPECT_NE(why.find(c.says), std::string::npos) << "expected '" << c.says << "' in: " << why;
    // file:line, then the key
    EXPECT_EQ(why.rfind("arm.toml:", 0), 0u) << why;
    EXPECT_TRUE(std::isdigit(static_cast<unsigned char>(why[std::string("arm.toml:").size()]))) << why;
  }
  // One [[joint]] table too few.
  const std::size_t last_joint = text_.rfind("[[joint]]");
  const std::string fewer = text_.substr(0, last_joint) + text_.substr(text_.find("[report]"));
  EXPECT_NE(refusal(fewer).find("joint: has 7 [[joint]] table(s), expected one per joint (8)"),
            std::string::npos)
      << refusal(fewer);
}

TEST_F(GravityCalibrationFile, AppliesOnlyToTheArmItWasMadeFor) {
  EXPECT_NO_THROW(check_matches_arm(calibration_, arm_, "arm.toml"));
  const UrdfArm right = testing::load_test_arm(std::string(AIREC_MODELS_DIR) + "/leader_arm_right.urdf");
  EXPECT_NE(kinematics_hash(right), kinematics_hash(arm_));
  try {
    check_matches_arm(calibration_, right, "arm.toml");
    FAIL() << "the right leader accepted the left one's calibration";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("robot \"airec_leader_arm\""), std::string::npos) << e.what();
  }
  // The same robot with one joint's limit edited is another arm.
  UrdfArm edited_arm = arm_;
  edited_arm.model.joints[3].upper_rad += 0.01;
  const std::string hash = kinematics_hash(edited_arm);
  EXPECT_EQ(hash.size(), 16u);
  EXPECT_NE(hash, kinematics_hash(arm_));
  EXPECT_THROW(check_matches_arm(calibration_, edited_arm, "arm.toml"), std::runtime_error);
  // Its masses are not kinematics.
  UrdfArm heavier = arm_;
  heavier.model.joints[2].link_mass_kg *= 2.0;
  EXPECT_EQ(kinematics_hash(heavier), kinematics_hash(arm_));
}

TEST_F(GravityCalibrationFile, CalibratedGravityIsTheFilesParameters) {
  // Masses and first moments 1.2 x the URDF's: tau_g is linear in them, so 1.2 x the URDF's torque.
  core::GravityModel<double> nominal;
  ASSERT_EQ(nominal.configure(arm_.model), core::Status::kOk);
  const core::GravityModel<double> calibrated = calibrated_gravity_model(arm_, calibration_);
  core::JointVec<double> q = core::JointVec<double>::Zero();
  q.head(8) << 0.2, 0.5, -0.3, -1.2, 0.4, 0.3, -0.2, 0.1;
  core::JointVec<double> tau_nominal, tau_calibrated;
  nominal.torques_Nm(q, tau_nominal);
  calibrated.torques_Nm(q, tau_calibrated);
  EXPECT_GT(tau_nominal.norm(), 0.05);
  EXPECT_LT((tau_calibrated - 1.2 * tau_nominal).norm(), 1e-12);
  GravityCalibration short_one = calibration_;
  short_one.gravity.link_count = 7;
  EXPECT_THROW(calibrated_gravity_model(arm_, short_one), std::runtime_error);
}

// The fuzz target's seed and the CLI tests' calibration: a file for the leader URDF as it is now.
TEST(GravityCalibrationSample, IsForTheLeaderUrdfAsItIsNow) {
  const std::string sample =
      std::string(AIREC_MODELS_DIR) + "/../tests/fuzz/samples/gravity_calibration.toml";
  const GravityCalibration c = load_gravity_calibration(sample);
  EXPECT_NO_THROW(check_matches_arm(c, testing::load_test_arm(kLeaderUrdf), sample))
      << "regenerate tests/fuzz/samples/gravity_calibration.toml (docs/calibration.md)";
}

}  // namespace
}  // namespace airec::host
