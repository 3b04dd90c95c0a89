#include "bridge/bridge_pipeline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "bridge_test_config.hpp"

namespace airec::host::bridge {
namespace {

using link::Arm;
constexpr std::uint64_t kMs = 1'000'000;

hal::CanFrame leader_frame(Arm arm, std::uint16_t seq, double q, std::uint32_t leader_us = 0) {
  link::LeaderState s;
  s.sequence = seq;
  s.leader_time_us = leader_us;
  s.app_state = link::LeaderAppState::kRunning;
  s.position_rad.fill(static_cast<float>(q));
  s.position_rad[8] = 0.5f;  // gripper trigger half way
  hal::CanFrame f;
  EXPECT_EQ(link::encode(arm, s, f), link::LinkStatus::kOk);
  return f;
}

hal::CanFrame follower_frame(Arm arm, double q) {
  link::FollowerState s;
  s.channel_count = 9;
  s.torque_on = true;
  s.position_rad.fill(q);
  s.position_rad[8] = 0.4;  // the gripper where a half-way trigger maps it
  hal::CanFrame f;
  EXPECT_EQ(link::encode(arm, s, f), link::LinkStatus::kOk);
  return f;
}

hal::CanFrame control_frame(link::BridgeControlCommand c, std::uint8_t mask = 0b11) {
  hal::CanFrame f;
  EXPECT_EQ(link::encode(link::BridgeControl{c, mask}, f), link::LinkStatus::kOk);
  return f;
}

// Every output the pipeline produced, in order, as the loop would send them.
std::vector<OutputFrame> g_sent;

// The follower commands sent since the last call (decoded).
std::vector<std::pair<Arm, link::FollowerCommand>> take_commands(BridgePipeline& p) {
  for (const OutputFrame& o : p.outputs()) g_sent.push_back(o);
  p.clear_outputs();
  std::vector<std::pair<Arm, link::FollowerCommand>> out;
  for (const OutputFrame& o : g_sent) {
    if (o.bus != Bus::kFollower) continue;
    for (Arm arm : {Arm::kLeft, Arm::kRight}) {
      link::FollowerCommand c;
      if (link::decode(arm, o.frame, c) == link::LinkStatus::kOk) out.emplace_back(arm, c);
    }
  }
  g_sent.clear();
  return out;
}

void collect(const OutputFrame& o, std::uint64_t) {
  g_sent.push_back(o);
}
void advance(BridgePipeline& p, std::uint64_t t) {
  for (const OutputFrame& o : p.outputs()) g_sent.push_back(o);
  p.clear_outputs();
  p.advance_to(t, collect);
}

// Runs the pipeline as the loop does: deadlines up to t, then the frame.
void feed(BridgePipeline& p, Bus bus, const hal::CanFrame& f, std::uint64_t t) {
  advance(p, t);
  p.on_frame(bus, f, t);
  for (const OutputFrame& o : p.outputs()) g_sent.push_back(o);
  p.clear_outputs();
}

TEST(BridgePipeline, CommandsNothingUntilTheFollowerPoseIsKnownAndRefusesToEngage) {
  BridgePipeline p(testing::test_bridge_config());
  std::uint64_t t = 1000 * kMs;
  feed(p, Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage), t);
  for (int i = 1; i <= 50; ++i)
    feed(p, Bus::kLeader, leader_frame(Arm::kLeft, static_cast<std::uint16_t>(i), 1.0), t += kMs);
  EXPECT_TRUE(take_commands(p).empty());
  EXPECT_EQ(p.stats().arms[0].engage_refused, 1u);
  EXPECT_EQ(p.stats().arms[1].engage_refused, 1u);
  EXPECT_GT(p.stats().arms[0].steps, 40u);  // the filter ran; only its output was withheld
}

TEST(BridgePipeline, DisengagedHoldsTheFollowerPoseThenEngagesBumplessly) {
  BridgePipeline p(testing::test_bridge_config());
  std::uint64_t t = 5 * kMs;
  feed(p, Bus::kFollower, follower_frame(Arm::kLeft, -0.5), t);
  for (int i = 1; i <= 10; ++i)
    feed(p, Bus::kLeader, leader_frame(Arm::kLeft, static_cast<std::uint16_t>(i), 1.0), t += kMs);
  auto held = take_commands(p);
  ASSERT_FALSE(held.empty());
  for (const auto& [arm, c] : held) {
    EXPECT_EQ(arm, Arm::kLeft);
    EXPECT_EQ(c.state, link::FollowerCommandState::kDisengaged);
    EXPECT_NEAR(c.target_rad[0], -0.5, 1e-4);  // where the follower is, not where the leader is
    EXPECT_NEAR(c.current_limit_A[3], 1.5, 1e-3);
  }
  feed(p, Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage, 0b01), t);
  double last = -0.5;
  int engaged_at = -1;
  for (int i = 11; i < 11 + 6000 && engaged_at < 0; ++i) {
    feed(p, Bus::kLeader, leader_frame(Arm::kLeft, static_cast<std::uint16_t>(i), 1.0), t += kMs);
    for (const auto& [arm, c] : take_commands(p)) {
      EXPECT_LE(c.target_rad[0] - last, 0.3e-3 + 1e-4) << "ramp faster than engage_speed at " << i;
      EXPECT_GE(c.target_rad[0], last - 1e-4);
      last = c.target_rad[0];
      if (c.state == link::FollowerCommandState::kEngaged) engaged_at = i;
    }
  }
  // 1.5 rad at 0.3 rad/s: about 5 s of 1 kHz ticks.
  EXPECT_GT(engaged_at, 11 + 4900);
  EXPECT_NEAR(last, 1.0, 0.011);
}

TEST(BridgePipeline, StaleLeaderHoldsAndReturnsOnlyThroughTheRamp) {
  BridgeConfig config = testing::test_bridge_config();
  config.arms[1].enabled = false;
  config.engage_on_start = true;
  BridgePipeline p(config);
  std::uint64_t t = 0;
  feed(p, Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  std::uint16_t seq = 0;
  for (int i = 0; i < 200; ++i) feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  ASSERT_EQ(p.stats().arms[0].state, BridgeState::kEngaged);
  take_commands(p);
  // The leader goes silent for 50 ms: the hold steps run on their own and the watchdog trips at 20 ms.
  advance(p, t + 50 * kMs);
  t += 50 * kMs;
  EXPECT_EQ(p.stats().arms[0].state, BridgeState::kStaleHold);
  EXPECT_EQ(p.safety_counters(Arm::kLeft).stale_events, 1u);
  EXPECT_GE(p.stats().arms[0].hold_steps, 30u);
  for (const auto& [arm, c] : take_commands(p)) EXPECT_NEAR(c.target_rad[0], 0.0, 1e-4);
  // It comes back 1 rad away: the follower ramps at engage speed, it does not jump.
  feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 1.0), t += kMs);
  auto cmds = take_commands(p);
  ASSERT_FALSE(cmds.empty());  // a hold step that fell due, then the new state's step
  EXPECT_EQ(cmds.back().second.state, link::FollowerCommandState::kEngaging);
  for (const auto& [arm, c] : cmds) EXPECT_LE(c.target_rad[0], 0.3e-3 + 1e-4);
}

TEST(BridgePipeline, HoldAndEstopKeepTheLastCommandWhateverTheFollowerReports) {
  // A follower that lags (or is pushed) reports a pose away from the command: in stale hold and in e-stop the
  // command must stay where it was, not jump to that pose (found by the VM tests: 0.15 rad in one step).
  BridgeConfig config = testing::test_bridge_config();
  config.arms[1].enabled = false;
  config.engage_on_start = true;
  BridgePipeline p(config);
  std::uint64_t t = 0;
  feed(p, Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  std::uint16_t seq = 0;
  for (int i = 0; i < 200; ++i) feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  ASSERT_EQ(p.stats().arms[0].state, BridgeState::kEngaged);
  advance(p, t += 30 * kMs);
  ASSERT_EQ(p.stats().arms[0].state, BridgeState::kStaleHold);
  take_commands(p);
  for (int i = 0; i < 20; ++i) {
    feed(p, Bus::kFollower, follower_frame(Arm::kLeft, 0.15), t += kMs);
    for (const auto& [arm, c] : take_commands(p)) EXPECT_NEAR(c.target_rad[0], 0.0, 1e-4) << "stale hold";
  }
  hal::CanFrame stop;
  ASSERT_EQ(link::encode(link::Estop{true, 1}, stop), link::LinkStatus::kOk);
  feed(p, Bus::kLeader, stop, t += kMs);
  for (int i = 0; i < 20; ++i) {
    feed(p, Bus::kFollower, follower_frame(Arm::kLeft, -0.2), t += kMs);
    for (const auto& [arm, c] : take_commands(p)) EXPECT_NEAR(c.target_rad[0], 0.0, 1e-4) << "e-stop";
  }
}

TEST(BridgePipeline, EstopLatchesEveryArmIsForwardedAndOnlyAResetClearsIt) {
  BridgeConfig config = testing::test_bridge_config();
  config.engage_on_start = true;
  BridgePipeline p(config);
  std::uint64_t t = 0;
  for (Arm arm : {Arm::kLeft, Arm::kRight}) feed(p, Bus::kFollower, follower_frame(arm, 0.0), t);
  std::uint16_t seq = 0;
  for (int i = 0; i < 20; ++i) {
    ++seq;
    t += kMs;
    for (Arm arm : {Arm::kLeft, Arm::kRight}) feed(p, Bus::kLeader, leader_frame(arm, seq, 0.0), t);
  }
  take_commands(p);
  hal::CanFrame stop;
  ASSERT_EQ(link::encode(link::Estop{true, 1}, stop), link::LinkStatus::kOk);
  feed(p, Bus::kLeader, stop, t += kMs);
  bool forwarded = false;
  for (const OutputFrame& o : g_sent)
    forwarded = forwarded || (o.bus == Bus::kFollower && o.frame.id == link::kEstopId);
  EXPECT_TRUE(forwarded);
  take_commands(p);
  feed(p, Bus::kLeader, control_frame(link::BridgeControlCommand::kEngage), t += kMs);
  for (int i = 0; i < 50; ++i) {
    ++seq;
    t += kMs;
    for (Arm arm : {Arm::kLeft, Arm::kRight}) feed(p, Bus::kLeader, leader_frame(arm, seq, 0.5), t);
  }
  for (const auto& [arm, c] : take_commands(p)) {
    EXPECT_EQ(c.state, link::FollowerCommandState::kEstop);
    EXPECT_NEAR(c.target_rad[0], 0.0, 1e-4);  // the leader moved; the follower did not
  }
  hal::CanFrame reset;
  ASSERT_EQ(link::encode(link::Estop{false, 2}, reset), link::LinkStatus::kOk);
  feed(p, Bus::kLeader, reset, t += kMs);
  EXPECT_EQ(p.stats().estop_resets, 1u);
  feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.5), t += kMs);
  EXPECT_EQ(p.stats().arms[0].state, BridgeState::kDisengaged);  // reset does not re-engage by itself
}

TEST(BridgePipeline, ABurstOfStatesMovesTheFollowerNoFasterThanItsLimitsInWallTime) {
  BridgeConfig config = testing::test_bridge_config();
  config.arms[1].enabled = false;
  config.engage_on_start = true;
  BridgePipeline p(config);
  std::uint64_t t = 0;
  feed(p, Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  std::uint16_t seq = 0;
  for (int i = 0; i < 100; ++i) feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 0.0), t += kMs);
  ASSERT_EQ(p.stats().arms[0].state, BridgeState::kEngaged);
  take_commands(p);
  // 50 states in the same nanosecond, the leader far away (a leader catching up after a stall): each is
  // relayed at once, but together they may move the follower by one period's worth only.
  t += 5 * kMs;
  for (int i = 0; i < 50; ++i) feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 1.0), t);
  auto cmds = take_commands(p);
  ASSERT_GE(cmds.size(), 50u);
  const double v_max = config.arms[0].safety.joints[0].max_velocity_rad_s;
  EXPECT_LE(cmds.back().second.target_rad[0], v_max * 0.001 + 1e-4);
  // Then 10 ms of states at 1 kHz: at most 10 periods more.
  for (int i = 0; i < 10; ++i) feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 1.0), t += kMs);
  cmds = take_commands(p);
  EXPECT_LE(cmds.back().second.target_rad[0], v_max * 0.011 + 1e-4);
  EXPECT_GT(cmds.back().second.target_rad[0], 0.0);
}

TEST(BridgePipeline, SameInputsGiveTheSameOutputsBitForBit) {
  auto run = [] {
    g_sent.clear();
    BridgeConfig config = testing::test_bridge_config();
    config.engage_on_start = true;
    BridgePipeline p(config);
    std::vector<std::uint8_t> bytes;
    std::uint64_t x = 12345, t = 0;
    auto next = [&x] {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      return x;
    };
    for (Arm arm : {Arm::kLeft, Arm::kRight}) feed(p, Bus::kFollower, follower_frame(arm, 0.1), t);
    for (int i = 0; i < 5000; ++i) {
      t += 200'000 + next() % 1'600'000;
      const Arm arm = next() % 2 ? Arm::kLeft : Arm::kRight;
      feed(p, Bus::kLeader, leader_frame(arm, static_cast<std::uint16_t>(i), std::sin(i * 0.01)), t);
      for (const OutputFrame& o : g_sent) {
        bytes.push_back(static_cast<std::uint8_t>(o.bus));
        bytes.insert(bytes.end(), o.frame.data.begin(), o.frame.data.begin() + o.frame.length_bytes);
      }
      g_sent.clear();
    }
    return bytes;
  };
  const auto a = run(), b = run();
  EXPECT_GT(a.size(), 100'000u);
  EXPECT_EQ(a, b);
}

TEST(BridgePipeline, AdversarialLeaderTrafficNeverDrivesACommandOutsideItsLimitsOrSlew) {
  BridgeConfig config = testing::test_bridge_config();
  config.engage_on_start = true;
  BridgePipeline p(config);
  std::uint64_t x = 777, t = 0;
  auto next = [&x] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
  for (Arm arm : {Arm::kLeft, Arm::kRight}) feed(p, Bus::kFollower, follower_frame(arm, 0.0), t);
  std::array<std::array<double, 9>, 2> last{};
  std::array<std::array<double, 9>, 2> last_v{};
  std::array<std::uint64_t, 2> last_t{};
  std::array<bool, 2> have{};
  const auto& limits = config.arms[0].safety.joints;
  for (int i = 0; i < 200'000; ++i) {
    t += next() % 2'000'000;
    const Arm arm = next() % 2 ? Arm::kLeft : Arm::kRight;
    hal::CanFrame f = leader_frame(arm, static_cast<std::uint16_t>(next()), (next() % 650) * 0.01 - 3.25);
    switch (next() % 6) {
      case 0:  // raw noise in the state frame
        for (std::size_t b = 0; b < 64; ++b) f.data[b] = static_cast<std::uint8_t>(next());
        break;
      case 1: {  // a valid state with a wild joint: jumps, beyond reach, NaN
        link::LeaderState s;
        s.app_state = link::LeaderAppState::kRunning;
        s.sequence = static_cast<std::uint16_t>(i);
        for (auto& q : s.position_rad) q = static_cast<float>((next() % 6000) * 0.001 - 3.0);
        if (next() % 4 == 0) s.position_rad[next() % 9] = std::nanf("");
        link::encode(arm, s, f);
        break;
      }
      case 2:  // a control frame now and then
        f = control_frame(next() % 2 ? link::BridgeControlCommand::kEngage
                                     : link::BridgeControlCommand::kDisengage);
        break;
      default:
        break;
    }
    feed(p, Bus::kLeader, f, t);
    for (const auto& [a, c] : take_commands(p)) {
      const auto k = static_cast<std::size_t>(a);
      for (std::size_t j = 0; j < 9; ++j) {
        ASSERT_GE(c.target_rad[j], limits[j].lower_rad - 1e-4);
        ASSERT_LE(c.target_rad[j], limits[j].upper_rad + 1e-4);
        if (have[k]) {
          // One step is at most one period of motion at the velocity limit, whatever the frame timing.
          const double dq = c.target_rad[j] - last[k][j];
          ASSERT_LE(std::fabs(dq), limits[j].max_velocity_rad_s * 0.001 + 2e-4) << "joint " << j;
          (void)last_v;
        }
        last[k][j] = c.target_rad[j];
      }
      have[k] = true;
      last_t[k] = t;
    }
  }
  // The traffic was noisy, not empty: the filter did move and did refuse.
  EXPECT_GT(p.stats().arms[0].commands_sent, 10'000u);
  EXPECT_GT(p.validator_counters(Arm::kLeft).refused + p.stats().arms[0].leader_decode_errors, 10'000u);
}

TEST(BridgePipeline, TimeSyncRequestsOncePerSecondAndEstimatesTheOffset) {
  BridgePipeline p(testing::test_bridge_config());
  std::uint64_t t = 10'000 * kMs;
  feed(p, Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);
  g_sent.clear();
  advance(p, t + 2500 * kMs);
  int requests = 0;
  link::TimeSyncRequest last{};
  for (const OutputFrame& o : g_sent) {
    link::TimeSyncRequest r;
    if (o.bus == Bus::kLeader && link::decode(Arm::kLeft, o.frame, r) == link::LinkStatus::kOk) {
      ++requests;
      last = r;
    }
  }
  EXPECT_EQ(requests, 3);  // at 0, 1 and 2 s
  // The leader's clock is 5 s ahead; the reply comes back 400 us after the request.
  hal::CanFrame reply;
  ASSERT_EQ(
      link::encode(Arm::kLeft, link::TimeSyncReply{last.host_time_us, last.host_time_us + 5'000'200}, reply),
      link::LinkStatus::kOk);
  p.on_frame(Bus::kLeader, reply, static_cast<std::uint64_t>(last.host_time_us + 400) * 1000);
  const auto& s = p.stats().arms[0];
  ASSERT_TRUE(s.clock_offset_known);
  EXPECT_EQ(s.time_sync_round_trip_us, 400);
  EXPECT_EQ(s.leader_minus_host_us, 5'000'000);
}

TEST(BridgePipeline, RefusesConfigurationsItCannotRun) {
  BridgeConfig c = testing::test_bridge_config();
  c.arms[0].enabled = c.arms[1].enabled = false;
  EXPECT_THROW(BridgePipeline{c}, BridgeConfigError);
  c = testing::test_bridge_config();
  c.arms[0].safety.joints[2].upper_rad = 3.5;  // not representable on the wire
  c.arms[0].mapping.joints[2].follower_upper_rad = 3.5;
  EXPECT_THROW(BridgePipeline{c}, BridgeConfigError);
  c = testing::test_bridge_config();
  c.arms[1].safety.joint_count = 8;  // gripper channel missing
  EXPECT_THROW(BridgePipeline{c}, BridgeConfigError);
  c = testing::test_bridge_config();
  c.arms[0].current_limit_A[4] = -1.0;
  EXPECT_THROW(BridgePipeline{c}, BridgeConfigError);
}

}  // namespace
}  // namespace airec::host::bridge
