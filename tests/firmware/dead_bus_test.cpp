// What the leader does when its servos go away and come back, and what it tells the host, on the host with
// the real LeaderApp and HostLink:
//   - a dead servo bus latches the no-servos state after 11 failed reads: the loop keeps kicking the watchdog
//     (no reset loop), writes only zero currents, retries one read every 100 ticks, and reports the fault
//     stop with kFaultServoVanished over the link, the link staying alive;
//   - when a retry is answered, servos_answered_again() says so, and configure() runs the arm again;
//   - in the safe state the Fault frame carries boot()'s fault, detail and joint;
//   - torque_off_servos() switches torque off on every simulated servo that answers and says which did.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "airec/dxl/control_table.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/link/leader_link.hpp"
#include "airec/sim/arm_plant.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "app/boot.hpp"
#include "app/host_link.hpp"
#include "app/leader_app.hpp"
#include "app/servo_torque_off.hpp"
#include "leader_calibration_blob.hpp"

namespace airec::firmware {
namespace {

struct StepClock {
  std::uint64_t t_ns = 0;
  std::uint64_t now_ns() { return t_ns += 1'000'000; }
};
struct CountingWatchdog {
  int kicks = 0;
  void kick() { ++kicks; }
};
// The arm at rest at q = 0 while `alive`; a dead bus (every read times out) otherwise.
struct SwitchableBus {
  bool alive = true;
  int reads = 0;
  bool any_nonzero = false;
  BusStatus read_joints(JointReadings& r) {
    ++reads;
    r = JointReadings{};
    return alive ? BusStatus::kOk : BusStatus::kTimeout;
  }
  BusStatus write_goal_currents(const GoalCurrents& c) {
    for (const std::int16_t v : c) any_nonzero = any_nonzero || v != 0;
    return BusStatus::kOk;
  }
};
// Keeps every frame the leader sends.
struct RecordingPort {
  std::vector<hal::CanFrame> sent;
  bool send(const hal::CanFrame& f) {
    sent.push_back(f);
    return true;
  }
  bool receive(hal::ReceivedCanFrame&) { return false; }
};

using App = LeaderApp<StepClock, CountingWatchdog, SwitchableBus>;

class DeadBus : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(boot(kLeaderCalibrationBlob, calibration_, app_).running()); }
  void tick(int n) {
    for (int i = 0; i < n; ++i) {
      app_.tick();
      link_.after_tick(clock_.t_ns);
    }
  }
  std::vector<link::FaultReport> fault_frames() const {
    std::vector<link::FaultReport> out;
    for (const hal::CanFrame& f : port_.sent) {
      link::FaultReport r;
      if (link::decode(link::Arm::kLeft, f, r) == link::LinkStatus::kOk) out.push_back(r);
    }
    return out;
  }
  StepClock clock_;
  CountingWatchdog watchdog_;
  SwitchableBus bus_;
  RecordingPort port_;
  App app_{clock_, watchdog_, bus_};
  HostLink<RecordingPort, App> link_{port_, app_};
  BootCalibration calibration_;
};

TEST_F(DeadBus, LatchesNoServosKeepsKickingRetriesSlowlyAndRecovers) {
  tick(20);
  ASSERT_EQ(app_.state(), AppState::kRunning);
  bus_.alive = false;
  const int kicks_before = watchdog_.kicks;
  tick(11);  // 11 failed reads: the 11th latches
  EXPECT_TRUE(app_.no_servos());
  EXPECT_EQ(app_.state(), AppState::kFaultStop);
  EXPECT_EQ(app_.faults().stop_reason, FaultStopReason::kBusReadsFailing);
  EXPECT_EQ(watchdog_.kicks, kicks_before);  // the failed reads withheld their kicks, as before
  const int reads_at_latch = bus_.reads;
  bus_.any_nonzero = false;
  tick(1000);
  EXPECT_EQ(watchdog_.kicks, kicks_before + 1000) << "no servos must not become a watchdog reset loop";
  EXPECT_EQ(bus_.reads - reads_at_latch, 10) << "one retry every 100 ticks";
  EXPECT_EQ(app_.faults().no_servos_retries, 10u);
  EXPECT_FALSE(bus_.any_nonzero);
  EXPECT_FALSE(app_.servos_answered_again());
  // The host sees it: a Fault frame with the fault stop, the bus read and servo vanished flags, and the
  // LeaderState keeps coming every tick.
  bool reported = false;
  for (const link::FaultReport& r : fault_frames())
    reported = reported || ((r.fault_flags & link::kFaultServoVanished) &&
                            (r.fault_flags & link::kFaultStop) && (r.fault_flags & link::kFaultBusRead));
  EXPECT_TRUE(reported);
  EXPECT_EQ(link_.statistics().states_sent, 20u + 11u + 1000u);
  // Servo power is back: the next retry is answered; the board then sets the servos up and configures.
  bus_.alive = true;
  tick(100);
  EXPECT_TRUE(app_.servos_answered_again());
  EXPECT_EQ(app_.state(), AppState::kFaultStop);  // still no current until configured again
  ASSERT_EQ(app_.configure(calibration_.data.arm, calibration_.config), core::Status::kOk);
  EXPECT_FALSE(app_.no_servos());
  tick(5);
  EXPECT_EQ(app_.state(), AppState::kRunning);
}

TEST_F(DeadBus, SafeStateWithADeadBusKeepsKickingToo) {
  app_.enter_safe_state();
  bus_.alive = false;
  tick(11);
  EXPECT_TRUE(app_.no_servos());
  EXPECT_EQ(app_.state(), AppState::kSafeState);
  const int kicks = watchdog_.kicks;
  tick(50);
  EXPECT_EQ(watchdog_.kicks, kicks + 50);
}

TEST_F(DeadBus, FaultFrameCarriesTheBootFault) {
  std::vector<std::uint8_t> blob(kLeaderCalibrationBlob.begin(), kLeaderCalibrationBlob.end());
  blob[200] ^= 0x01;  // inside the CRC-covered part: a CRC mismatch
  const BootDecision d = boot(blob, calibration_, app_);
  ASSERT_FALSE(d.running());
  link_.set_boot_report(d);
  tick(3);
  const std::vector<link::FaultReport> faults = fault_frames();
  ASSERT_FALSE(faults.empty());
  const link::FaultReport& r = faults.back();
  EXPECT_TRUE(r.fault_flags & link::kFaultCalibrationInvalid);
  EXPECT_EQ(r.boot_fault, static_cast<std::uint8_t>(BootFault::kCalibrationRejected));
  EXPECT_EQ(r.boot_detail, d.fault_detail);
  EXPECT_EQ(r.boot_detail, static_cast<std::uint8_t>(core::BlobStatus::kCrcMismatch));
  EXPECT_EQ(r.boot_joint, -1);
  EXPECT_EQ(r.joint_mask, 0);
}

// Each port an inertia with viscous damping (as tests/sim/servo_bus_test.cpp).
class InertiaPlant final : public sim::ArmPlant {
 public:
  explicit InertiaPlant(std::size_t ports) : ports_(ports) {}
  std::span<sim::MotorPort> motors() override { return ports_; }
  double timestep_s() const override { return 0.001; }
  void step() override { time_s_ += 0.001; }
  double time_s() const override { return time_s_; }

 private:
  std::vector<sim::MotorPort> ports_;
  double time_s_ = 0.0;
};

TEST(TorqueOff, EveryAnsweringServoConfirmsAndIsLimp) {
  InertiaPlant plant(3);
  sim::World world(plant);
  sim::SimServoBus bus(world);
  std::vector<std::unique_ptr<sim::SimServo>> servos;
  for (std::uint8_t id : {1, 2, 4}) {  // no servo 3 on this bus
    sim::SimServoConfig c;
    c.id = id;
    servos.push_back(std::make_unique<sim::SimServo>(c));
    ASSERT_TRUE(world.attach(*servos.back(), servos.size() - 1));
    bus.attach(*servos.back());
  }
  // Torque on everywhere first (a broadcast write: no replies).
  std::array<std::uint8_t, 16> tx{};
  const std::array<std::uint8_t, 1> one{1};
  const dxl::EncodeResult on = dxl::encode_write(dxl::kBroadcastId, dxl::xm::kTorqueEnable.address, one, tx);
  ASSERT_TRUE(on.ok());
  ASSERT_TRUE(bus.send(std::span<const std::uint8_t>(tx.data(), on.size_bytes)));
  world.advance_by(1'000'000);
  for (const auto& s : servos) ASSERT_EQ(s->register_value(dxl::xm::kTorqueEnable), 1u);
  const std::array<std::uint8_t, 4> ids{1, 2, 3, 4};
  const std::uint16_t confirmed = torque_off_servos(bus, world.clock(), ids, 3'000'000);
  EXPECT_EQ(confirmed, 0b1011) << "servos 1, 2 and 4 confirmed; 3 is not there";
  for (const auto& s : servos) EXPECT_EQ(s->register_value(dxl::xm::kTorqueEnable), 0u);
}

}  // namespace
}  // namespace airec::firmware
