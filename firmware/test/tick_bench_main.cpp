// The tick-bench image for the emulated board: the instructions of one whole control tick (tick_bench.hpp),
// counted by the QEMU plugin between bench_full_tick_begin/end, and of its core step alone between
// bench_tick_begin/end (tests/firmware/build_and_run.sh bench). It boots from the image's calibration blob as
// the leader does, runs 2000 SysTick-paced ticks with SHC on against the in-image plant, released displaced
// (saturated homing, then the linear band near neutral), and checks that the bracket held real work: every
// reply decoded, every position as the plant's, a LeaderState published every tick. Exit 0 and "AIREC TICK
// BENCH PASS" only if all checks hold.
#include <cmath>
#include <cstdint>

#include "app/boot.hpp"
#include "board.hpp"
#include "checks.hpp"
#include "in_image_plant.hpp"
#include "leader_arm_table.hpp"
#include "leader_calibration_blob.hpp"
#include "semihosting.hpp"
#include "tick_bench.hpp"

namespace {

namespace mps2 = airec::board::mps2_an386;
namespace sh = airec::board::semihosting;
namespace core = airec::core;
namespace fw = airec::firmware;
namespace dxl = airec::dxl;

constexpr int kTicks = 2000;
constexpr std::uint32_t kWatchdogTimeoutTicks = 50;

fw::BootCalibration g_calibration;
fw::test::InImagePlant g_plant;
fw::test::TickBench<mps2::SysTickClock, mps2::SoftwareWatchdog> g_bench{mps2::board().clock,
                                                                        mps2::board().watchdog};
fw::test::Checks g_checks;

constexpr bool kFast = decltype(g_bench)::kReadMode == dxl::ReadMode::kFastSyncRead;

}  // namespace

int main() {
  sh::write0("airec leader firmware tick bench, board mps2-an386 (Cortex-M4F)\n");
  if (!mps2::board_init()) {
    sh::write0("FAIL board_init\nAIREC TICK BENCH FAIL\n");
    return 1;
  }
  const fw::BootDecision d = fw::boot(fw::kLeaderCalibrationBlob, g_calibration, g_bench.app());
  const bool ready = g_checks.check(
      d.running() && g_bench.configure(g_calibration.data.arm, g_calibration.config) == core::Status::kOk &&
          g_plant.configure(g_calibration.data.arm, core::kXm430W350, fw::test::PlantSettings{}) ==
              core::Status::kOk,
      kFast ? "boot from the blob; Dynamixel joint bus (Fast Sync Read, 9 servos) and plant configured"
            : "boot from the blob; Dynamixel joint bus (Sync Read, 9 servos) and plant configured");
  if (!ready) {
    sh::write0("AIREC TICK BENCH FAIL\n");
    return 1;
  }
  core::JointVec<float> q0;
  for (int i = 0; i < fw::kLeaderJointCount; ++i)
    q0[i] = fw::kReferencePosture_rad[static_cast<std::size_t>(i)];  // 0.2-0.8 rad from neutral
  g_plant.reset(q0);
  g_plant.set_held(false);
  mps2::board().watchdog.start(kWatchdogTimeoutTicks);
  bool ticked = true;
  float worst_read_error_rad = 0.0f;
  for (int t = 0; t < kTicks && ticked; ++t) {
    mps2::board().clock.wait_for_next_tick();  // the SysTick interrupt then falls outside the bracket
    ticked = g_bench.tick(g_plant);
    worst_read_error_rad = std::fmax(worst_read_error_rad, g_bench.read_error_rad());
  }
  const auto& app = g_bench.app();
  const auto& arm = g_bench.joint_bus().arm_bus();
  float deviation_rad = 0.0f;
  for (int i = 0; i < fw::kLeaderJointCount; ++i)
    deviation_rad = std::fmax(deviation_rad,
                              std::fabs(g_plant.position_rad()[i] - g_calibration.config.shc.neutral_rad[i]));
  g_checks.check(ticked && app.state() == fw::AppState::kRunning && app.faults().rejected_readings == 0,
                 "every tick ran over the Dynamixel codec, no reading rejected");
  g_checks.check(arm.statistics().reads == static_cast<std::uint32_t>(kTicks) &&
                     arm.statistics().writes == static_cast<std::uint32_t>(kTicks) &&
                     arm.statistics().missing_replies == 0 && arm.receiver_statistics().crc_errors == 0 &&
                     arm.receiver_statistics().packets == (kFast ? 1u : 9u) * kTicks,
                 kFast ? "every tick decoded one combined reply of nine servos and encoded one Sync Write"
                       : "every tick decoded nine status packets and encoded one Sync Write");
  // A reply carries whole encoder ticks (2 pi / 4096 = 1.53 mrad): the plant's position rounded to one.
  g_checks.check(worst_read_error_rad <= 0.0008f,
                 "the positions decoded equal the plant's within half an encoder tick");
  g_checks.check(g_bench.frames_published() >= static_cast<std::uint32_t>(kTicks),
                 "a LeaderState encoded every tick");
  // So that the count includes the trigger's conversion, validation and encoding, as on the leader.
  g_checks.check(app.raw_readings().trigger == fw::TriggerReading::kOk &&
                     g_bench.link_statistics().trigger_readings_rejected == 0,
                 "the gripper trigger read, validated and published every tick");
  g_checks.check(deviation_rad <= 0.06f, "the released arm homed to within 0.06 rad of neutral (SHC on)");
  sh::write0("INFO worst read error ");
  sh::write_fixed(worst_read_error_rad * 1000.0f, 3);
  sh::write0(" mrad, frames published ");
  sh::write_uint(g_bench.frames_published());
  sh::write0(", bytes to the servos ");
  sh::write_uint(g_bench.bytes_to_servos());
  sh::write0(", final max |q - neutral| ");
  sh::write_fixed(deviation_rad, 4);
  sh::write0(" rad\n");
  sh::write_uint(static_cast<std::uint64_t>(g_checks.total() - g_checks.failed()));
  sh::write0(" of ");
  sh::write_uint(static_cast<std::uint64_t>(g_checks.total()));
  sh::write0(" checks passed\n");
  const bool pass = g_checks.failed() == 0;
  sh::write0(pass ? "AIREC TICK BENCH PASS\n" : "AIREC TICK BENCH FAIL\n");
  return pass ? 0 : 1;
}
