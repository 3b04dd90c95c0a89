// HAL-in-the-loop: the leader loop's determinism, its handling of bus faults, and its timing on the modelled
// bus.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "sim/leader_session.hpp"

namespace airec::test {
namespace {

using HilRig = host::LeaderSession;
using HilOptions = host::LeaderSessionOptions;
using host::kWorkPosture_rad;

std::vector<sim::PathWaypoint> task() {
  return {{0.0, {0.0, 0.0, 0.0}}, {1.0, {0.04, 0.0, 0.0}}, {2.0, {0.04, 0.03, 0.03}}, {3.0, {0.0, 0.0, 0.0}}};
}

void hold_and_move(HilRig& rig, std::uint64_t seed) {
  sim::OperatorConfig c;
  c.noise_seed = 10 + seed;
  c.disturbance_seed = 20 + seed;
  c.weight_support_fraction = 0.0;
  rig.attach_operator(c, sim::TaskPath::relative_to(rig.plant().end_effector_position_m(), task()));
}

struct Trace {
  std::vector<sim::WireEvent> wire;
  std::vector<double> joints;
  std::vector<std::int16_t> currents;
};

Trace run_traced(std::uint64_t seed) {
  HilRig rig;
  hold_and_move(rig, seed);
  Trace t;
  rig.bus().set_wire_log(&t.wire);
  rig.set_on_tick([&] {
    const auto q = rig.joint_positions_rad();
    t.joints.insert(t.joints.end(), q.begin(), q.end());
    const auto& c = rig.app().last_currents();
    t.currents.insert(t.currents.end(), c.begin(), c.end());
  });
  rig.run_ticks(1500);
  rig.bus().set_wire_log(nullptr);
  return t;
}

TEST(LoopHil, TwoRunsWithOneSeedAreBitIdentical) {
  const Trace a = run_traced(3), b = run_traced(3), c = run_traced(4);
  ASSERT_FALSE(a.wire.empty());
  EXPECT_EQ(a.wire, b.wire);  // every byte on the line, and when it ended, in ns
  ASSERT_EQ(a.joints.size(), b.joints.size());
  EXPECT_EQ(std::memcmp(a.joints.data(), b.joints.data(), a.joints.size() * sizeof(double)), 0);
  EXPECT_EQ(a.currents, b.currents);
  EXPECT_NE(std::memcmp(a.joints.data(), c.joints.data(), a.joints.size() * sizeof(double)),
            0);  // seeds matter
  std::printf("  %zu wire bytes and %zu joint samples identical across two runs\n", a.wire.size(),
              a.joints.size() / 8);
}

// With Sync Read each servo's reply is its own packet, so a fault costs that joint alone: this test measures
// that isolation and so reads with Sync Read (the Fast Sync Read default's figures are the next test's).
TEST(LoopHil, CorruptAndMissingRepliesAreCountedAndNeverActedOn) {
  HilOptions o;
  o.read_mode = dxl::ReadMode::kSyncRead;
  HilRig rig(o);
  hold_and_move(rig, 1);
  sim::FaultConfig faults;
  faults.corrupt_probability = 0.1;
  faults.drop_probability = 0.1;
  rig.bus().set_faults(2, faults);  // joint3's servo
  double worst_used_error = 0.0;
  rig.set_on_tick([&] {
    // What the loop used for joint3 is a real reading (possibly a tick or two old), never the garbage.
    if (rig.app().state() != firmware::AppState::kRunning) return;
    const double truth = rig.joint_positions_rad()[2];
    worst_used_error =
        std::max(worst_used_error, std::fabs(static_cast<double>(rig.app().used_position_rad()[2]) - truth));
  });
  rig.run_ticks(2000);
  const sim::FaultCounters injected = rig.bus().fault_counters(2);
  const auto& arm = rig.joint_bus().arm_bus();
  std::printf(
      "  injected: %u corrupted, %u dropped of %u answers; detected: %u CRC errors, %u missing replies, "
      "%u readings rejected; worst error of the joint3 angle used: %.4f rad\n",
      injected.corrupted, injected.dropped, injected.answers, arm.receiver_statistics().crc_errors,
      arm.statistics().missing_replies, rig.app().faults().rejected_readings, worst_used_error);
  EXPECT_GT(injected.corrupted, 100u);
  EXPECT_GT(injected.dropped, 100u);
  EXPECT_EQ(arm.receiver_statistics().crc_errors, injected.corrupted);
  EXPECT_EQ(arm.statistics().missing_replies, injected.corrupted + injected.dropped);
  EXPECT_EQ(rig.app().faults().rejected_readings, injected.corrupted + injected.dropped);
  EXPECT_EQ(rig.app().faults().rejected_joint_mask, 1u << 2);
  EXPECT_EQ(rig.app().state(), firmware::AppState::kRunning);  // isolated faults are ridden out
  EXPECT_LT(worst_used_error, 0.02);
}

// The combined reply of a Fast Sync Read has one CRC for the nine servos: one servo's corrupted or missing
// part loses the whole read for that tick. The loop then holds every joint at its last good position (at
// rest) for the tick, counts a bus read error and withholds the watchdog kick; it never acts on the damaged
// bytes, and isolated faults are ridden out.
TEST(LoopHil, FastSyncReadLosesTheWholeReadForOneTickPerFault) {
  HilRig rig;  // the default: Fast Sync Read
  ASSERT_EQ(rig.options().read_mode, dxl::ReadMode::kFastSyncRead);
  hold_and_move(rig, 1);
  sim::FaultConfig faults;
  faults.corrupt_probability = 0.1;
  faults.drop_probability = 0.1;
  rig.bus().set_faults(2, faults);  // joint3's servo
  std::array<double, 8> worst_used_error{};
  rig.set_on_tick([&] {
    if (rig.app().state() != firmware::AppState::kRunning) return;
    const auto q = rig.joint_positions_rad();
    for (std::size_t j = 0; j < 8; ++j)
      worst_used_error[j] =
          std::max(worst_used_error[j],
                   std::fabs(static_cast<double>(rig.app().used_position_rad()[static_cast<int>(j)]) - q[j]));
  });
  rig.run_ticks(2000);
  const sim::FaultCounters injected = rig.bus().fault_counters(2);
  const auto& arm = rig.joint_bus().arm_bus();
  const double worst = *std::max_element(worst_used_error.begin(), worst_used_error.end());
  std::printf(
      "  Fast Sync Read, injected: %u corrupted, %u dropped of %u answers; detected: %u CRC errors, %u "
      "incomplete reads, %u missing servo replies, %u bus read errors, %u readings rejected; worst error of "
      "a "
      "joint angle used: %.4f rad; %u checks of the joints alone, %u probes, %u drops\n",
      injected.corrupted, injected.dropped, injected.answers, arm.receiver_statistics().crc_errors,
      arm.statistics().incomplete_reads, arm.statistics().missing_replies, rig.app().faults().bus_read_errors,
      rig.app().faults().rejected_readings, worst, arm.statistics().required_only_checks,
      arm.statistics().probes, arm.statistics().drops);
  EXPECT_GT(injected.corrupted, 100u);
  EXPECT_GT(injected.dropped, 100u);
  // A corrupted part fails the packet's CRC; a dropped one ends the reply early (no CRC to fail).
  EXPECT_EQ(arm.receiver_statistics().crc_errors, injected.corrupted);
  // At 20 % faults, three lost reads in a row happen: ArmBus then checks the joints alone and, if they
  // answer, does one Sync Read of every servo (a probe) to see whether the trigger is silent (dynamixel.md,
  // "A silent servo under Fast Sync Read"). It never is here, so it is never dropped. A fault in a Fast
  // Sync Read (the check included) loses the whole read: a bus read error, 9 servos missed (the check does
  // not ask the trigger). A fault in a probe costs joint3 alone: one rejected reading, one missed. Each
  // good check is one more incomplete read (the trigger not asked) and is followed by one probe.
  const auto& s = arm.statistics();
  EXPECT_EQ(s.drops, 0u);
  EXPECT_LE(s.probes, s.required_only_checks);
  EXPECT_EQ(rig.app().faults().bus_read_errors + rig.app().faults().rejected_readings,
            injected.corrupted + injected.dropped);
  EXPECT_LE(rig.app().faults().rejected_readings, s.probes);
  EXPECT_EQ(s.incomplete_reads, injected.corrupted + injected.dropped + s.probes);
  EXPECT_EQ(s.missing_replies,
            9u * rig.app().faults().bus_read_errors + rig.app().faults().rejected_readings + s.probes);
  EXPECT_EQ(rig.app().state(), firmware::AppState::kRunning);
  EXPECT_LT(worst, 0.02);  // every joint, not only joint3, is held a tick now and then
}

TEST(LoopHil, AServoThatVanishesIsReportedWithinBoundedTicks) {
  HilOptions o;
  o.read_mode = dxl::ReadMode::kSyncRead;  // the joint is named; with Fast Sync Read see the next test
  HilRig rig(o);
  hold_and_move(rig, 2);
  rig.run_ticks(500);
  ASSERT_EQ(rig.app().state(), firmware::AppState::kRunning);
  sim::FaultConfig gone;
  gone.vanished = true;
  rig.bus().set_faults(7, gone);  // joint8's servo is unplugged
  int ticks_to_report = -1, ticks_to_stop = -1;
  for (int t = 1; t <= 50; ++t) {
    rig.run_ticks(1);
    if (ticks_to_report < 0 && (rig.joint_bus().last_feedback().vanished_mask & (1u << 7)))
      ticks_to_report = t;
    if (ticks_to_stop < 0 && rig.app().state() == firmware::AppState::kFaultStop) ticks_to_stop = t;
  }
  std::printf("  servo 8 vanished: reported after %d ticks, fault stop after %d ticks\n", ticks_to_report,
              ticks_to_stop);
  ASSERT_GT(ticks_to_report, 0);
  EXPECT_LE(ticks_to_report, 5);
  ASSERT_GT(ticks_to_stop, 0);
  EXPECT_LE(ticks_to_stop, 12);
  EXPECT_EQ(rig.app().faults().stop_joint, 7);
  for (std::int16_t c : rig.app().last_currents()) EXPECT_EQ(c, 0);  // limp, not driving on stale data
}

// With Fast Sync Read a servo that vanishes cuts every combined reply short: the whole read fails each tick,
// so the loop stops on failing bus reads (not on one joint) within the same bound, and goes limp.
TEST(LoopHil, WithFastSyncReadAVanishedServoStopsTheLoopWithinBoundedTicks) {
  HilRig rig;
  hold_and_move(rig, 2);
  rig.run_ticks(500);
  ASSERT_EQ(rig.app().state(), firmware::AppState::kRunning);
  sim::FaultConfig gone;
  gone.vanished = true;
  rig.bus().set_faults(7, gone);
  int ticks_to_report = -1, ticks_to_stop = -1;
  for (int t = 1; t <= 50; ++t) {
    rig.run_ticks(1);
    if (ticks_to_report < 0 && (rig.joint_bus().last_feedback().vanished_mask & (1u << 7)))
      ticks_to_report = t;
    if (ticks_to_stop < 0 && rig.app().state() == firmware::AppState::kFaultStop) ticks_to_stop = t;
  }
  std::printf("  Fast Sync Read, servo 8 vanished: reported after %d ticks, fault stop after %d ticks\n",
              ticks_to_report, ticks_to_stop);
  ASSERT_GT(ticks_to_report, 0);
  EXPECT_LE(ticks_to_report, 5);
  ASSERT_GT(ticks_to_stop, 0);
  EXPECT_LE(ticks_to_stop, 12);
  EXPECT_EQ(rig.app().faults().stop_reason, firmware::FaultStopReason::kBusReadsFailing);
  for (std::int16_t c : rig.app().last_currents()) EXPECT_EQ(c, 0);
}

void print_timing(const char* what, const core::LoopStatistics& s, std::uint32_t read_ns) {
  std::printf(
      "  %s: %llu ticks, mean %.0f us, max %.0f us, %llu overruns, %llu missed deadlines; last read %.0f "
      "us\n",
      what, static_cast<unsigned long long>(s.ticks), s.mean_tick_ns() / 1e3, s.max_tick_ns / 1e3,
      static_cast<unsigned long long>(s.overruns), static_cast<unsigned long long>(s.missed_deadlines),
      read_ns / 1e3);
}

TEST(LoopHil, AtFourMbpsWithReturnDelayZeroATickFitsInOneMillisecond) {
  for (const auto mode : {dxl::ReadMode::kSyncRead, dxl::ReadMode::kFastSyncRead}) {
    HilOptions o;
    o.read_mode = mode;
    HilRig rig(o);
    rig.run_ticks(500);
    const auto& s = rig.app().loop_statistics();
    print_timing(
        mode == dxl::ReadMode::kSyncRead ? "Sync Read, return delay 0" : "Fast Sync Read, return delay 0", s,
        rig.joint_bus().arm_bus().statistics().last_read_ns);
    EXPECT_EQ(s.ticks, 500u);
    EXPECT_EQ(s.overruns, 0u);
    EXPECT_EQ(s.missed_deadlines, 0u);
    EXPECT_LT(s.max_tick_ns, 1'000'000u);
    EXPECT_EQ(rig.app().state(), firmware::AppState::kRunning);
  }
}

TEST(LoopHil, WithTheDefaultReturnDelayTheLoopReportsOverruns) {
  HilOptions o;
  o.read_mode = dxl::ReadMode::kSyncRead;  // nine return delays a read: the worst case
  o.return_delay_2us = 250;                // the factory setting: 500 us per servo
  HilRig rig(o);
  rig.run_ticks(200);
  const auto& s = rig.app().loop_statistics();
  print_timing("Sync Read, return delay 500 us", s, rig.joint_bus().arm_bus().statistics().last_read_ns);
  EXPECT_EQ(s.ticks, 200u);
  EXPECT_EQ(s.overruns, s.ticks);  // every tick is too long, and it says so
  EXPECT_GT(s.missed_deadlines, 2 * s.ticks);
  EXPECT_GT(s.max_tick_ns, 4'000'000u);
}

}  // namespace
}  // namespace airec::test
