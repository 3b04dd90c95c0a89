// ArmBus's Fast Sync Read with a servo beyond the joints (the leader's gripper trigger) on the simulated bus:
// a silent extra servo is found and dropped from the request, so the joints read on; it is probed and asked
// again once it answers; a silent joint is never dropped (every read fails, as without the fallback). Nine
// simulated servos, IDs 1..9, the ninth the extra one, at 4 Mbps and 1 kHz of virtual time.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "airec/dxl/arm_bus.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "inertia_plant.hpp"

namespace airec::sim {
namespace {

constexpr std::size_t kServos = 9;
constexpr std::size_t kJoints = 8;
constexpr std::size_t kExtra = kServos - 1;  // the trigger's index
constexpr std::uint16_t kJointMask = 0xFF;
constexpr std::uint16_t kExtraBit = 1u << kExtra;

struct Rig {
  Rig() : plant(kServos, 0.01, 0.5), world(plant), bus(world), arm(bus, world.clock()) {
    for (std::size_t i = 0; i < kServos; ++i) {
      SimServoConfig c;
      c.id = static_cast<std::uint8_t>(i + 1);
      c.return_delay_time_2us = 0;  // as the leader sets them up (ArmBusConfig::return_delay_us 0)
      servos.push_back(std::make_unique<SimServo>(c));
      EXPECT_TRUE(world.attach(*servos.back(), i));
      bus.attach(*servos.back());
      ids[i] = c.id;
    }
  }
  dxl::Result configure(std::size_t required) {
    dxl::ArmBusConfig c{ids, dxl::ReadMode::kFastSyncRead};
    c.required_servos = required;
    return arm.configure(c);
  }
  // One tick: read, write zero currents, on to the next millisecond. Returns the read's feedback.
  const dxl::ArmFeedback& tick() {
    arm.read_feedback(feedback);
    EXPECT_TRUE(arm.write_goal_currents(zeros));
    world.advance_to(++ticks * 1'000'000);
    return feedback;
  }
  void set_silent(std::size_t index, bool silent) {
    FaultConfig f;
    f.vanished = silent;
    bus.set_faults(index, f);
  }

  testing::InertiaPlant plant;
  World world;
  SimServoBus bus;
  std::vector<std::unique_ptr<SimServo>> servos;
  std::array<std::uint8_t, kServos> ids{};
  dxl::ArmBus<SimServoBus, VirtualClock> arm;
  dxl::ArmFeedback feedback;
  std::array<std::int16_t, kServos> zeros{};
  std::uint64_t ticks = 0;
};

std::uint16_t valid_mask(const dxl::ArmFeedback& f) {
  return static_cast<std::uint16_t>(((1u << f.servo_count) - 1) & ~f.invalid_mask);
}

// The trigger goes silent: 3 reads fail (every servo's reading lost, the cost of one combined reply), the
// check of the joints alone answers, the Sync Read after it finds the trigger silent and drops it, and from
// then on every read has every joint and reports the trigger invalid and dropped, including the probe ticks.
// Once it answers again, the next probe (within 20 ticks) asks it again and it reads valid every tick.
TEST(ArmBusSilentServo, ASilentExtraServoIsDroppedTheJointsReadOnAndItComesBackAfterAProbe) {
  Rig rig;
  ASSERT_EQ(rig.configure(kJoints), dxl::Result::kOk);
  for (int t = 0; t < 50; ++t) ASSERT_EQ(rig.tick().invalid_mask, 0) << t;
  rig.set_silent(kExtra, true);
  int lost_reads = 0;
  int first_dropped = -1;
  for (int t = 0; t < 500; ++t) {
    const dxl::ArmFeedback& f = rig.tick();
    ASSERT_EQ(f.invalid_mask & kExtraBit, kExtraBit) << t;  // never a reading from a silent servo
    if (valid_mask(f) == 0) {
      ++lost_reads;
      ASSERT_LT(first_dropped, 0) << "a read lost every joint after the drop, tick " << t;
      continue;
    }
    ASSERT_EQ(valid_mask(f), kJointMask) << t;
    if (f.dropped_mask != 0 && first_dropped < 0) first_dropped = t;
    if (t > 4) {
      ASSERT_EQ(f.dropped_mask, kExtraBit) << t;
    }
  }
  // The default check_after_failed_reads: 3 reads lost, the fourth (the check) has the joints, the fifth
  // (the Sync Read) drops the trigger.
  EXPECT_EQ(lost_reads, 3);
  EXPECT_EQ(first_dropped, 4);
  EXPECT_EQ(rig.arm.statistics().required_only_checks, 1u);
  EXPECT_EQ(rig.arm.statistics().drops, 1u);
  // The confirming probe, then one per 20 reads after the drop: 1 + (500 - 5) / 20, give or take one.
  EXPECT_GE(rig.arm.statistics().probes, 24u);
  EXPECT_LE(rig.arm.statistics().probes, 26u);
  EXPECT_EQ(rig.arm.statistics().readmissions, 0u);
  EXPECT_EQ(rig.feedback.vanished_mask, kExtraBit);  // reported vanished as it would be under Sync Read

  rig.set_silent(kExtra, false);
  int back_after = -1;
  for (int t = 0; t < 100; ++t) {
    const dxl::ArmFeedback& f = rig.tick();
    ASSERT_EQ(f.invalid_mask & kJointMask, 0) << t;  // the joints read on through the probe and the return
    if (back_after < 0 && (f.invalid_mask & kExtraBit) == 0) back_after = t;
    if (back_after >= 0) {
      ASSERT_EQ(f.invalid_mask, 0) << t;
      ASSERT_EQ(f.dropped_mask, 0) << t;
    }
  }
  ASSERT_GE(back_after, 0);
  EXPECT_LE(back_after, 20);  // the probe period
  EXPECT_EQ(rig.arm.statistics().readmissions, 1u);
  EXPECT_EQ(rig.feedback.vanished_mask, 0);
}

// A joint that goes silent is not dropped: every read after it fails, the check included, as it did before
// the fallback existed, so the loop stops on failing reads (LeaderApp) within its bound.
TEST(ArmBusSilentServo, ASilentJointIsNeverDroppedAndEveryReadFails) {
  Rig rig;
  ASSERT_EQ(rig.configure(kJoints), dxl::Result::kOk);
  for (int t = 0; t < 50; ++t) ASSERT_EQ(rig.tick().invalid_mask, 0) << t;
  rig.set_silent(6, true);  // joint7
  for (int t = 0; t < 100; ++t) {
    const dxl::ArmFeedback& f = rig.tick();
    ASSERT_EQ(valid_mask(f), 0) << t;
    ASSERT_EQ(f.dropped_mask, 0) << t;
  }
  EXPECT_EQ(rig.arm.statistics().drops, 0u);
  EXPECT_EQ(rig.arm.statistics().probes, 0u);
  EXPECT_GE(rig.arm.statistics().required_only_checks, 20u);  // one every 4 reads, all failing
  EXPECT_EQ(rig.feedback.vanished_mask, 0x1FF);
}

// Without extra servos (required_servos 0: all required) a silent servo is never dropped either.
TEST(ArmBusSilentServo, WhenEveryServoIsRequiredNothingIsDropped) {
  Rig rig;
  ASSERT_EQ(rig.configure(0), dxl::Result::kOk);
  rig.tick();
  rig.set_silent(kExtra, true);
  for (int t = 0; t < 100; ++t) ASSERT_EQ(valid_mask(rig.tick()), 0) << t;
  EXPECT_EQ(rig.arm.statistics().required_only_checks, 0u);
  EXPECT_EQ(rig.arm.statistics().drops, 0u);
  EXPECT_EQ(rig.arm.configure({rig.ids, dxl::ReadMode::kFastSyncRead, 0, 0, 5, kServos + 1}),
            dxl::Result::kBadArgument);
}

// Three lost reads in a row that were noise (the trigger answers): the check and the Sync Read after it find
// every servo answering, nothing is dropped and the full read goes on.
TEST(ArmBusSilentServo, ThreeLostReadsOfNoiseDropNothing) {
  Rig rig;
  ASSERT_EQ(rig.configure(kJoints), dxl::Result::kOk);
  rig.tick();
  FaultConfig noisy;
  noisy.drop_probability = 1.0;  // joint3's answers lost: every combined reply cut short
  rig.bus.set_faults(2, noisy);
  for (int t = 0; t < 3; ++t) ASSERT_EQ(valid_mask(rig.tick()), 0) << t;
  rig.bus.set_faults(2, {});
  EXPECT_EQ(valid_mask(rig.tick()), kJointMask);  // the check: the joints alone
  EXPECT_EQ(rig.tick().invalid_mask, 0);          // the Sync Read: every servo
  for (int t = 0; t < 100; ++t) {
    ASSERT_EQ(rig.tick().invalid_mask, 0) << t;
    ASSERT_EQ(rig.feedback.dropped_mask, 0) << t;
  }
  EXPECT_EQ(rig.arm.statistics().required_only_checks, 1u);
  EXPECT_EQ(rig.arm.statistics().probes, 1u);
  EXPECT_EQ(rig.arm.statistics().drops, 0u);
}

// A fault-free session never leaves the normal read: no check, no drop, no probe in 2000 ticks.
TEST(ArmBusSilentServo, AHealthyBusNeverChecksOrProbes) {
  Rig rig;
  ASSERT_EQ(rig.configure(kJoints), dxl::Result::kOk);
  for (int t = 0; t < 2000; ++t) ASSERT_EQ(rig.tick().invalid_mask, 0) << t;
  EXPECT_EQ(rig.arm.statistics().required_only_checks, 0u);
  EXPECT_EQ(rig.arm.statistics().probes, 0u);
}

}  // namespace
}  // namespace airec::sim
