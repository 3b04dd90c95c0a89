// The calibration blob committed with the firmware (firmware/test/leader_calibration_blob.hpp) against what
// the generator makes from the URDF now: byte for byte, so neither a URDF change nor a codec change can leave
// the image on a stale blob. And the blob against the hand-copied arm table it replaced in the self-test
// image: the same arm and settings, so the image's scenarios test the same controller as before.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>

#include "calibration/calibration_blob_io.hpp"
#include "leader_arm_table.hpp"
#include "leader_calibration_blob.hpp"

namespace airec {
namespace {

// The generator's command, as the header's comment must state it (run from the repository root).
const std::string kCommand =
    "airec calib blob --urdf models/leader_arm.urdf --neutral 0,0,0,0,0,0,0,0 --feedforward --alpha 0 "
    "--servo-model 1020 --first-id 1 --serial 20261212 --format cpp --cpp-name kLeaderCalibrationBlob "
    "--out firmware/test/leader_calibration_blob.hpp";

core::CalibrationData generated() {
  host::CalibrationBlobOptions o;
  o.neutral_rad.assign(8, 0.0);
  o.gravity_feedforward = true;
  o.servo_model_number = core::kXm430W350.model_number;
  o.first_servo_id = 1;
  o.created_serial = 20261212;
  const host::CalibrationBuildResult r =
      host::calibration_data_from_urdf(std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf", o);
  EXPECT_TRUE(r.ok) << r.error;
  return r.data;
}

TEST(LeaderCalibrationBlob, IsWhatTheGeneratorMakesFromTheUrdf) {
  core::BlobStatus status = core::BlobStatus::kOk;
  const std::vector<std::uint8_t> expected = host::encode_calibration_blob_bytes(generated(), status);
  ASSERT_EQ(status, core::BlobStatus::kOk);
  const auto& committed = firmware::kLeaderCalibrationBlob;
  ASSERT_EQ(committed.size(), expected.size()) << "regenerate from the repository root with:\n  " << kCommand;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(committed[i], expected[i])
        << "first difference at byte " << i << "; regenerate from the repository root with:\n  " << kCommand;
  }
}

TEST(LeaderCalibrationBlob, HeaderNamesTheCommandThatMadeIt) {
  std::ifstream in(std::string(AIREC_SOURCE_DIR) + "/firmware/test/leader_calibration_blob.hpp");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("//   " + kCommand + "\n"), std::string::npos);
}

TEST(LeaderCalibrationBlob, CarriesTheArmAndSettingsOfTheReplacedTable) {
  core::CalibrationData blob;
  ASSERT_EQ(core::decode_calibration_blob(firmware::kLeaderCalibrationBlob, blob), core::BlobStatus::kOk);
  core::LeaderCoreConfig<float> from_blob;
  ASSERT_EQ(core::make_leader_core_config(blob, from_blob), core::BlobStatus::kOk);
  core::ArmModel<float> table;
  firmware::fill_leader_arm_model(table);
  core::LeaderCoreConfig<float> from_table;
  firmware::fill_leader_core_config(from_table);

  ASSERT_EQ(blob.arm.joint_count, table.joint_count);
  EXPECT_STREQ(blob.arm.name.c_str(), table.name.c_str());
  for (int i = 0; i < table.joint_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& b = blob.arm.joints[k];
    const auto& t = table.joints[k];
    EXPECT_STREQ(b.name.c_str(), t.name.c_str());
    EXPECT_EQ(b.origin_xyz_m, t.origin_xyz_m) << "joint " << i + 1;
    EXPECT_EQ(b.origin_rotation, t.origin_rotation) << "joint " << i + 1;
    EXPECT_EQ(b.axis, t.axis) << "joint " << i + 1;
    EXPECT_EQ(b.lower_rad, t.lower_rad);
    EXPECT_EQ(b.upper_rad, t.upper_rad);
    EXPECT_EQ(b.max_velocity_rad_s, t.max_velocity_rad_s);
    EXPECT_EQ(b.link_mass_kg, t.link_mass_kg);
    EXPECT_NEAR((b.link_com_m - t.link_com_m).norm(), 0.0f, 1e-9f) << "joint " << i + 1;
    const auto& bs = from_blob.shc.joints[k];
    const auto& ts = from_table.shc.joints[k];
    EXPECT_EQ(bs.limit_Nm, ts.limit_Nm);
    EXPECT_EQ(bs.kp_Nm_per_rad, ts.kp_Nm_per_rad);
    EXPECT_EQ(bs.kd_Nm_s_per_rad, ts.kd_Nm_s_per_rad);
    EXPECT_EQ(bs.enabled, ts.enabled);
    EXPECT_EQ(from_blob.actuators[k].model_number, from_table.actuators[k].model_number);
    EXPECT_EQ(from_blob.actuators[k].current_limit_lsb, from_table.actuators[k].current_limit_lsb);
  }
  EXPECT_EQ(from_blob.shc.neutral_rad, from_table.shc.neutral_rad);
  EXPECT_EQ(from_blob.shc.gravity_feedforward, from_table.shc.gravity_feedforward);
  EXPECT_EQ(from_blob.shc.limit_shift_alpha, from_table.shc.limit_shift_alpha);
}

}  // namespace
}  // namespace airec
