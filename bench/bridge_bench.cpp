// The bridge's CPU cost per frame (Google Benchmark): one leader state through decode, validate, map,
// safety and encode, for one arm engaged; and one hold step (no frame this tick).
//
// Then the in-process relay, threads and wall clock: a leader thread sends both arms' states at 1 kHz into
// an in-memory CAN link (the frame stamped at send, as the kernel stamps a received frame), the bridge loop
// runs on its own thread (SCHED_FIFO when permitted, else a warning), the simulated follower takes the
// commands. Latency is the loop's own rx -> tx figure (the frame's stamp to the follower frame's send),
// p50/p99 over every command; target p99 <= 20 us. Throughput: leader states pushed as fast as the link
// takes them, the rate the pipeline consumed them, and whether any was lost.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "bridge/bridge_loop.hpp"
#include "bridge/bridge_pipeline.hpp"
#include "bridge/sim_follower.hpp"
#include "bridge_test_config.hpp"
#include "can_bus_pair.hpp"
#include "summary_reporter.hpp"

namespace {

using namespace airec;
using namespace airec::host::bridge;

hal::CanFrame state_frame(std::uint16_t seq, float q) {
  link::LeaderState s;
  s.sequence = seq;
  s.leader_time_us = seq * 1000u;
  s.app_state = link::LeaderAppState::kRunning;
  s.position_rad.fill(q);
  s.position_rad[8] = 0.5f;
  hal::CanFrame f;
  link::encode(link::Arm::kLeft, s, f);
  return f;
}

BridgePipeline engaged_pipeline(std::uint64_t& t) {
  BridgeConfig config = testing::test_bridge_config();
  config.arms[1].enabled = false;
  config.engage_on_start = true;
  BridgePipeline p(config);
  link::FollowerState pose;
  pose.channel_count = 9;
  pose.position_rad.fill(0.1);
  pose.position_rad[8] = 0.4;
  hal::CanFrame f;
  link::encode(link::Arm::kLeft, pose, f);
  p.on_frame(Bus::kFollower, f, t);
  for (std::uint16_t i = 1; i < 2000; ++i) {
    p.on_frame(Bus::kLeader, state_frame(i, 0.1f), t += 1'000'000);
    p.clear_outputs();
  }
  return p;
}

void BM_BridgeLeaderStateToFollowerCommand(benchmark::State& state) {
  std::uint64_t t = 1'000'000'000;
  BridgePipeline p = engaged_pipeline(t);
  std::uint16_t seq = 2000;
  hal::CanFrame frames[2] = {state_frame(0, 0.1f), state_frame(0, 0.1001f)};
  for (auto _ : state) {
    hal::CanFrame& f = frames[seq & 1];
    f.data[2] = static_cast<std::uint8_t>(seq);
    f.data[3] = static_cast<std::uint8_t>(seq >> 8);
    ++seq;
    p.on_frame(Bus::kLeader, f, t += 1'000'000);
    benchmark::DoNotOptimize(p.outputs().data());
    p.clear_outputs();
  }
  if (p.stats().arms[0].commands_sent < static_cast<std::uint64_t>(state.iterations()))
    state.SkipWithError("frames were not all relayed");
}
BENCHMARK(BM_BridgeLeaderStateToFollowerCommand);

void BM_BridgeHoldStep(benchmark::State& state) {
  std::uint64_t t = 1'000'000'000;
  BridgePipeline p = engaged_pipeline(t);
  for (auto _ : state) {
    t += 1'500'000;
    p.on_time(t);
    benchmark::DoNotOptimize(p.outputs().data());
    p.clear_outputs();
  }
}
BENCHMARK(BM_BridgeHoldStep);

struct RelayResult {
  LoopReport report;
  std::uint64_t sent = 0;
  double seconds = 0;
  bool realtime = false;
};

// paced: one state per arm per millisecond for `seconds`; else as fast as the link accepts.
RelayResult run_relay(double seconds, bool paced, bool busy_poll) {
  BridgeConfig config = testing::test_bridge_config();
  config.follower = FollowerKind::kSim;
  config.engage_on_start = true;
  BridgePipeline pipeline(config);
  testing::CanBusPair link("can0", "leader");
  SimFollowerConfig sim;
  sim.arm_enabled = {true, true};
  sim.channel_count = {9, 9};
  for (auto& pose : sim.start_pose_rad) {
    pose.fill(0.1);
    pose[8] = 0.4;
  }
  SimFollowerSink follower(sim, monotonic_now_ns);
  FollowerSink* followers[] = {&follower};
  BridgeLoop loop(pipeline, link.a(), followers, nullptr, config.period_s, busy_poll);
  std::atomic<bool> stop{false};
  RelayResult result;
  std::atomic<bool> rt_ok{false};
  std::thread bridge([&] {
    rt_ok = make_thread_realtime(80, -1, true).empty();
    loop.run(stop);
  });
  hal::CanFrame frames[2];
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration<double>(seconds);
  std::uint16_t seq = 0;
  for (int tick = 0; std::chrono::steady_clock::now() < end; ++tick) {
    if (paced) std::this_thread::sleep_until(start + std::chrono::microseconds(1000 * tick));
    ++seq;
    for (const link::Arm arm : {link::Arm::kLeft, link::Arm::kRight}) {
      link::LeaderState s;
      s.sequence = seq;
      s.leader_time_us = seq * 1000u;
      s.app_state = link::LeaderAppState::kRunning;
      s.position_rad.fill(0.1f);
      s.position_rad[8] = 0.5f;
      link::encode(arm, s, frames[static_cast<int>(arm)]);
      // full: wait, lose none
      testing::CanBusPair::send_without_loss(link.b(), link.a(), frames[static_cast<int>(arm)]);
      ++result.sent;
    }
  }
  // Let the loop drain what is queued.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  loop.take_report(result.report, 1000);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() - 0.05;
  stop = true;
  bridge.join();
  result.realtime = rt_ok;
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  airec::bench::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  std::printf("\nsummary (this machine, figures from this run)\n");
  for (const auto& [name, t] : reporter.ns_per_iteration)
    std::printf("  %-44s %8.1f ns per frame (CPU cost inside the pipeline)\n", name.c_str(), t);

  // The latency target is judged on the busy-poll configuration (realtime.busy_poll, a core for the
  // bridge); the sleeping one is printed next to it because it is the default.
  bool met = false;
  for (const bool busy : {false, true}) {
    const RelayResult paced = run_relay(3.0, true, busy);
    double p50 = 0, p99 = 0, max = 0;
    std::uint64_t n = 0;
    for (const auto& arm : paced.report.arms) {
      p50 = std::max(p50, arm.bridge_latency.percentile_us(0.5));
      p99 = std::max(p99, arm.bridge_latency.percentile_us(0.99));
      max = std::max(max, arm.bridge_latency.max_us());
      n += arm.bridge_latency.count();
    }
    if (busy) met = p99 <= 20.0;
    std::printf(
        "  relay in-process, 2 arms x 1 kHz for 3 s, %s (%s): %llu commands, rx->tx p50 %.0f us, p99 %.0f "
        "us, "
        "max %.0f us%s\n",
        busy ? "busy_poll" : "sleeping on epoll",
        paced.realtime ? "SCHED_FIFO 80, mlockall" : "ordinary scheduling: not permitted here",
        static_cast<unsigned long long>(n), p50, p99, max,
        busy ? (met ? "   target p99 <= 20 us   met" : "   target p99 <= 20 us   MISSED") : "");
  }

  const RelayResult burst = run_relay(1.0, false, false);
  std::uint64_t consumed =
      burst.report.pipeline.arms[0].leader_frames + burst.report.pipeline.arms[1].leader_frames;
  const bool lossless = consumed == burst.sent && burst.report.leader_bus.rx_dropped == 0;
  std::printf(
      "  relay throughput, states pushed as fast as the link takes them: %llu sent, %llu consumed in %.2f s "
      "= %.0f frames/s, %s\n",
      static_cast<unsigned long long>(burst.sent), static_cast<unsigned long long>(consumed), burst.seconds,
      static_cast<double>(consumed) / burst.seconds, lossless ? "none lost" : "FRAMES LOST");
  benchmark::Shutdown();
  return met && lossless ? 0 : 1;
}
