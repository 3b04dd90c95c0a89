// The real-time loop's time base through the real loop on real time (issue 9, items 3 and 5): a simulated
// leader at 1 kHz through an in-memory CAN link, the simulated follower, the real BridgeLoop thread.
//  - Stalls of the loop thread (its leader receive blocks, 15 ms and later 200 ms, while frames queue): the
//    commands sent after them move no faster per unit of send time than the velocity limit allows, the stalls
//    are counted, the bridge's own absence is not taken for the leader's silence (no staleness hold after
//    it: the leader's queued states were there all along), and the recording still replays identically (the
//    time-jump record).
//  - Wall-clock steps (-60 s, then +120 s) mid-session, with the channel's receive stamps on that stepping
//    wall clock too: no burst, the command keeps moving, staleness trips on time after the leader stops, the
//    log's times stay monotonic.
// Send times are measured where the commands leave (a decorator on the follower channel), on the monotonic
// clock, independently of what the loop believes.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <thread>
#include <vector>

#include "bridge/bridge_loop.hpp"
#include "bridge/bridge_replay.hpp"
#include "bridge/sim_follower.hpp"
#include "bridge_test_config.hpp"
#include "can_bus_pair.hpp"

namespace airec::host::bridge {
namespace {

using link::Arm;

struct SentCommand {
  std::uint64_t sent_ns = 0;  // monotonic
  link::FollowerCommandState state = link::FollowerCommandState::kDisengaged;
  double target0_rad = 0.0;
};

// Forwards to a follower and notes, for the left arm's FollowerCommands, when each was sent and what its
// frame said (decoded here: the test reads the wire, as a CAN follower would).
class SendTimingChannel final : public FollowerSink {
 public:
  explicit SendTimingChannel(FollowerSink& inner) : inner_(inner) { sent.reserve(100'000); }
  const std::string& name() const override { return inner_.name(); }
  bool send(const FollowerOutput& output, const hal::CanFrame& frame) override {
    link::FollowerCommand c;
    if (link::decode(Arm::kLeft, frame, c) == link::LinkStatus::kOk)
      sent.push_back(SentCommand{monotonic_now_ns(), c.state, c.target_rad[0]});
    return inner_.send(output, frame);
  }
  bool receive(ReceivedCanFrame& out) override { return inner_.receive(out); }
  int readable_fd() const override { return inner_.readable_fd(); }
  CanBusState bus_state() const override { return inner_.bus_state(); }
  CanChannelCounters counters() const override { return inner_.counters(); }
  std::vector<SentCommand> sent;  // read after the loop thread has stopped

 private:
  FollowerSink& inner_;
};

// The leader bus as the loop sees it, with a receive() that blocks once for stall_next_ms when asked: the
// loop thread is held while the leaders' frames queue, as a preempted or page-faulting thread would be.
class StallingChannel {
 public:
  explicit StallingChannel(AnyCanPort inner) : inner_(inner) {}
  const std::string& name() const { return inner_.name(); }
  bool send(const hal::CanFrame& frame) { return inner_.send(frame); }
  bool receive(ReceivedCanFrame& out) {
    if (const int ms = stall_next_ms.exchange(0); ms > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    return inner_.receive(out);
  }
  int readable_fd() const { return inner_.readable_fd(); }
  CanBusState bus_state() const { return inner_.bus_state(); }
  CanChannelCounters counters() const { return inner_.counters(); }
  std::atomic<int> stall_next_ms{0};

 private:
  AnyCanPort inner_;
};

SimFollowerConfig follower_at(double pose_rad) {
  SimFollowerConfig sim;
  sim.arm_enabled = {true, true};
  sim.channel_count = {9, 9};
  for (auto& pose : sim.start_pose_rad) {
    pose.fill(pose_rad);
    pose[8] = 0.4;
  }
  return sim;
}

// Both leaders at 1 kHz for `ticks` ticks, joint 0 at position(tick), answering time sync against the loop's
// clock; on_tick(tick) runs before each tick's frames. Returns the monotonic time of the last state sent.
std::uint64_t play_leaders(BridgeLoop& loop, AnyCanPort leaders, int ticks,
                           const std::function<double(int)>& position,
                           const std::function<void(int)>& on_tick) {
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t last_sent_ns = 0;
  for (int tick = 0; tick < ticks; ++tick) {
    std::this_thread::sleep_until(start + std::chrono::microseconds(1000 * tick));
    on_tick(tick);
    const auto host_us = static_cast<std::uint32_t>(loop.now_ns() / 1000);
    for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
      link::LeaderState s;
      s.sequence = static_cast<std::uint16_t>(tick + 1);
      s.leader_time_us = host_us;
      s.app_state = link::LeaderAppState::kRunning;
      s.position_rad.fill(0.2f);
      s.position_rad[0] = static_cast<float>(position(tick));
      s.position_rad[8] = 0.5f;
      hal::CanFrame f;
      EXPECT_EQ(link::encode(arm, s, f), link::LinkStatus::kOk);
      EXPECT_TRUE(leaders.send(f));
    }
    last_sent_ns = monotonic_now_ns();
    ReceivedCanFrame rx;
    while (leaders.receive(rx))
      for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
        link::TimeSyncRequest req;
        hal::CanFrame reply;
        if (link::decode(arm, rx.frame, req) == link::LinkStatus::kOk &&
            link::encode(arm, link::TimeSyncReply{req.host_time_us, host_us}, reply) == link::LinkStatus::kOk)
          leaders.send(reply);
      }
  }
  return last_sent_ns;
}

TEST(BridgeLoopTiming, AfterAStallTheCommandMovesWithinTheVelocityLimitPerSendTimeAndTheStallIsCounted) {
  BridgeConfig config = testing::test_bridge_config();
  config.follower = FollowerKind::kSim;
  config.engage_on_start = true;
  BridgePipeline pipeline(config);
  testing::CanBusPair leader_link("can0", "leader-sim");
  StallingChannel leader(leader_link.a());
  SimFollowerSink sim_follower(follower_at(0.15), monotonic_now_ns);
  SendTimingChannel follower(sim_follower);
  MemoryRecorder recorder(200'000);
  FollowerSink* followers[] = {&follower};
  BridgeLoop loop(pipeline, leader, followers, &recorder, config.period_s);
  std::atomic<bool> stop{false};
  std::thread bridge([&] { loop.run(stop); });

  // 0.2 rad for 0.3 s (the bumpless engage from 0.15 ends), then joint 0 ramps at 1.5 rad/s, below the
  // 2 rad/s limit so the follower tracks it, to 1.25 rad at 1.0 s. At 0.5 s the loop stalls for 8 ms (under
  // the 20 ms stale timeout: the command chases the newest state at no more than 2 rad/s of send time); at
  // 0.8 s for 200 ms (longer than the stale timeout, but the leader was not silent: the time jump moves the
  // staleness clock on by the bridge's absence, and the command chases the newest state within the limits).
  constexpr int kRampFrom = 300, kRampTo = 1000, kShortStallAt = 500, kLongStallAt = 800, kTicks = 2400;
  auto position = [](int tick) {
    return 0.2 + 1.5e-3 * std::clamp(tick - kRampFrom, 0, kRampTo - kRampFrom);
  };
  std::uint64_t stall_requested_ns = 0;
  const std::uint64_t leader_stopped_ns =
      play_leaders(loop, leader_link.b(), kTicks, position, [&](int tick) {
        if (tick == kShortStallAt) leader.stall_next_ms = 8;
        if (tick == kLongStallAt) {
          stall_requested_ns = monotonic_now_ns();
          leader.stall_next_ms = 200;
        }
      });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  LoopReport report;
  ASSERT_TRUE(loop.take_report(report, 1000));
  stop = true;
  bridge.join();

  EXPECT_GE(report.stalls, 2u);
  EXPECT_GE(report.longest_stall_ns, 150'000'000u);  // the 200 ms stall (less what the wake had planned)
  // ~200 states per arm queued in the long stall, every one still stepped (commanded): none lost, and the
  // send-time bound below holds because they were all taken at one time.
  EXPECT_EQ(report.validator[0].missed_frames, 0u);
  EXPECT_GE(report.pipeline.arms[0].commands_sent, static_cast<std::uint64_t>(kTicks) - 100u);
  EXPECT_GE(report.pipeline.time_jumps, 1u);  // the missed hold deadlines were not walked
  const std::string text = format_report(report, {true, true}, "can0", {"simfollower", ""});
  EXPECT_NE(text.find("stalls"), std::string::npos) << text;

  // Every pair of commands: |motion| <= v_max x (send interval + one period + slack). The slack (3 ms) covers
  // a preemption between the loop reading its clock and the send, which shortens the measured interval on a
  // loaded machine without real-time priority. Stepping the queued states at their receive stamps (the
  // defect) sent v_max x the stall (0.03 rad, 0.4 rad) within a millisecond.
  const double v_max = config.arms[0].safety.joints[0].max_velocity_rad_s;
  constexpr double kSlack_s = 0.003;
  const auto& sent = follower.sent;
  ASSERT_GT(sent.size(), 800u);
  std::size_t after_stall = 0;
  double worst_excess_rad = -1.0;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    if (sent[i].sent_ns > stall_requested_ns) ++after_stall;
    for (std::size_t j = i + 1; j < sent.size() && sent[j].sent_ns < sent[i].sent_ns + 50'000'000; ++j) {
      const double dt_s = static_cast<double>(sent[j].sent_ns - sent[i].sent_ns) * 1e-9;
      const double allowed = v_max * (dt_s + config.period_s + kSlack_s);
      worst_excess_rad =
          std::max(worst_excess_rad, std::fabs(sent[j].target0_rad - sent[i].target0_rad) - allowed);
    }
  }
  EXPECT_LE(worst_excess_rad, 0.0);
  EXPECT_GT(after_stall, 1000u);
  // After the long stall the command went on toward the leader (it moved, not froze), through the ramp:
  // 0.3 rad/s for 1.4 s would be 0.42 rad; at least 0.15 of it even if this machine's load starved the
  // process past the stale timeout again (each such hold restarts the ramp).
  const SentCommand* at_stall = nullptr;
  const SentCommand* last = nullptr;
  for (const SentCommand& c : sent) {
    if (c.sent_ns <= stall_requested_ns) at_stall = &c;
    if (c.sent_ns <= leader_stopped_ns) last = &c;
  }
  ASSERT_TRUE(at_stall != nullptr && last != nullptr);
  EXPECT_GT(last->target0_rad - at_stall->target0_rad, 0.15);
  // The first command after the long stall is no staleness hold: the bridge was away, not the leader (before
  // the time jump moved the staleness clock on, the 200 ms gap made every stall longer than 20 ms a hold and
  // a ramp back, and under QEMU's emulation, where such stalls are common, the bridge never stayed engaged).
  const SentCommand* after = nullptr;
  for (const SentCommand& c : sent)
    if (c.sent_ns > stall_requested_ns + 200'000'000) {
      after = &c;
      break;
    }
  ASSERT_TRUE(after != nullptr);
  EXPECT_NE(after->state, link::FollowerCommandState::kStaleHold);
  EXPECT_LE(last->target0_rad, 1.25 + 1e-3);  // never beyond the leader

  const auto recorded = recorded_outputs(recorder.frames);
  const auto replayed = replay(config, recorder.frames);
  EXPECT_EQ(compare_outputs(recorded, replayed), "");
}

// The wall clock as this test's loop and channel see it: the real one, stepped by g_wall_step_ns.
std::atomic<std::int64_t> g_wall_step_ns{0};
std::uint64_t stepped_wall_ns() {
  return static_cast<std::uint64_t>(static_cast<std::int64_t>(wall_now_ns()) + g_wall_step_ns.load());
}

TEST(BridgeLoopTiming, WallClockStepsBothWaysChangeNothing) {
  BridgeConfig config = testing::test_bridge_config();
  config.follower = FollowerKind::kSim;
  config.engage_on_start = true;
  BridgePipeline pipeline(config);
  g_wall_step_ns = 0;
  // The leader channel stamps with the stepping wall clock: the stamps of a SocketCAN channel whose kernel
  // stamp conversion was fooled. The loop must not take its control time from them.
  testing::CanBusPair leader_link("can0", "leader-sim", stepped_wall_ns);
  SimFollowerSink sim_follower(follower_at(0.15), monotonic_now_ns);
  SendTimingChannel follower(sim_follower);
  MemoryRecorder recorder(200'000);
  FollowerSink* followers[] = {&follower};
  LoopClocks clocks;
  clocks.wall_ns = stepped_wall_ns;
  const std::uint64_t wall_at_start_ns = wall_now_ns();
  BridgeLoop loop(pipeline, leader_link.a(), followers, &recorder, config.period_s, false, clocks);
  std::atomic<bool> stop{false};
  std::thread bridge([&] { loop.run(stop); });

  // Joint 0 ramps at 0.25 rad/s from 0.3 s (below the engage ramp's 0.3 rad/s, so even after a staleness
  // hold caused by this machine's load the command keeps up); the wall clock steps back 60 s at 0.6 s and
  // forward 120 s at 1.0 s; the leader goes silent at 1.4 s.
  constexpr int kRampFrom = 300, kStepBackAt = 600, kStepForwardAt = 1000, kTicks = 1400;
  auto position = [](int tick) { return 0.2 + 0.25e-3 * std::max(0, tick - kRampFrom); };
  std::uint64_t step_back_ns = 0, step_forward_ns = 0;
  const std::uint64_t start_ns = monotonic_now_ns();
  const std::uint64_t leader_stopped_ns =
      play_leaders(loop, leader_link.b(), kTicks, position, [&](int tick) {
        if (tick == kStepBackAt) {
          g_wall_step_ns = -60'000'000'000;
          step_back_ns = monotonic_now_ns();
        }
        if (tick == kStepForwardAt) {
          g_wall_step_ns = 60'000'000'000;
          step_forward_ns = monotonic_now_ns();
        }
      });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  LoopReport report;
  ASSERT_TRUE(loop.take_report(report, 1000));
  stop = true;
  bridge.join();
  const std::uint64_t end_ns = monotonic_now_ns();

  const auto& sent = follower.sent;
  ASSERT_GT(sent.size(), 1000u);
  // No burst: at most one command per leader state (1 kHz) plus a hold step per 1.5 ms without one, so fewer
  // than 1.7 per ms of the run, +50 for start-up. The defect sent ~40,000 hold steps at the +60 s step.
  const double run_ms = static_cast<double>(end_ns - start_ns) * 1e-6;
  EXPECT_LT(static_cast<double>(sent.size()), 1.7 * run_ms + 50) << run_ms;

  // The command keeps moving after each step: in the 150 ms after it the leader moves 0.0375 rad, and the
  // command follows it by at least half that (the defect froze it at the step back). No staleness hold
  // either, unless the machine's load starved the process for 20 ms (then the wire says so, and it recovers).
  auto target_at = [&](std::uint64_t t_ns) {
    double value = NAN;
    for (const SentCommand& c : sent)
      if (c.sent_ns <= t_ns) value = c.target0_rad;
    return value;
  };
  for (const std::uint64_t step_ns : {step_back_ns, step_forward_ns}) {
    EXPECT_GT(target_at(step_ns + 150'000'000) - target_at(step_ns), 0.018);
  }

  // Staleness trips within 20 ms of the leader's last state, + 15 ms: the loop runs without real-time
  // priority on a machine loaded by parallel builds, and its hold-step wakes can come several ms late.
  std::uint64_t stale_ns = 0;
  for (const SentCommand& c : sent)
    if (c.sent_ns > leader_stopped_ns && c.state == link::FollowerCommandState::kStaleHold) {
      stale_ns = c.sent_ns;
      break;
    }
  ASSERT_NE(stale_ns, 0u) << "staleness never tripped";
  EXPECT_LT(stale_ns - leader_stopped_ns, 35'000'000u);
  EXPECT_GE(report.safety[0].stale_events, 1u);

  // The log: times never go back, and they look like the wall time of the session (within its length of the
  // real wall clock at its start, whatever the steps).
  ASSERT_FALSE(recorder.frames.empty());
  for (std::size_t i = 1; i < recorder.frames.size(); ++i)
    ASSERT_GE(recorder.frames[i].time_ns, recorder.frames[i - 1].time_ns) << i;
  EXPECT_LT(std::llabs(static_cast<long long>(recorder.frames.front().time_ns - wall_at_start_ns)),
            5'000'000'000ll);
  const auto recorded = recorded_outputs(recorder.frames);
  const auto replayed = replay(config, recorder.frames);
  EXPECT_EQ(compare_outputs(recorded, replayed), "");
}

}  // namespace
}  // namespace airec::host::bridge
