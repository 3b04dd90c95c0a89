// HAL-in-the-loop: the leader's host link over the in-memory CAN bus, the host side played by the test with
// the same protocol code the bridge uses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "airec/sim/can_bus.hpp"
#include "app/host_link.hpp"
#include "sim/leader_session.hpp"

namespace airec::test {
namespace {

using Session = host::LeaderSession;
constexpr auto kTrigger = static_cast<std::size_t>(link::kLinkJoints - 1);  // the trigger's slot and servo
using Link =
    firmware::HostLink<sim::CanBusPort, std::remove_reference_t<decltype(std::declval<Session&>().app())>>;

struct LinkRig {
  explicit LinkRig(const host::LeaderSessionOptions& options = {}) : session(options) { listen(); }
  Session session;
  sim::CanBus bus;
  sim::CanBusPort& leader_port = bus.add_port();
  sim::CanBusPort& host_port = bus.add_port(4096);
  Link link{leader_port, session.app(), firmware::HostLinkConfig{link::Arm::kRight}};
  std::vector<link::LeaderState> states;
  std::vector<link::FaultReport> faults;
  std::vector<link::TimeSyncReply> time_replies;

  void listen() {
    session.set_on_tick([this] {
      link.after_tick(session.world().now_ns());
      hal::ReceivedCanFrame rx;
      while (host_port.receive(rx)) {
        const hal::CanFrame& f = rx.frame;
        link::LeaderState s;
        link::FaultReport r;
        link::TimeSyncReply t;
        if (link::decode(link::Arm::kRight, f, s) == link::LinkStatus::kOk) states.push_back(s);
        if (link::decode(link::Arm::kRight, f, r) == link::LinkStatus::kOk) faults.push_back(r);
        if (link::decode(link::Arm::kRight, f, t) == link::LinkStatus::kOk) time_replies.push_back(t);
      }
    });
  }
  template <typename Message>
  void send(const Message& m) {
    hal::CanFrame f;
    ASSERT_EQ(link::encode(link::Arm::kRight, m, f), link::LinkStatus::kOk);
    ASSERT_TRUE(host_port.send(f));
  }
  void send_estop(bool latch) {
    hal::CanFrame f;
    link::encode(link::Estop{latch, 1}, f);
    host_port.send(f);
  }
};

// The LeaderState's leader time without the 64-bit division (the leader's instruction budget): equal to
// now_ns / 1000 modulo 2^32 at the ends of each 32-bit half, around every wrap of the microsecond field, and
// on a million random readings over the whole uint64 range.
TEST(HostLinkHil, LeaderTimeInMicrosecondsIsExactlyTheDivision) {
  const auto want = [](std::uint64_t ns) { return static_cast<std::uint32_t>(ns / 1000); };
  std::vector<std::uint64_t> cases = {
      0,     1,           7,           8, 999, 1000, 1001, 0xFFFF'FFFFull, 0x1'0000'0000ull, 0x1'0000'0007ull,
      ~0ull, ~0ull - 999, ~0ull - 1000};
  for (std::uint64_t wrap = 1; wrap < 2000; ++wrap)  // the microsecond field wraps every 2^32 us
    for (const std::int64_t d : {-1001, -1000, -999, -1, 0, 1, 999, 1000})
      cases.push_back(wrap * 1000ull * (1ull << 32) + static_cast<std::uint64_t>(d));
  std::mt19937_64 rng(11);
  for (int i = 0; i < 1'000'000; ++i) cases.push_back(rng() >> (rng() % 64));
  for (const std::uint64_t ns : cases) ASSERT_EQ(firmware::microseconds_mod_2p32(ns), want(ns)) << ns;
}

// The heartbeat's milliseconds, the same way (they replaced static_cast<std::uint32_t>(now_ns / 1'000'000)).
TEST(HostLinkHil, HeartbeatTimeInMillisecondsIsExactlyTheDivision) {
  const auto want = [](std::uint64_t ns) { return static_cast<std::uint32_t>(ns / 1'000'000); };
  std::vector<std::uint64_t> cases = {0,
                                      1,
                                      63,
                                      64,
                                      999'999,
                                      1'000'000,
                                      1'000'001,
                                      0xFFFF'FFFFull,
                                      0x1'0000'0000ull,
                                      0x1'0000'003Full,
                                      ~0ull,
                                      ~0ull - 999'999,
                                      ~0ull - 1'000'000};
  for (std::uint64_t wrap = 1; wrap < 2000; ++wrap)  // the millisecond field wraps every 2^32 ms
    for (const std::int64_t d : {-1'000'001, -1'000'000, -999'999, -64, -1, 0, 1, 63, 64, 999'999, 1'000'000})
      cases.push_back(wrap * 1'000'000ull * (1ull << 32) + static_cast<std::uint64_t>(d));
  std::mt19937_64 rng(12);
  for (int i = 0; i < 1'000'000; ++i) cases.push_back(rng() >> (rng() % 64));
  for (const std::uint64_t ns : cases) ASSERT_EQ(firmware::milliseconds_mod_2p32(ns), want(ns)) << ns;
}

TEST(HostLinkHil, PublishesTheStateEveryTick) {
  LinkRig rig;
  rig.session.run_ticks(200);
  ASSERT_EQ(rig.states.size(), 200u);
  for (std::size_t i = 1; i < rig.states.size(); ++i)
    EXPECT_EQ(static_cast<std::uint16_t>(rig.states[i].sequence - rig.states[i - 1].sequence), 1u);
  const auto& last = rig.states.back();
  EXPECT_EQ(last.app_state, link::LeaderAppState::kRunning);
  EXPECT_TRUE(last.shc_enabled);
  EXPECT_TRUE(last.gravity_feedforward);
  const auto q = rig.session.joint_positions_rad();
  for (std::size_t j = 0; j < 8; ++j) EXPECT_NEAR(last.position_rad[j], q[j], 5e-3) << "joint " << j + 1;
  // The last slot is the gripper trigger's servo (the ninth on the bus), as read on the plant's trigger
  // joint.
  EXPECT_NEAR(last.position_rad[kTrigger], rig.session.trigger_position_rad(), 5e-3);
  for (const auto& s : rig.states) {
    ASSERT_TRUE(std::isfinite(s.position_rad[kTrigger])) << "state " << s.sequence;
    ASSERT_TRUE(std::isfinite(s.velocity_rad_s[kTrigger])) << "state " << s.sequence;
    ASSERT_NE(s.current_lsb[kTrigger], link::kNotAvailable) << "state " << s.sequence;
    ASSERT_EQ(s.fault_flags & link::kFaultJointReadingRejected, 0) << "state " << s.sequence;
  }
  EXPECT_EQ(rig.link.statistics().send_failures, 0u);
  EXPECT_EQ(rig.link.statistics().trigger_readings_rejected, 0u);
}

// The operator squeezes the trigger: its servo's angle arrives in the trigger's slot, tick by tick, and the
// homing loop is not touched by it (no Goal Current to the trigger's servo).
TEST(HostLinkHil, TheTriggerSlotFollowsTheTriggerServo) {
  LinkRig rig;
  rig.session.run_ticks(50);
  for (const double squeeze_rad : {0.15, 0.45, 0.3}) {
    rig.session.plant().set_posture({{"gripper_trigger", squeeze_rad}});
    // Two ticks: a simulated servo samples its encoder after each 1 ms physics step (sim_hal World), and
    // those steps are not aligned with the ticks, so the first read after the change may still carry the old
    // angle. Within an encoder tick (1.5 mrad), the wire's 0.1 mrad and what the unpowered trigger moves in
    // 2 ms.
    rig.session.run_ticks(2);
    EXPECT_NEAR(rig.states.back().position_rad[kTrigger], squeeze_rad, 5e-3);
  }
  EXPECT_EQ(rig.session.servo(kTrigger).register_signed(dxl::xm::kGoalCurrent), 0);
  EXPECT_EQ(rig.states.back().app_state, link::LeaderAppState::kRunning);
}

// D4: a leader without a trigger sends NaN in its slot (and "not available" for velocity and current), and
// that is no fault.
TEST(HostLinkHil, ALeaderWithoutATriggerSendsNaNInItsSlot) {
  host::LeaderSessionOptions o;
  o.has_trigger = false;
  LinkRig rig(o);
  rig.session.run_ticks(100);
  ASSERT_EQ(rig.states.size(), 100u);
  for (const auto& s : rig.states) {
    ASSERT_TRUE(std::isnan(s.position_rad[kTrigger]));
    ASSERT_TRUE(std::isnan(s.velocity_rad_s[kTrigger]));
    ASSERT_EQ(s.current_lsb[kTrigger], link::kNotAvailable);
    ASSERT_EQ(s.fault_flags & link::kFaultJointReadingRejected, 0);
  }
  EXPECT_EQ(rig.states.back().app_state, link::LeaderAppState::kRunning);
  const auto q = rig.session.joint_positions_rad();
  for (std::size_t j = 0; j < 8; ++j) EXPECT_NEAR(rig.states.back().position_rad[j], q[j], 5e-3);
}

void expect_trigger_flagged_and_joints_running(LinkRig& rig) {
  const auto& last = rig.states.back();
  EXPECT_TRUE(std::isnan(last.position_rad[kTrigger]));
  EXPECT_TRUE(std::isnan(last.velocity_rad_s[kTrigger]));
  EXPECT_EQ(last.current_lsb[kTrigger], link::kNotAvailable);
  EXPECT_TRUE(last.fault_flags & link::kFaultJointReadingRejected);
  ASSERT_FALSE(rig.faults.empty());
  EXPECT_EQ(rig.faults.back().joint_mask, 1u << kTrigger);  // the trigger's bit, no joint's
  EXPECT_GT(rig.link.statistics().trigger_readings_rejected, 0u);
  // The arm itself runs on: no joint rejected, no fault stop, SHC's currents on the joints, every joint sent.
  EXPECT_EQ(last.app_state, link::LeaderAppState::kRunning);
  EXPECT_EQ(rig.session.app().faults().rejected_joint_mask, 0u);
  bool any_current = false;
  for (auto c : rig.session.app().last_currents()) any_current = any_current || c != 0;
  EXPECT_TRUE(any_current);
  const auto q = rig.session.joint_positions_rad();
  for (std::size_t j = 0; j < 8; ++j) EXPECT_NEAR(last.position_rad[j], q[j], 5e-3) << "joint " << j + 1;
}

// The trigger's servo stops answering (a cable off the hand): NaN in its slot and the rejected-reading flag
// with the trigger's bit in the Fault frame; the joints are not stopped. Sync Read, so that the missing
// reply costs the trigger alone (with Fast Sync Read it costs the whole tick, as any servo's would).
TEST(HostLinkHil, ATriggerThatStopsAnsweringIsFlaggedAndTheJointsRunOn) {
  host::LeaderSessionOptions o;
  o.read_mode = dxl::ReadMode::kSyncRead;
  LinkRig rig(o);
  rig.session.run_ticks(50);
  ASSERT_TRUE(std::isfinite(rig.states.back().position_rad[kTrigger]));
  sim::FaultConfig gone;
  gone.vanished = true;
  rig.session.bus().set_faults(kTrigger, gone);
  rig.session.run_ticks(100);  // ten times the joints' limit of bad ticks in a row (AppSettings)
  expect_trigger_flagged_and_joints_running(rig);
}

// The same under Fast Sync Read, the firmware's default, where the silent trigger first takes the one
// combined reply with it: ArmBus loses 3 reads (check_after_failed_reads), finds the joints answering without
// the trigger and drops it, and the joints run on; every state sent from then on has the trigger NaN and
// flagged. Once the servo answers again, a probe (every 20 reads) brings it back and it is sent again.
TEST(HostLinkHil, ATriggerThatStopsAnsweringUnderFastSyncReadIsDroppedFlaggedAndComesBack) {
  host::LeaderSessionOptions o;
  ASSERT_EQ(o.read_mode, dxl::ReadMode::kFastSyncRead);
  LinkRig rig(o);
  rig.session.run_ticks(50);
  ASSERT_TRUE(std::isfinite(rig.states.back().position_rad[kTrigger]));
  sim::FaultConfig gone;
  gone.vanished = true;
  rig.session.bus().set_faults(kTrigger, gone);
  const std::size_t before = rig.states.size();
  rig.session.run_ticks(100);  // ten times the joints' limit of bad ticks in a row (AppSettings)
  expect_trigger_flagged_and_joints_running(rig);
  const auto& arm = rig.session.joint_bus().arm_bus().statistics();
  EXPECT_EQ(arm.drops, 1u);
  // The three lost reads before the check, each a bus read error to LeaderApp (its limit is 10 in a row).
  EXPECT_EQ(rig.session.app().faults().bus_read_errors, 3u);
  for (std::size_t i = before; i < rig.states.size(); ++i)
    ASSERT_TRUE(std::isnan(rig.states[i].position_rad[kTrigger])) << rig.states[i].sequence;
  rig.session.bus().set_faults(kTrigger, {});
  rig.session.run_ticks(25);  // the probe period (20) and the tick that was being read
  EXPECT_EQ(arm.readmissions, 1u);
  EXPECT_TRUE(std::isfinite(rig.states.back().position_rad[kTrigger]));
  EXPECT_EQ(rig.session.app().faults().bus_read_errors, 3u);  // none while it came back
  EXPECT_EQ(rig.states.back().app_state, link::LeaderAppState::kRunning);
}

// A reading beyond the trigger's reach is refused as a joint's would be: here the bounds are narrowed so that
// the released trigger (at 0 rad) is outside them.
TEST(HostLinkHil, ATriggerReadingBeyondItsReachIsRefusedAndTheJointsRunOn) {
  host::LeaderSessionOptions o;
  o.trigger_bounds = {0.2f, 0.6f, 19.0f};
  LinkRig rig(o);
  rig.session.run_ticks(100);
  ASSERT_LT(rig.session.trigger_position_rad(), 0.1);
  expect_trigger_flagged_and_joints_running(rig);
  EXPECT_EQ(rig.link.statistics().trigger_readings_rejected, 100u);  // every tick
}

TEST(HostLinkHil, EstopLatchesUntilExplicitlyReset) {
  LinkRig rig;
  rig.session.run_ticks(100);
  rig.send_estop(true);
  rig.session.run_ticks(5);
  for (auto c : rig.session.app().last_currents()) EXPECT_EQ(c, 0);
  EXPECT_TRUE(rig.states.back().fault_flags & link::kFaultEstopLatched);
  ASSERT_FALSE(rig.faults.empty());  // a fault frame announced it
  EXPECT_TRUE(rig.faults.back().fault_flags & link::kFaultEstopLatched);
  rig.session.run_ticks(50);  // stays latched by itself
  for (auto c : rig.session.app().last_currents()) EXPECT_EQ(c, 0);
  rig.send_estop(false);
  rig.session.run_ticks(5);
  EXPECT_FALSE(rig.session.app().estop_latched());
  bool any_current = false;
  for (auto c : rig.session.app().last_currents()) any_current = any_current || c != 0;
  EXPECT_TRUE(any_current);  // the feed-forward carries the arm again
}

TEST(HostLinkHil, NeutralUpdatesOnlyWhileShcIsOffThenTheArmHomesThere) {
  LinkRig rig;
  rig.session.run_ticks(300);
  link::NeutralUpdate n;
  for (std::size_t j = 0; j < 8; ++j) n.neutral_rad[j] = static_cast<float>(host::kWorkPosture_rad[j]);
  n.neutral_rad[2] += 0.4f;  // joint3 elsewhere
  rig.send(n);
  rig.session.run_ticks(2);
  EXPECT_EQ(rig.link.statistics().commands_refused, 1u);  // SHC is on: refused
  EXPECT_TRUE(rig.states.back().fault_flags & link::kFaultCommandRejected);
  rig.send(link::ShcCommand{false, 0xFF, 0xFFFF});
  rig.session.run_ticks(300);  // ramps out
  EXPECT_FALSE(rig.states.back().shc_enabled);
  EXPECT_FALSE(rig.states.back().shc_transitioning);
  rig.send(n);
  rig.session.run_ticks(2);
  EXPECT_EQ(rig.link.statistics().commands_refused, 1u);  // accepted this time
  EXPECT_NEAR(rig.session.app().leader_core().config().shc.neutral_rad[2], n.neutral_rad[2], 1e-6f);
  EXPECT_TRUE(rig.states.back().gravity_feedforward);  // the reconfiguration kept the feed-forward on
  rig.send(link::ShcCommand{true, 0xFF, 0xFFFF});
  rig.session.run_ticks(4000);
  EXPECT_NEAR(rig.session.joint_positions_rad()[2], n.neutral_rad[2], 0.05);
  // An invalid neutral (outside joint3's limits) is refused by the core's own validation.
  rig.send(link::ShcCommand{false, 0xFF, 0xFFFF});
  rig.session.run_ticks(300);
  n.neutral_rad[2] = 3.2f;
  rig.send(n);
  rig.session.run_ticks(2);
  EXPECT_EQ(rig.link.statistics().commands_refused, 2u);
}

TEST(HostLinkHil, TimeSyncAndMalformedFrames) {
  LinkRig rig;
  rig.session.run_ticks(10);
  rig.send(link::TimeSyncRequest{777, 1});
  hal::CanFrame bad;
  link::encode(link::Arm::kRight, link::ShcCommand{true, 0xFF, 0xFFFF}, bad);
  bad.data[3] = 9;  // reserved byte set
  rig.host_port.send(bad);
  rig.session.run_ticks(2);
  ASSERT_EQ(rig.time_replies.size(), 1u);
  EXPECT_EQ(rig.time_replies[0].host_time_us, 777u);
  EXPECT_NEAR(static_cast<double>(rig.time_replies[0].leader_time_us), rig.session.world().now_ns() / 1e3,
              3000.0);
  EXPECT_EQ(rig.link.statistics().frames_rejected, 1u);
}

}  // namespace
}  // namespace airec::test
