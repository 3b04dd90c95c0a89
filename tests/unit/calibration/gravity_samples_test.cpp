// The gravity samples' CSV reader (docs/calibration.md, "Gravity samples, CSV"): what it refuses, and where
// it says the problem is; and that a written set reads back the same.
#include "calibration/gravity_samples.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

namespace airec::host {
namespace {

const std::string kHeader = "pose,direction,q_joint1,q_joint2,tau_joint1,tau_joint2\n";

std::string refusal(const std::string& csv, const GravitySampleReadOptions& options = {}) {
  try {
    parse_gravity_samples(csv, "s.csv", options);
  } catch (const GravitySampleError& e) {
    return e.what();
  }
  return "(accepted)";
}

GravitySampleReadOptions two_joints() {
  GravitySampleReadOptions o;
  o.expected_joints = {"joint1", "joint2"};
  return o;
}

TEST(GravitySamples, RefusalsSayFileLineAndColumn) {
  struct Case {
    std::string csv;
    std::string starts;  // file:line:column
    std::string says;
  };
  const Case cases[] = {
      {kHeader + "0,1,0.1,0.2,0.3,0.4\n0,-1,0.1,nan,0.3,0.4\n", "s.csv:3:4: ", "not a finite number"},
      {kHeader + "0,1,0.1,0.2,0.3,inf\n", "s.csv:2:6: ", "not a finite number"},
      {kHeader + "0,1,0.1,0.2,0.3,0.4x\n", "s.csv:2:6: ", "not a finite number"},
      {"pose,direction,q_joint1,q_joint2,tau_joint1,tau_joint2,speed\n",
       "s.csv:1:7: ", "unknown column 'speed'"},
      {"pose,direction,q_joint1,q_joint2,tau_joint1,tau_joint3\n",
       "s.csv:1:6: ", "names no joint of the arm"},
      {"pose,direction,q_joint1,q_joint2,tau_joint1,q_joint1\n", "s.csv:1:6: ", "appears twice"},
      {kHeader + "0,1,0.1,0.2,0.3\n", "s.csv:2:6: ", "field"},
      {kHeader + "0,1,0.1,0.2,0.3,0.4,0.5\n", "s.csv:2:", "field"},
      {kHeader + "0,0,0.1,0.2,0.3,0.4\n", "s.csv:2:2: ", "direction '0' is not +1 or -1"},
      {kHeader + "3,1,0.1,0.2,0.3,0.4\n3,-1,0.1,0.2,0.3,0.4\n3,1,0.5,0.2,0.3,0.4\n",
       "s.csv:4:1: ", "pose 3 direction 1 again (first on line 2)"},
      {kHeader + "-1,1,0.1,0.2,0.3,0.4\n", "s.csv:2:1: ", "not a whole number >= 0"},
      {"pose,direction,q_joint1,q_joint2,current_joint1,current_joint2\n", "s.csv:1:5: ", "torque constant"},
  };
  for (const Case& c : cases) {
    const std::string why = refusal(c.csv, two_joints());
    EXPECT_EQ(why.rfind(c.starts, 0), 0u) << "expected to start with '" << c.starts << "': " << why;
    EXPECT_NE(why.find(c.says), std::string::npos) << "expected '" << c.says << "' in: " << why;
  }
  // A joint of the URDF without its column: the header line (no column to point at: the column is absent).
  const std::string missing = refusal("pose,direction,q_joint1,tau_joint1,tau_joint2\n", two_joints());
  EXPECT_EQ(missing.rfind("s.csv:1: ", 0), 0u) << missing;
  EXPECT_NE(missing.find("no column q_joint2"), std::string::npos) << missing;
  const std::string no_direction = refusal("pose,q_joint1,q_joint2,tau_joint1,tau_joint2\n", two_joints());
  EXPECT_NE(no_direction.find("s.csv:1: the header has no 'direction' column"), std::string::npos)
      << no_direction;
  EXPECT_NE(refusal("# only a comment\n").find("no header line"), std::string::npos);
}

TEST(GravitySamples, WrittenAndReadBackIsTheSame) {
  GravitySampleSet set;
  set.joint_names = {"joint1", "joint2", "joint3"};
  set.comments = {" captured on the simulated leader, seed 7"};
  for (int pose = 0; pose < 5; ++pose)
    for (const int direction : {1, -1}) {
      GravitySample s;
      s.pose = pose;
      s.direction = direction;
      for (int j = 0; j < 3; ++j) {
        s.q_rad.push_back(0.123456789 * (pose + 1) - 0.3 * j);
        s.tau_Nm.push_back(std::sin(0.7 * pose + j) * 0.25 + 0.01 * direction);
        s.temperature_degC.push_back(35.0 + 0.5 * j);
      }
      set.samples.push_back(s);
    }
  const auto path = std::filesystem::temp_directory_path() / "airec_gravity_samples_test.csv";
  save_gravity_samples(set, path.string());
  GravitySampleReadOptions options;
  options.expected_joints = set.joint_names;
  const GravitySampleSet back = load_gravity_samples(path.string(), options);
  std::filesystem::remove(path);
  EXPECT_EQ(back.joint_names, set.joint_names);
  EXPECT_EQ(back.comments, set.comments);
  ASSERT_EQ(back.samples.size(), set.samples.size());
  for (std::size_t r = 0; r < set.samples.size(); ++r) {
    EXPECT_EQ(back.samples[r].pose, set.samples[r].pose);
    EXPECT_EQ(back.samples[r].direction, set.samples[r].direction);
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_NEAR(back.samples[r].q_rad[j], set.samples[r].q_rad[j], 1e-9);
      EXPECT_NEAR(back.samples[r].tau_Nm[j], set.samples[r].tau_Nm[j], 1e-9);
      EXPECT_NEAR(back.samples[r].temperature_degC[j], set.samples[r].temperature_degC[j], 1e-9);
    }
  }
  EXPECT_EQ(gravity_samples_csv(back), gravity_samples_csv(set));
}

}  // namespace
}  // namespace airec::host
