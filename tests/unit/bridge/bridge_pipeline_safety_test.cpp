// The pipeline's safety holes of issue 9, each driven through the real pipeline (decode, validate, map,
// safety filter, encode) on virtual time: start-up outside the limits, a disengaged arm under gravity, an
// e-stop the bridge saw only in the leader's states, follower health, a long e-stop, a leader without a
// trigger, classic-CAN frames. Virtual time throughout: every bound below is exact, not a timing margin.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "bridge/bridge_pipeline.hpp"
#include "bridge/sim_follower.hpp"
#include "bridge_test_config.hpp"
#include "bridge_test_frames.hpp"

namespace airec::host::bridge {
namespace {

using link::Arm;
using testing::control_frame;
using testing::estop_frame;
using testing::follower_frame;
using testing::leader_frame;
constexpr std::uint64_t kMs = 1'000'000;

// Runs the pipeline as the loop does (deadlines up to t, then the frame) and keeps the left arm's
// follower commands, decoded from the wire.
struct Driver {
  explicit Driver(const BridgeConfig& c) : p(c) {}
  BridgePipeline p;
  std::vector<link::FollowerCommand> left;
  void take(const OutputFrame& o) {
    link::FollowerCommand c;
    if (o.bus == Bus::kFollower && link::decode(Arm::kLeft, o.frame, c) == link::LinkStatus::kOk)
      left.push_back(c);
  }
  void feed(Bus bus, const hal::CanFrame& f, std::uint64_t t) {
    p.advance_to(t, [this](const OutputFrame& o, std::uint64_t) { take(o); });
    p.on_frame(bus, f, t);
    for (const OutputFrame& o : p.outputs()) take(o);
    p.clear_outputs();
  }
};

BridgeConfig left_only() {
  BridgeConfig c = testing::test_bridge_config();
  c.arms[1].enabled = false;
  return c;
}

// Item 4: a follower at 2.9 rad with an upper limit of 2.5 is told 2.9 while disengaged (before: clamped to
// 2.5, which a follower executing it literally moved to without an engage); engaging ramps it in.
TEST(BridgePipelineSafety, AFollowerOutsideItsLimitsIsNotMovedUntilEngagedAndThenRampsIn) {
  Driver d(left_only());
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 2.9), t);
  for (int i = 0; i < 50; ++i) d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 1.0), t += kMs);
  ASSERT_FALSE(d.left.empty());
  for (const auto& c : d.left) {
    EXPECT_EQ(c.state, link::FollowerCommandState::kDisengaged);
    EXPECT_NEAR(c.target_rad[0], 2.9, 1e-4);  // its own pose, not the limit
  }
  d.left.clear();
  d.feed(Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage, 0b01), t);
  double previous = 2.9;
  for (int i = 0; i < 3000; ++i) {
    if (i % 10 == 0) d.feed(Bus::kFollower, follower_frame(Arm::kLeft, previous), t);
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 1.0), t += kMs);
  }
  ASSERT_GT(d.left.size(), 2900u);
  for (const auto& c : d.left) {
    // Never a clamp jump: inward at no more than the engage speed per period (0.3 rad/s, one wire LSB).
    EXPECT_LE(c.target_rad[0], previous + 1e-9);
    EXPECT_GE(c.target_rad[0], previous - 0.3e-3 - 1e-4);
    previous = c.target_rad[0];
  }
  // 3 s at 0.3 rad/s from 2.9: inside the limits by now, still ramping toward the leader at 1.0.
  EXPECT_LT(previous, 2.5);
  EXPECT_GT(previous, 1.5);
}

// Item 14 (gravity creep): a follower that executes every command literally and sags 0.2 mrad below it
// under gravity. Before, the disengaged command re-commanded its own sagged pose every report, walking the
// arm down 0.2 mrad per report (2 rad in 10 s); now the command is frozen at the pose it had.
TEST(BridgePipelineSafety, ADisengagedArmIsNotWalkedDownByItsOwnSag) {
  Driver d(left_only());
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  double follower_q = 0.5;
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, follower_q), t);
  for (int i = 0; i < 10'000; ++i) {
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
    ASSERT_FALSE(d.left.empty());
    follower_q = d.left.back().target_rad[0] - 2e-4;  // goes where it is told, sags below it
    d.feed(Bus::kFollower, follower_frame(Arm::kLeft, follower_q), t);
  }
  EXPECT_EQ(d.left.back().state, link::FollowerCommandState::kDisengaged);
  EXPECT_NEAR(follower_q, 0.5 - 2e-4, 1e-4);  // sagged once, not 10,000 times
}

// Item 6: with engage_on_start, a leader that latched its e-stop while the bridge was not running (the
// bridge never saw the Estop frame, only states flagged e-stop) must not move the arm on its reset alone.
TEST(BridgePipelineSafety, AnEstopSeenOnlyInTheLeadersStatesNeedsAnExplicitEngageAfterTheReset) {
  BridgeConfig config = left_only();
  config.engage_on_start = true;
  Driver d(config);
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  for (int i = 0; i < 100; ++i)
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.8, 0, link::kFaultEstopLatched), t += kMs);
  // The reset on the leader: healthy states again, the leader 0.8 rad away.
  for (int i = 0; i < 500; ++i) {
    if (i % 10 == 0) d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.8), t += kMs);
  }
  for (const auto& c : d.left) {
    ASSERT_EQ(c.state, link::FollowerCommandState::kDisengaged);
    ASSERT_NEAR(c.target_rad[0], 0.0, 1e-4);
  }
  EXPECT_EQ(d.p.stats().arms[0].leader_estop_states, 100u);
  // The explicit engage moves it, through the ramp.
  d.feed(Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage, 0b01), t);
  d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.8), t += kMs);
  EXPECT_EQ(d.left.back().state, link::FollowerCommandState::kEngaging);
}

// Item 6: an engaged arm whose leader reports an e-stop in its states is disengaged at once; when the leader
// resets, the arm does not come back through the stale hold's ramp by itself.
TEST(BridgePipelineSafety, AnEngagedArmWhoseLeaderReportsAnEstopStaysStoppedAfterTheReset) {
  BridgeConfig config = left_only();
  config.engage_on_start = true;
  Driver d(config);
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  for (int i = 0; i < 100; ++i) d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  ASSERT_EQ(d.p.safety_state(Arm::kLeft), BridgeState::kEngaged);
  d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0, 0, link::kFaultEstopLatched), t += kMs);
  EXPECT_EQ(d.p.safety_state(Arm::kLeft), BridgeState::kDisengaged);
  EXPECT_EQ(d.p.stats().arms[0].leader_estop_disengages, 1u);
  d.left.clear();
  for (int i = 0; i < 200; ++i) {
    if (i % 10 == 0) d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.5), t += kMs);
  }
  for (const auto& c : d.left) ASSERT_EQ(c.state, link::FollowerCommandState::kDisengaged);
}

// Item 7: engage is refused, with its reason counted, when the follower reports a fault, reports torque
// off, or has been silent for longer than follower_state_timeout (before: accepted in all three).
TEST(BridgePipelineSafety, EngageIsRefusedWhenTheFollowerIsFaultedLimpOrSilent) {
  Driver d(left_only());
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  auto engage = [&] {
    d.feed(Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage, 0b01), t);
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
    return d.p.safety_state(Arm::kLeft);
  };
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0, true, true), t);  // faulted
  EXPECT_EQ(engage(), BridgeState::kDisengaged);
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0, false, false), t);  // limp
  EXPECT_EQ(engage(), BridgeState::kDisengaged);
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);  // healthy, then 60 s of silence
  t += 60'000 * kMs;
  EXPECT_EQ(engage(), BridgeState::kDisengaged);
  const auto& s = d.p.stats().arms[0];
  EXPECT_EQ(s.engage_refused, 3u);
  EXPECT_EQ(s.engage_refused_by.fault, 1u);
  EXPECT_EQ(s.engage_refused_by.torque_off, 1u);
  EXPECT_EQ(s.engage_refused_by.silent, 1u);
  EXPECT_EQ(s.last_health_problem, FollowerHealth::kSilent);
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);  // back: engage is taken
  EXPECT_NE(engage(), BridgeState::kDisengaged);
}

// Item 7: an engaged arm is disengaged (no motion command), with its reason, when its follower faults,
// goes limp, or falls silent; silence is found within one hold step (1.5 periods) of the timeout.
TEST(BridgePipelineSafety, AMovingArmIsDisengagedWhenItsFollowerFaultsGoesLimpOrFallsSilent) {
  BridgeConfig config = left_only();
  config.arms[0].follower_state_timeout_ns = 100 * kMs;
  Driver d(config);
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  std::uint64_t last_follower = 0;
  auto engaged_arm = [&] {
    d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
    last_follower = t;
    d.feed(Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage, 0b01), t);
    for (int i = 0; i < 20; ++i) d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
    ASSERT_EQ(d.p.safety_state(Arm::kLeft), BridgeState::kEngaged);
  };
  engaged_arm();
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0, true, true), t);
  d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  EXPECT_EQ(d.left.back().state, link::FollowerCommandState::kDisengaged);
  engaged_arm();
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0, false, false), t);
  d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  EXPECT_EQ(d.left.back().state, link::FollowerCommandState::kDisengaged);
  engaged_arm();
  // The leader keeps sending; the follower says nothing more.
  while (d.p.safety_state(Arm::kLeft) != BridgeState::kDisengaged && t < last_follower + 1000 * kMs)
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  EXPECT_GT(t, last_follower + 100 * kMs);
  EXPECT_LE(t, last_follower + 101 * kMs);  // the first leader state after the timeout
  const auto& s = d.p.stats().arms[0];
  EXPECT_EQ(s.disengaged_by.fault, 1u);
  EXPECT_EQ(s.disengaged_by.torque_off, 1u);
  EXPECT_EQ(s.disengaged_by.silent, 1u);
  // Silent with the leader silent too: the hold steps find it.
  engaged_arm();
  d.p.advance_to(t + 200 * kMs, [&d](const OutputFrame& o, std::uint64_t) { d.take(o); });
  EXPECT_EQ(d.p.safety_state(Arm::kLeft), BridgeState::kDisengaged);
  EXPECT_EQ(s.disengaged_by.silent, 2u);
}

// Item 7: a follower that repeats its last state (stuck, or a replay) is not alive; one that restarted its
// count is taken again after a run of consecutive states.
TEST(BridgePipelineSafety, FollowerStatesThatDoNotAdvanceAreNotASignOfLife) {
  BridgeConfig config = left_only();
  config.arms[0].follower_state_timeout_ns = 100 * kMs;
  Driver d(config);
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  const hal::CanFrame stuck = follower_frame(Arm::kLeft, 0.0);
  d.feed(Bus::kFollower, stuck, t);
  for (int i = 0; i < 300; ++i) {
    d.feed(Bus::kFollower, stuck, t);
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  }
  EXPECT_EQ(d.p.stats().arms[0].follower_states_old, 300u);
  d.feed(Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage, 0b01), t);
  EXPECT_EQ(d.p.stats().arms[0].engage_refused_by.silent, 1u);
  // The follower restarts at sequence 1: after a run of consecutive states it is alive again.
  for (std::uint16_t s = 1; s <= LeaderValidator::kResyncRun; ++s) {
    link::FollowerState st;
    st.sequence = s;
    st.torque_on = true;
    st.channel_count = 9;
    st.position_rad.fill(0.0);
    hal::CanFrame f;
    ASSERT_EQ(link::encode(Arm::kLeft, st, f), link::LinkStatus::kOk);
    d.feed(Bus::kFollower, f, t);
  }
  d.feed(Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage, 0b01), t);
  d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  EXPECT_NE(d.p.safety_state(Arm::kLeft), BridgeState::kDisengaged);
}

// Item 10 through the pipeline: after a 40 s leader e-stop (40,000 refused states) the next healthy states
// are taken at once (before: the next 25,536 were refused as old).
TEST(BridgePipelineSafety, AFortySecondLeaderEstopDoesNotLockOutTheStatesAfterIt) {
  Driver d(left_only());
  std::uint64_t t = 0;
  std::uint16_t seq = 0;
  for (int i = 0; i < 100; ++i) d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  for (int i = 0; i < 40'000; ++i) {
    if (i % 50 == 0) d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
    d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0, 0, link::kFaultEstopLatched), t += kMs);
  }
  d.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  const auto accepted_before = d.p.validator_counters(Arm::kLeft).accepted;
  for (int i = 0; i < 100; ++i) d.feed(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  EXPECT_EQ(d.p.validator_counters(Arm::kLeft).accepted - accepted_before, 100u);
  EXPECT_EQ(d.p.validator_counters(Arm::kLeft).duplicates_or_old, 0u);
}

// Item 12 and D4: a trigger outside its range is refused; a leader configured without a trigger (NaN in the
// slot) is accepted, its joints drive the follower, and the follower's gripper holds its own pose.
TEST(BridgePipelineSafety, TheTriggerIsCheckedAndALeaderWithoutOneLeavesTheGripperWhereItIs) {
  BridgeConfig with = left_only();
  with.arms[0].leader.lower_rad[8] = -0.05;
  with.arms[0].leader.upper_rad[8] = 0.65;
  Driver a(with);
  std::uint64_t t = 0;
  a.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  link::LeaderState st;
  st.sequence = 1;
  st.app_state = link::LeaderAppState::kRunning;
  st.position_rad.fill(0.0f);
  st.position_rad[8] = 3.0f;
  hal::CanFrame f;
  ASSERT_EQ(link::encode(Arm::kLeft, st, f), link::LinkStatus::kOk);
  a.feed(Bus::kLeader, f, t += kMs);
  EXPECT_EQ(a.p.validator_counters(Arm::kLeft).refused, 1u);

  BridgeConfig without = left_only();
  without.arms[0].leader.has_trigger = false;
  without.engage_on_start = true;
  Driver b(without);
  t = 0;
  b.feed(Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);  // its gripper at 0.4
  std::uint16_t seq = 0;
  for (int i = 0; i < 1000; ++i) {
    if (i % 10 == 0)
      b.feed(Bus::kFollower, follower_frame(Arm::kLeft, b.p.last_command(Arm::kLeft).target_rad[0]), t);
    st.sequence = ++seq;
    st.position_rad.fill(0.1f);
    st.position_rad[8] = std::nanf("");  // D4: no trigger servo
    ASSERT_EQ(link::encode(Arm::kLeft, st, f), link::LinkStatus::kOk);
    b.feed(Bus::kLeader, f, t += kMs);
  }
  EXPECT_EQ(b.p.validator_counters(Arm::kLeft).refused, 0u);
  EXPECT_EQ(b.p.stats().arms[0].mapped_invalid, 0u);
  ASSERT_EQ(b.left.back().state, link::FollowerCommandState::kEngaged);
  EXPECT_NEAR(b.left.back().target_rad[0], 0.1, 0.011);                  // the joints follow
  for (const auto& c : b.left) EXPECT_NEAR(c.target_rad[8], 0.4, 1e-4);  // the gripper holds
}

// Item 13: the classic-CAN fallback is not supported; its frames are counted for the report, not decoded.
TEST(BridgePipelineSafety, ClassicStateFramesAreCountedAsUnsupported) {
  Driver d(testing::test_bridge_config());
  hal::CanFrame f;
  f.fd = false;
  f.length_bytes = 8;
  for (const auto m :
       {link::Message::kClassicStateA, link::Message::kClassicStateB, link::Message::kClassicStateC}) {
    f.id = link::frame_id(Arm::kRight, m);
    d.feed(Bus::kLeader, f, kMs);
  }
  EXPECT_EQ(d.p.stats().arms[1].classic_state_frames, 3u);
  EXPECT_EQ(d.p.stats().arms[0].classic_state_frames, 0u);
  EXPECT_EQ(d.p.stats().arms[1].leader_frames, 0u);
}

// D3 with the real simulated follower: its FollowerState is truthful, so when its servos go limp the
// pipeline disengages the arm, and it refuses to engage until torque is back.
TEST(BridgePipelineSafety, TheSimulatedFollowerReportsItsHealthAndThePipelineActsOnIt) {
  BridgeConfig config = left_only();
  config.follower = FollowerKind::kSim;
  config.engage_on_start = true;
  std::uint64_t now = 0;
  SimFollowerSink sim(sim_follower_config_for(config), [&now] { return now; });
  BridgePipeline p(config);
  std::uint16_t seq = 0;
  auto run_ms = [&](int ms) {
    for (int i = 0; i < ms; ++i) {
      now += kMs;
      ReceivedCanFrame rx;
      while (sim.receive(rx)) p.on_frame(Bus::kFollower, rx.frame, rx.rx_time_ns);
      p.advance_to(now, [&sim](const OutputFrame& o, std::uint64_t) {
        if (o.bus == Bus::kFollower) sim.send(o.follower, o.frame);
      });
      p.on_frame(Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.2), now);
      for (const OutputFrame& o : p.outputs())
        if (o.bus == Bus::kFollower) sim.send(o.follower, o.frame);
      p.clear_outputs();
    }
  };
  run_ms(100);
  EXPECT_NE(p.safety_state(Arm::kLeft), BridgeState::kDisengaged);
  EXPECT_TRUE(p.stats().arms[0].follower_torque_on);
  EXPECT_GT(p.stats().arms[0].follower_states, 90u);
  EXPECT_EQ(p.stats().arms[0].follower_states_old, 0u);  // its sequence increases
  sim.set_torque_on(Arm::kLeft, false);
  run_ms(5);
  EXPECT_EQ(p.safety_state(Arm::kLeft), BridgeState::kDisengaged);
  EXPECT_EQ(p.stats().arms[0].disengaged_by.torque_off, 1u);
  hal::CanFrame engage;
  ASSERT_EQ(link::encode(link::BridgeControl{link::BridgeControlCommand::kEngage, 0b01}, engage),
            link::LinkStatus::kOk);
  p.on_frame(Bus::kLeader, engage, now);
  EXPECT_EQ(p.stats().arms[0].engage_refused_by.torque_off, 1u);
  sim.set_torque_on(Arm::kLeft, true);
  run_ms(5);
  p.on_frame(Bus::kLeader, engage, now);
  run_ms(1);
  EXPECT_NE(p.safety_state(Arm::kLeft), BridgeState::kDisengaged);
}

}  // namespace
}  // namespace airec::host::bridge
