// The all-Dynamixel follower against simulated XM servos at the byte level: bring-up that never moves the
// arm, Sync Write of goal positions through the actuator mapping (a tandem pair, an offset, the gripper),
// the pose read back as FollowerState, and the Bus Watchdog stopping the servos when the bridge goes quiet.
#include "bridge/dynamixel_follower.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "bridge_test_config.hpp"
#include "inertia_plant.hpp"

namespace airec::host::bridge {
namespace {

struct Rig {
  sim::testing::InertiaPlant plant{4, 0.002, 0.05};
  sim::World world{plant};
  sim::SimServoBus bus{world};
  std::vector<std::unique_ptr<sim::SimServo>> servos;
  Rig() {
    const double start[4] = {0.3, -0.3, 0.5, 0.2};
    for (std::size_t i = 0; i < 4; ++i) {
      plant.motors()[i].position_rad = start[i];
      sim::SimServoConfig sc;
      sc.id = static_cast<std::uint8_t>(i + 1);
      servos.push_back(std::make_unique<sim::SimServo>(sc));
      EXPECT_TRUE(world.attach(*servos.back(), i));
      bus.attach(*servos.back());
    }
  }
};

hal::CanFrame command(double j0, double j1, double gripper) {
  link::FollowerCommand c;
  c.state = link::FollowerCommandState::kEngaged;
  c.channel_count = 3;
  c.target_rad = {j0, j1, gripper};
  hal::CanFrame f;
  EXPECT_EQ(link::encode(link::Arm::kLeft, c, f), link::LinkStatus::kOk);
  return f;
}

TEST(DynamixelFollower, BringUpEnablesTorqueWithoutMovingAndReportsThePose) {
  Rig rig;
  DynamixelFollower<sim::SimServoBus, sim::World> follower(
      rig.bus, rig.world, link::Arm::kLeft, testing::dynamixel_follower_arm_config(), "dxl-test");
  follower.open();
  for (const auto& s : rig.servos) {
    EXPECT_TRUE(s->torque_enabled());
    EXPECT_EQ(s->register_value(dxl::xm::kOperatingMode), 4u);
    EXPECT_EQ(s->register_value(dxl::xm::kBusWatchdog), 5u);  // 100 ms in 20 ms units
  }
  ReceivedCanFrame rx;
  ASSERT_TRUE(follower.receive(rx));
  link::FollowerState pose;
  ASSERT_EQ(link::decode(link::Arm::kLeft, rx.frame, pose), link::LinkStatus::kOk);
  EXPECT_NEAR(pose.position_rad[0], 0.3, 2e-3);  // joint 0 from its first actuator
  EXPECT_NEAR(pose.position_rad[1], 0.4, 2e-3);  // 0.5 minus the 0.1 offset
  EXPECT_NEAR(pose.position_rad[2], 0.2, 2e-3);
  EXPECT_FALSE(follower.receive(rx));  // once per read
  // Keep the watchdog fed with "stay where you are" and check nothing moved.
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE(follower.send(command(0.3, 0.4, 0.2)));
    rig.world.advance_by(1'000'000);
  }
  EXPECT_NEAR(rig.plant.motors()[0].position_rad, 0.3, 5e-3);
  EXPECT_NEAR(rig.plant.motors()[2].position_rad, 0.5, 5e-3);
}

TEST(DynamixelFollower, CommandsReachEveryActuatorThroughTheMappingAndTheWatchdogStopsThem) {
  Rig rig;
  DynamixelFollower<sim::SimServoBus, sim::World> follower(
      rig.bus, rig.world, link::Arm::kLeft, testing::dynamixel_follower_arm_config(), "dxl-test");
  follower.open();
  for (int i = 0; i < 800; ++i) {
    ASSERT_TRUE(follower.send(command(0.5, 0.6, 0.1)));
    rig.world.advance_by(1'000'000);
  }
  EXPECT_NEAR(rig.plant.motors()[0].position_rad, 0.5, 0.01);
  EXPECT_NEAR(rig.plant.motors()[1].position_rad, -0.5, 0.01);  // the mirrored tandem partner
  EXPECT_NEAR(rig.plant.motors()[2].position_rad, 0.7, 0.01);
  EXPECT_NEAR(rig.plant.motors()[3].position_rad, 0.1, 0.01);
  EXPECT_GE(follower.dxl_counters().sync_writes, 800u);
  EXPECT_GE(follower.dxl_counters().pose_reads, 800u / 50u);
  EXPECT_EQ(follower.dxl_counters().incomplete_pose_reads, 0u);
  // A command for another arm or with the wrong channel count never reaches the servos.
  hal::CanFrame other;
  link::FollowerCommand c;
  c.channel_count = 3;
  ASSERT_EQ(link::encode(link::Arm::kRight, c, other), link::LinkStatus::kOk);
  const auto writes = follower.dxl_counters().sync_writes;
  EXPECT_TRUE(follower.send(other));
  EXPECT_EQ(follower.dxl_counters().sync_writes, writes);
  // The bridge goes quiet: within the 100 ms watchdog every servo stops on its own.
  rig.world.advance_by(300'000'000);
  for (const auto& s : rig.servos) EXPECT_TRUE(s->bus_watchdog_expired());
}

TEST(DynamixelFollower, ASilentServoFailsBringUpNamingIt) {
  Rig rig;
  ArmBridgeConfig c = testing::dynamixel_follower_arm_config();
  c.dynamixel.ids = {1, 2, 9, 4};  // nobody answers id 9
  DynamixelFollower<sim::SimServoBus, sim::World> follower(rig.bus, rig.world, link::Arm::kLeft, c,
                                                           "dxl-test");
  try {
    follower.open();
    FAIL() << "open() accepted a missing servo";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("servo id 9"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no reply"), std::string::npos) << e.what();
  }
}

// D2 of issue 9: a kDisengaged command makes no servo move: no Goal Position is written, the servos hold.
TEST(DynamixelFollower, ADisengagedCommandWritesNoGoalPosition) {
  Rig rig;
  DynamixelFollower<sim::SimServoBus, sim::World> follower(
      rig.bus, rig.world, link::Arm::kLeft, testing::dynamixel_follower_arm_config(), "dxl-test");
  follower.open();
  const std::uint32_t goal = rig.servos[0]->register_value(dxl::xm::kGoalPosition);
  hal::CanFrame f = command(1.0, 1.0, 0.5);
  link::FollowerCommand c;
  ASSERT_EQ(link::decode(link::Arm::kLeft, f, c), link::LinkStatus::kOk);
  c.state = link::FollowerCommandState::kDisengaged;
  ASSERT_EQ(link::encode(link::Arm::kLeft, c, f), link::LinkStatus::kOk);
  for (int i = 0; i < 120; ++i) {
    ASSERT_TRUE(follower.send(f));
    rig.world.advance_by(1'000'000);
  }
  EXPECT_EQ(follower.dxl_counters().sync_writes, 0u);
  EXPECT_EQ(follower.dxl_counters().disengaged_commands, 120u);
  for (const auto& s : rig.servos) EXPECT_TRUE(s->torque_enabled());
  EXPECT_EQ(rig.servos[0]->register_value(dxl::xm::kGoalPosition), goal);
  EXPECT_NEAR(rig.plant.motors()[0].position_rad, 0.3, 0.01);
  // The pose is still read (the bridge keeps seeing the follower) and the Bus Watchdog stays fed by it.
  EXPECT_GE(follower.dxl_counters().pose_reads, 1u + 120u / 50u);
  for (const auto& s : rig.servos) EXPECT_FALSE(s->bus_watchdog_expired());
}

// D3: the FollowerState says what the servos say: torque on and no fault after bring-up; limp when a
// servo's torque went off; faulted when the Bus Watchdog stopped the servos; the sequence counts up.
TEST(DynamixelFollower, FollowerStateReportsTorqueAndFaultTruthfully) {
  Rig rig;
  DynamixelFollower<sim::SimServoBus, sim::World> follower(
      rig.bus, rig.world, link::Arm::kLeft, testing::dynamixel_follower_arm_config(), "dxl-test", 10);
  follower.open();
  auto next_state = [&]() {
    for (int i = 0; i < 10; ++i) {
      EXPECT_TRUE(follower.send(command(0.3, 0.4, 0.2)));
      rig.world.advance_by(1'000'000);
    }
    ReceivedCanFrame rx;
    link::FollowerState s;
    EXPECT_TRUE(follower.receive(rx));
    EXPECT_EQ(link::decode(link::Arm::kLeft, rx.frame, s), link::LinkStatus::kOk);
    return s;
  };
  ReceivedCanFrame rx;
  ASSERT_TRUE(follower.receive(rx));  // the bring-up pose
  const link::FollowerState healthy = next_state();
  EXPECT_TRUE(healthy.torque_on);
  EXPECT_FALSE(healthy.fault);

  // Another master turns one servo's torque off.
  std::array<std::uint8_t, 32> tx{};
  const std::array<std::uint8_t, 1> off{0};
  const dxl::EncodeResult e = dxl::encode_write(3, dxl::xm::kTorqueEnable.address, off, tx);
  ASSERT_TRUE(e.ok());
  ASSERT_TRUE(rig.bus.send(std::span<const std::uint8_t>(tx.data(), e.size_bytes)));
  std::array<std::uint8_t, 32> reply{};
  rig.bus.receive(reply, rig.world.now_ns() + 5'000'000);
  const link::FollowerState limp = next_state();
  EXPECT_FALSE(limp.torque_on);
  EXPECT_EQ(static_cast<std::uint16_t>(limp.sequence - healthy.sequence), 1u);

  // The bridge went quiet for 300 ms: the Bus Watchdog stopped the servos (goals refused until cleared).
  rig.world.advance_by(300'000'000);
  const link::FollowerState stopped = next_state();
  EXPECT_TRUE(stopped.fault);
  EXPECT_GT(follower.dxl_counters().health_faults, 0u);
}

}  // namespace
}  // namespace airec::host::bridge
