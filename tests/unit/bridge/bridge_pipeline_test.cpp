#include "bridge/bridge_pipeline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "bridge_test_config.hpp"
#include "bridge_test_frames.hpp"

namespace airec::host::bridge {
namespace {

using link::Arm;
constexpr std::uint64_t kMs = 1'000'000;

using testing::control_frame;
using testing::follower_frame;
using testing::g_follower_sequence;
using testing::leader_frame;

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
  EXPECT_EQ(p.stats().arms[0].engage_refused_by.pose_unknown, 1u);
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
    if (i % 10 == 0) feed(p, Bus::kFollower, follower_frame(Arm::kLeft, last), t);  // a follower tracking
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
  feed(p, Bus::kFollower, follower_frame(Arm::kLeft, 0.0), t);  // the follower is alive throughout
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
  // A burst of 50 states 2 us apart, the leader far away (a leader catching up after a stall, as a kernel
  // stamps a queue drained at once): each is relayed at once, but together they may move the follower by one
  // period's worth plus the 98 us they span, and every one of them only by its own 2 us.
  t += 5 * kMs;
  const double v_max = config.arms[0].safety.joints[0].max_velocity_rad_s;
  double previous = p.last_command(Arm::kLeft).target_rad[0];
  for (int i = 0; i < 50; ++i) {
    feed(p, Bus::kLeader, leader_frame(Arm::kLeft, ++seq, 1.0), t);
    const double q = p.last_command(Arm::kLeft).target_rad[0];
    // The first moves for a period (5 ms since the last step, capped), the others for 2 us each.
    EXPECT_LE(q - previous, v_max * (i == 0 ? 0.001 : 2e-6) + 1e-12) << "frame " << i;
    previous = q;
    t += 2'000;
  }
  auto cmds = take_commands(p);
  ASSERT_GE(cmds.size(), 50u);
  EXPECT_LE(cmds.back().second.target_rad[0], v_max * (0.001 + 49 * 2e-6) + 1e-4);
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
    g_follower_sequence = {};
    for (Arm arm : {Arm::kLeft, Arm::kRight}) feed(p, Bus::kFollower, follower_frame(arm, 0.1), t);
    for (int i = 0; i < 5000; ++i) {
      t += 200'000 + next() % 1'600'000;
      if (i % 20 == 0)  // the follower reports (else it is silent after 250 ms and the arms disengage)
        for (Arm arm : {Arm::kLeft, Arm::kRight})
          feed(p, Bus::kFollower, follower_frame(arm, p.last_command(arm).target_rad[0]), t);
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

// Every command of an arm, unquantised (the pipeline's own double, before the wire's 1e-4 rad), with the
// time it was made, and the arm's state changes between commands: what the adversarial test checks.
struct MotionCheck {
  std::array<double, 9> previous{};
  // The command's velocity, as the filter has it: after a state change more than one start may explain a
  // command, so every velocity that does is kept (at most 3 + 3).
  std::array<std::vector<double>, 9> velocities{};
  std::uint64_t previous_t = 0;
  bool have = false;
  std::array<double, 9> latest_pose{};  // the follower's last reported pose (as decoded)
  std::array<double, 9> pose_before{};  // the pose the pipeline knew before the frame being handled
  BridgeState observed = BridgeState::kDisengaged;
  bool changed = false;                 // a state change since the last command
  std::array<double, 9> hold_pose{};    // the pose when the arm last became disengaged
  std::array<double, 9> engage_pose{};  // the pose when it last engaged
  std::uint64_t motion_commands = 0, disengaged_commands = 0, ramps_from_outside = 0;
};

// One command: a disengaged one is the follower's pose when the arm became disengaged, unclamped and
// frozen; a motion command stays within the position limits (or, outside them, never goes further out)
// and within the velocity and acceleration limits for the time it moved for (min(period, time since the
// last command): the filter's dt), starting from the previous command or, after a state change, from
// where the change left it (the frozen pose, or the follower's pose at an engage, at rest).
void check_command(MotionCheck& m, const link::FollowerCommand& c, std::uint64_t t,
                   const std::array<JointSafetyLimits, kMaxBridgeJoints>& limits, double period_s) {
  const bool disengaged = c.state == link::FollowerCommandState::kDisengaged;
  const double dt = m.have ? std::min(period_s, static_cast<double>(t - m.previous_t) * 1e-9) : period_s;
  for (std::size_t j = 0; j < 9; ++j) {
    const double q = c.target_rad[j];
    ASSERT_TRUE(std::isfinite(q));
    if (disengaged) {
      ASSERT_EQ(q, m.hold_pose[j]) << "disengaged command, channel " << j;
      continue;
    }
    const auto& l = limits[j];
    auto outside = [&l](double x) { return std::max({0.0, x - l.upper_rad, l.lower_rad - x}); };
    // The starts this command may have moved from: the previous command at its speed, or after a state
    // change the frozen pose or the engage pose, at rest.
    struct Start {
      double q, v;
    };
    std::vector<Start> starts;
    for (const double v : m.velocities[j]) starts.push_back({m.previous[j], v});
    if (m.velocities[j].empty()) starts.push_back({m.previous[j], 0.0});
    if (m.changed) {
      starts.push_back({m.hold_pose[j], 0.0});
      starts.push_back({m.engage_pose[j], 0.0});
    }
    std::vector<double> explained;
    for (const Start& from : starts) {
      if (outside(q) > outside(from.q) + 1e-12) continue;  // pushed further outside the limits
      if (dt == 0.0) {
        if (q == from.q) explained.push_back(from.v);
        continue;
      }
      const double v = (q - from.q) / dt;
      if (std::fabs(v) <= l.max_velocity_rad_s + 1e-9 &&
          std::fabs(v - from.v) <= l.max_acceleration_rad_s2 * dt + 1e-9) {
        explained.push_back(v);
        if (j == 0 && outside(from.q) > 0.0) ++m.ramps_from_outside;
      }
    }
    ASSERT_FALSE(explained.empty()) << "channel " << j << " state " << static_cast<int>(c.state) << ": "
                                    << m.previous[j] << " -> " << q << " in " << dt << " s"
                                    << (m.changed ? " after a state change" : "");
    std::sort(explained.begin(), explained.end());
    explained.erase(std::unique(explained.begin(), explained.end()), explained.end());
    m.velocities[j] = explained;
  }
  if (disengaged) {
    for (auto& v : m.velocities) v.assign(1, 0.0);
    ++m.disengaged_commands;
  } else {
    ++m.motion_commands;
  }
  for (std::size_t j = 0; j < 9; ++j) m.previous[j] = c.target_rad[j];
  m.previous_t = t;
  m.have = true;
  m.changed = false;
}

TEST(BridgePipeline, AdversarialLeaderTrafficNeverDrivesACommandOutsideItsLimitsOrSlew) {
  // Random leader traffic (noise, wild and NaN joints, out-of-order sequences, e-stops and resets, engage
  // and disengage, leader states flagged e-stop) and follower traffic (poses inside and outside the limits,
  // fault and torque-off reports, silences), at random times including bursts of close timestamps: every
  // command is checked for position, velocity and acceleration, and a disengaged one for being no motion.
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
  const auto& limits = config.arms[0].safety.joints;
  std::array<MotionCheck, 2> checks{};
  // Each follower command frame, matched with the pipeline's unquantised command of that arm.
  // A state change is seen when the arm's next command is taken, or after the frame that made it; a leader
  // frame or a hold step never changes the pose the pipeline knows, so the pose at the change is the one
  // before the frame being handled.
  auto observe = [&](Arm arm) {
    MotionCheck& m = checks[static_cast<std::size_t>(arm)];
    if (p.safety_state(arm) == m.observed) return;
    m.observed = p.safety_state(arm);
    m.changed = true;
    if (m.observed == BridgeState::kDisengaged) m.hold_pose = m.pose_before;
    if (m.observed == BridgeState::kEngaging) m.engage_pose = m.pose_before;
  };
  auto take = [&](const OutputFrame& o, std::uint64_t when) {
    if (o.bus != Bus::kFollower) return;
    for (Arm arm : {Arm::kLeft, Arm::kRight}) {
      link::FollowerCommand wire;
      if (link::decode(arm, o.frame, wire) != link::LinkStatus::kOk) continue;
      observe(arm);
      const link::FollowerCommand& c = p.last_command(arm);
      ASSERT_EQ(c.sequence, wire.sequence);  // one command per arm per step: this is the one sent
      check_command(checks[static_cast<std::size_t>(arm)], c, when, limits, config.period_s);
    }
  };
  auto send = [&](Bus bus, const hal::CanFrame& f) {
    p.advance_to(t, take);
    p.on_frame(bus, f, t);
    for (const OutputFrame& o : p.outputs()) take(o, t);
    p.clear_outputs();
    for (Arm arm : {Arm::kLeft, Arm::kRight}) observe(arm);
    for (MotionCheck& m : checks) m.pose_before = m.latest_pose;
  };
  auto follower_state = [&](Arm arm, double q, bool torque_on, bool fault) {
    const hal::CanFrame f = follower_frame(arm, q, torque_on, fault);
    link::FollowerState decoded;
    ASSERT_EQ(link::decode(arm, f, decoded), link::LinkStatus::kOk);
    for (std::size_t j = 0; j < 9; ++j)
      checks[static_cast<std::size_t>(arm)].latest_pose[j] = decoded.position_rad[j];
    send(Bus::kFollower, f);
  };
  for (Arm arm : {Arm::kLeft, Arm::kRight}) follower_state(arm, 0.0, true, false);
  for (MotionCheck& m : checks) m.hold_pose = m.latest_pose;  // the first hold is the first pose
  for (int i = 0; i < 200'000 && !::testing::Test::HasFatalFailure(); ++i) {
    // Mostly about a period apart; sometimes a burst (close but distinct stamps), sometimes a long gap.
    const int timing = static_cast<int>(next() % 20);
    t += timing == 0 ? 1 + next() % 5'000 : timing == 1 ? next() % 400'000'000 : next() % 2'000'000;
    const Arm arm = next() % 2 ? Arm::kLeft : Arm::kRight;
    const int kind = static_cast<int>(next() % 100);
    if (kind < 8) {  // the follower reports: mostly healthy, near the command; sometimes outside the limits
      const double q = kind == 0 ? (next() % 2 ? 2.9 : -3.1) : (next() % 500) * 0.01 - 2.5;
      follower_state(arm, q, kind != 1, kind == 2);
      continue;
    }
    hal::CanFrame f = leader_frame(arm, static_cast<std::uint16_t>(next()), (next() % 650) * 0.01 - 3.25);
    if (kind < 20) {  // raw noise in the state frame
      for (std::size_t b = 0; b < 64; ++b) f.data[b] = static_cast<std::uint8_t>(next());
    } else if (kind < 45) {  // a valid state with a wild joint: jumps, beyond reach, NaN, e-stop flag
      link::LeaderState st;
      st.app_state = link::LeaderAppState::kRunning;
      st.sequence = static_cast<std::uint16_t>(i);
      for (auto& q : st.position_rad) q = static_cast<float>((next() % 6000) * 0.001 - 3.0);
      if (next() % 4 == 0) st.position_rad[next() % 9] = std::nanf("");
      if (next() % 50 == 0) st.fault_flags = link::kFaultEstopLatched;
      link::encode(arm, st, f);
    } else if (kind < 50) {  // engage or disengage
      f = control_frame(next() % 2 ? link::BridgeControlCommand::kEngage
                                   : link::BridgeControlCommand::kDisengage);
    } else if (kind == 50 && next() % 4 == 0) {  // an e-stop latch or its reset
      ASSERT_EQ(link::encode(link::Estop{next() % 2 == 0, 1}, f), link::LinkStatus::kOk);
    }
    send(Bus::kLeader, f);
  }
  // The traffic was noisy, not empty: the filter did move, did hold, did refuse, did ramp in from outside.
  for (const MotionCheck& m : checks) {
    EXPECT_GT(m.motion_commands, 10'000u);
    EXPECT_GT(m.disengaged_commands, 1'000u);
    EXPECT_GT(m.ramps_from_outside, 0u);
  }
  EXPECT_GT(p.stats().estops, 10u);
  EXPECT_GT(p.stats().arms[0].disengaged_by.fault + p.stats().arms[0].disengaged_by.torque_off, 10u);
  EXPECT_GT(p.stats().arms[0].disengaged_by.silent, 0u);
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

// The constructor applies the same validate() as the parser: for each rule, the pipeline refuses a hand-built
// config at the same key as validate(), and accepts the rule's bounds.
TEST(BridgePipeline, AppliesTheConfigsValidateRules) {
  const auto key_refused = [](const BridgeConfig& c) {
    try {
      BridgePipeline p{c};
    } catch (const BridgeConfigError& e) {
      return e.key();
    }
    return std::string("accepted");
  };
  const auto validate_key = [](const BridgeConfig& c) {
    try {
      validate(c);
    } catch (const BridgeConfigError& e) {
      return e.key();
    }
    return std::string("accepted");
  };
  std::vector<BridgeConfig> refused;
  BridgeConfig c = testing::test_bridge_config();
  c.period_s = 0.2;
  refused.push_back(c);
  c = testing::test_bridge_config();
  c.arms[1].safety.joints[0].lower_rad = -link::kFollowerMaxPosition_rad - link::kFollowerPositionPerLsb_rad;
  refused.push_back(c);
  c = testing::test_bridge_config();
  c.arms[0].current_limit_A[2] = link::kFollowerMaxCurrent_A + link::kFollowerCurrentPerLsb_A;
  refused.push_back(c);
  c = testing::test_bridge_config();
  c.arms[0].safety.engage_speed_rad_s = 2.0 * c.arms[0].safety.joints[3].max_velocity_rad_s;
  refused.push_back(c);
  const std::string keys[] = {"period_s", "arm.right.joint[0]", "arm.left.joint[2].current_limit_A",
                              "arm.left.safety.engage_speed_rad_s"};
  for (std::size_t i = 0; i < refused.size(); ++i) {
    EXPECT_EQ(validate_key(refused[i]), keys[i]) << i;
    EXPECT_EQ(key_refused(refused[i]), keys[i]) << i;
  }
  c = testing::test_bridge_config();
  c.arms[0].current_limit_A[2] = link::kFollowerMaxCurrent_A;
  EXPECT_EQ(key_refused(c), "accepted");
}

}  // namespace
}  // namespace airec::host::bridge
