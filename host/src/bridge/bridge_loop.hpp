// The bridge's real-time loop: sleeps until a frame arrives or the pipeline's next deadline, takes every
// waiting frame from the leader channel and the follower sinks in receive-timestamp order, runs the
// pipeline, sends what it produced (leader-bus frames to the leader channel, follower outputs, typed and
// encoded, to every follower sink), and records inputs and outputs for the log. It runs on one thread
// (run()); other threads talk to it only through atomics (local e-stop/engage requests, stop) and a snapshot
// of its statistics taken under a lock it only ever try-locks. Nothing here allocates once run() has started.
//
// Time (docs/bridge.md, "Time"): the loop's clock is the session clock, CLOCK_MONOTONIC shifted by one
// constant, wall - monotonic, read when the loop is made. It never steps, and its readings look like wall
// time, so the log is a valid candump log with the session's real times. Every input is given to the
// pipeline at its receive stamp bounded to [wake - period, wake]: the steps are as evenly spaced as the
// leader sent them, and frames that queued during a stall of this thread are all taken at one time (a period
// before the wake), so the safety filter's velocity limit holds per unit of send time: the queued states
// move the command once, toward the newest. The pipeline jumps over deadlines missed by more than a period
// in one step (advance_to), and the bridge's own absence is not taken for the leader's silence.
//
// Logging is deterministic on purpose: an input is recorded with the pipeline time it was given, an output
// with the pipeline time that produced it (the input's time or the deadline), not with the send time. A
// replay of the log through the same pipeline therefore reproduces the output lines exactly.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "bridge/any_can_port.hpp"
#include "bridge/bridge_pipeline.hpp"
#include "bridge/can_channel.hpp"
#include "bridge/follower_sink.hpp"

namespace airec::host::bridge {

// Where the loop's frames go for the log (the candump writer). Must not block or allocate.
class FrameRecorder {
 public:
  virtual ~FrameRecorder() = default;
  // interface: 0 the leader bus, 1 the follower bus, 2 the raw-target records (docs/bridge-logs.md).
  virtual void record(std::uint64_t time_ns, int interface, const hal::CanFrame& frame) = 0;
};

// What the loop shows, once per wake, after the pipeline has stepped to the wake's time: the recorder's
// sampler (bridge/episode_sampler.hpp) reads the latest states and commands there. Called on the loop thread
// with the loop's clock (the session clock at log resolution, never decreasing): must not block or allocate.
class StepObserver {
 public:
  virtual void on_step(std::uint64_t session_ns, const BridgePipeline& pipeline) = 0;

 protected:
  ~StepObserver() = default;  // not deleted through this interface
};

inline constexpr int kLogLeader = 0;
inline constexpr int kLogFollower = 1;
inline constexpr int kLogRaw = 2;

// Latency in whole microseconds, 0..kMaxMicros (beyond: counted in the last bucket). Fixed size: no
// allocation.
class LatencyHistogram {
 public:
  static constexpr int kMaxMicros = 2000;
  void add_ns(std::int64_t latency_ns);
  std::uint64_t count() const { return count_; }
  // The smallest latency (us) at or below which fraction p of the samples lie; 0 if empty.
  double percentile_us(double p) const;
  double max_us() const { return static_cast<double>(max_ns_) * 1e-3; }
  void clear();

 private:
  std::array<std::uint32_t, kMaxMicros + 1> buckets_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

// Mean and spread of the interval between commands to one arm (Welford).
struct IntervalStats {
  std::uint64_t n = 0;
  double mean_us = 0.0;
  double m2 = 0.0;
  void add(double interval_us);
  double stddev_us() const;
};

struct ArmLoopStats {
  LatencyHistogram bridge_latency;      // leader frame received -> follower command sent (this host's clock)
  LatencyHistogram end_to_end_latency;  // leader timestamp -> follower command sent (needs the time sync)
  IntervalStats command_interval;
  std::uint64_t last_command_ns = 0;
};

struct LoopReport {
  double window_s = 0.0;
  PipelineStats pipeline{};
  std::array<SafetyCounters, 2> safety{};
  std::array<LeaderValidatorCounters, 2> validator{};
  std::array<ArmLoopStats, 2> arms{};
  CanBusState leader_bus_state = CanBusState::kStopped;
  CanChannelCounters leader_bus{};
  std::array<CanBusState, 2> follower_bus_state{};
  std::array<CanChannelCounters, 2> follower_bus{};
  int follower_channels = 0;
  std::uint64_t late_wakeups = 0;  // woke more than one period after a deadline (the thread was starved)
  std::uint64_t send_failures = 0;
  std::uint64_t stalls = 0;            // wakes more than kStallPeriods periods later than planned
  std::uint64_t longest_stall_ns = 0;  // the worst of them (since start)
};

// The loop's clock sources, injectable so that a test can step the wall clock under a live loop.
struct LoopClocks {
  std::uint64_t (*monotonic_ns)() = monotonic_now_ns;
  std::uint64_t (*wall_ns)() = wall_now_ns;  // read once, for the session clock's offset
};

class BridgeLoop {
 public:
  // follower: one sink (a CAN bus, the simulated follower) or one per arm (Dynamixel buses).
  // busy_poll: look at the channels continuously instead of sleeping (RealtimeConfig::busy_poll).
  BridgeLoop(BridgePipeline& pipeline, AnyCanPort leader, std::span<FollowerSink* const> follower,
             FrameRecorder* recorder, double period_s, bool busy_poll = false, LoopClocks clocks = {});

  // The session clock (ns): what the pipeline is fed and the log shows. The leader's time sync is answered
  // against it (a simulated leader in a test reads it here).
  std::uint64_t now_ns() const { return clocks_.monotonic_ns() + session_offset_ns_; }
  // A wake this many periods later than the loop asked for is a stall (counted, LoopReport::stalls).
  static constexpr std::uint64_t kStallPeriods = 2;
  // The session clock minus CLOCK_MONOTONIC (what the cameras stamp their frames with).
  std::uint64_t session_offset_ns() const { return session_offset_ns_; }
  // Before run(): who sees each wake's pipeline (nullptr: nobody).
  void set_step_observer(StepObserver* observer) { observer_ = observer; }

  // The loop; returns when stop becomes true (checked at least every 10 ms).
  void run(const std::atomic<bool>& stop);

  // From any thread: handled by the loop at its next wake as if the frame had arrived on the leader bus
  // (so they are logged and replayed); the e-stop is also sent to the leaders.
  void request_estop() { estop_requested_.store(true); }
  void request_estop_reset() { reset_requested_.store(true); }
  void request_engage() { engage_requested_.store(true); }
  void request_disengage() { disengage_requested_.store(true); }
  // SHC on or off for every leader, as a BridgeControl SHC on/off input; toggle: the opposite of what the
  // bridge last asked for (or, before it asked, of what the first reporting leader says).
  void request_shc(bool on) { shc_requested_.store(on ? kShcOn : kShcOff); }
  void request_shc_toggle() { shc_requested_.store(kShcToggle); }

  // From the reporting thread: the statistics since the last call (latencies and intervals restart; the
  // counters are totals). False if the loop did not answer within timeout_ms.
  bool take_report(LoopReport& out, int timeout_ms = 200);

 private:
  struct Event {
    Bus bus = Bus::kLeader;
    int follower_index = 0;
    ReceivedCanFrame rx{};  // rx_time_ns on the session clock
  };
  void collect();
  void add_local_requests();
  void handle_output(const OutputFrame& o, std::uint64_t pipeline_ns);
  void publish_report(std::uint64_t now_ns);

  BridgePipeline& pipeline_;
  AnyCanPort leader_;
  std::array<FollowerSink*, 2> follower_{};
  int follower_count_ = 0;
  FrameRecorder* recorder_;
  StepObserver* observer_ = nullptr;
  std::uint64_t period_ns_;
  LoopClocks clocks_;
  std::uint64_t session_offset_ns_ = 0;  // wall - monotonic when the loop was made, whole microseconds
  bool any_polled_channel_ = false;
  bool busy_poll_ = false;  // a channel without a file descriptor: wake every period to poll it

  static constexpr std::size_t kMaxEventsPerWake = 256;
  std::array<Event, kMaxEventsPerWake> events_{};
  std::size_t event_count_ = 0;
  std::array<std::uint64_t, 2> last_leader_rx_ns_{};

  std::array<ArmLoopStats, 2> arm_stats_{};
  std::uint64_t late_wakeups_ = 0;
  std::uint64_t send_failures_ = 0;
  std::uint64_t stalls_ = 0;
  std::uint64_t longest_stall_ns_ = 0;
  std::uint64_t window_start_ns_ = 0;

  std::atomic<bool> estop_requested_{false}, reset_requested_{false}, engage_requested_{false},
      disengage_requested_{false};
  static constexpr int kShcNone = 0, kShcOn = 1, kShcOff = 2, kShcToggle = 3;
  std::atomic<int> shc_requested_{kShcNone};
  bool shc_wanted_on() const;  // the toggle's answer, from the pipeline's stats
  std::atomic<bool> report_requested_{false};
  std::atomic<bool> report_ready_{false};
  std::mutex report_mutex_;
  LoopReport report_{};
};

// Real-time setup of the calling thread, as far as this process is allowed: mlockall, SCHED_FIFO at
// priority, CPU pinning, a prefaulted stack. Returns one warning per step that failed (with what to do);
// empty when everything took.
std::vector<std::string> make_thread_realtime(int fifo_priority, int cpu, bool lock_memory);

// One line per arm and per bus, for the periodic report (docs/bridge.md, "Statistics report").
std::string format_report(const LoopReport& r, const std::array<bool, 2>& arms_enabled,
                          const std::string& leader_name, const std::array<std::string, 2>& follower_names);

}  // namespace airec::host::bridge
