// The gravity calibration's way to the firmware, through the tools a user runs: a calibration file (masses
// 1.3 x the URDF's, as a real arm differs from its URDF), `airec calib neutral` on it, `airec calib blob
// --calib` from it; the leader firmware's boot() (firmware/app/boot.hpp) with the real LeaderApp runs on that
// blob with the file's gravity parameters, neutral posture and SHC limits in its core, and refuses the same
// blob with any one byte flipped (fault code: calibration refused, CRC or header).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "app/boot.hpp"
#include "app/leader_app.hpp"
#include "calibration/gravity_calibration.hpp"
#include "gravity_calibration_support.hpp"

namespace airec::firmware {
namespace {

struct StepClock {
  std::uint64_t t_ns = 0;
  std::uint64_t now_ns() { return t_ns += 1'000'000; }
};
struct CountingWatchdog {
  void kick() {}
};
struct RestingBus {  // the arm at rest at q = 0
  bool any_nonzero = false;
  BusStatus read_joints(JointReadings& r) {
    r = JointReadings{};
    return BusStatus::kOk;
  }
  BusStatus write_goal_currents(const GoalCurrents& c) {
    for (const std::int16_t v : c) any_nonzero = any_nonzero || v != 0;
    return BusStatus::kOk;
  }
};
using App = LeaderApp<StepClock, CountingWatchdog, RestingBus>;
using Bytes = std::vector<std::uint8_t>;

const std::string kLeaderUrdf = std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf";

int run(const std::string& command) {
  return std::system((command + " > /dev/null 2>&1").c_str());
}

class GravityCalibrationBoot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("airec_gravity_boot_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    arm_ = host::testing::load_test_arm(kLeaderUrdf);
    host::save_gravity_calibration(host::testing::nominal_gravity_calibration(arm_, 1.3), calib_path());
    const std::string airec = AIREC_BINARY;
    ASSERT_EQ(run(airec + " calib neutral --urdf " + kLeaderUrdf + " --calib " + calib_path()), 0);
    ASSERT_EQ(run(airec + " calib blob --urdf " + kLeaderUrdf + " --calib " + calib_path() +
                  " --feedforward --serial 4242 --out " + (dir_ / "leader.blob").string()),
              0);
    std::ifstream in(dir_ / "leader.blob", std::ios::binary);
    blob_.assign(std::istreambuf_iterator<char>(in), {});
    calibration_ = host::load_gravity_calibration(calib_path());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string calib_path() const { return (dir_ / "leader_gravity.toml").string(); }

  std::filesystem::path dir_;
  host::UrdfArm arm_;
  host::GravityCalibration calibration_;
  Bytes blob_;
  StepClock clock_;
  CountingWatchdog watchdog_;
  RestingBus bus_;
  App app_{clock_, watchdog_, bus_};
  BootCalibration boot_calibration_;
};

TEST_F(GravityCalibrationBoot, TheBlobCalibBlobWroteBootsWithTheCalibratedGravity) {
  ASSERT_FALSE(blob_.empty());
  ASSERT_TRUE(calibration_.neutral.has_value()) << "calib neutral wrote no [neutral]";
  const BootDecision d = boot(blob_, boot_calibration_, app_);
  ASSERT_TRUE(d.running()) << to_string(d.fault) << " detail " << int(d.fault_detail);
  EXPECT_EQ(d.calibration_serial, 4242u);
  for (int t = 0; t < 5; ++t) app_.tick();
  EXPECT_EQ(app_.state(), AppState::kRunning);

  const core::GravityModel<float>& gravity = app_.leader_core().gravity();
  ASSERT_EQ(gravity.parameters().link_count, 8);
  const core::GravityParameters<double> nominal = core::GravityParameters<double>::from_model(arm_.model);
  for (std::size_t k = 0; k < 8; ++k) {
    const auto& booted = gravity.parameters().links[k];
    const auto& file = calibration_.gravity.links[k];
    EXPECT_FLOAT_EQ(booted.mass_kg, static_cast<float>(file.mass_kg)) << k;
    for (int a = 0; a < 3; ++a)
      EXPECT_FLOAT_EQ(booted.first_moment_kg_m[a], static_cast<float>(file.first_moment_kg_m[a])) << k;
    EXPECT_NEAR(static_cast<double>(booted.mass_kg), 1.3 * nominal.links[k].mass_kg, 1e-6)
        << "not the URDF's";
    // The neutral posture and L of the file's [neutral].
    EXPECT_FLOAT_EQ(boot_calibration_.config.shc.neutral_rad[static_cast<int>(k)],
                    static_cast<float>(calibration_.neutral->q_rad[k]));
    EXPECT_FLOAT_EQ(boot_calibration_.config.shc.joints[k].limit_Nm,
                    static_cast<float>(calibration_.neutral->shc_limit_Nm[k]));
  }
  // The firmware's tau_g is the calibrated model's (in float), 1.3 x the URDF's.
  core::JointVec<float> q = core::JointVec<float>::Zero(), tau_fw;
  q.head(8) << 0.2f, 0.5f, -0.3f, -1.2f, 0.4f, 0.3f, -0.2f, 0.1f;
  gravity.torques_Nm(q, tau_fw);
  core::JointVec<double> tau_host;
  host::calibrated_gravity_model(arm_, calibration_).torques_Nm(q.cast<double>(), tau_host);
  EXPECT_GT(tau_host.norm(), 0.1);
  EXPECT_LT((tau_fw.cast<double>() - tau_host).cwiseAbs().maxCoeff(), 1e-5);
}

TEST_F(GravityCalibrationBoot, TheSameBlobWithOneByteFlippedIsRefused) {
  ASSERT_FALSE(blob_.empty());
  ASSERT_TRUE(boot(blob_, boot_calibration_, app_).running());
  // A byte of the gravity parameters of joint 4, one of the header, one of the neutral posture.
  const std::size_t gravity_byte = core::blob_layout::kFirstJoint + 3 * core::blob_layout::kJointBytes +
                                   core::blob_layout::kGravityMass + 1;
  const std::size_t neutral_byte =
      core::blob_layout::kFirstJoint + 6 * core::blob_layout::kJointBytes + core::blob_layout::kNeutral;
  for (const std::size_t at : {gravity_byte, neutral_byte, std::size_t{2}, blob_.size() - 1}) {
    Bytes bad = blob_;
    bad[at] ^= 0x10u;
    bus_.any_nonzero = false;
    const BootDecision d = boot(bad, boot_calibration_, app_);
    for (int t = 0; t < 5; ++t) app_.tick();
    EXPECT_FALSE(d.running()) << at;
    EXPECT_EQ(d.fault, BootFault::kCalibrationRejected) << at;
    EXPECT_NE(d.fault_detail, 0) << at;
    EXPECT_EQ(app_.state(), AppState::kSafeState) << at;
    EXPECT_FALSE(bus_.any_nonzero) << "drove a joint with byte " << at << " flipped";
    const auto detail = static_cast<core::BlobStatus>(d.fault_detail);
    EXPECT_EQ(detail, at < 4 ? core::BlobStatus::kBadMagic : core::BlobStatus::kCrcMismatch) << at;
  }
}

}  // namespace
}  // namespace airec::firmware
