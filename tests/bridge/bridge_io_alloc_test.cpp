// Proof that the bridge's real-time I/O calls do not allocate: CandumpLogWriter::log(), SlcanChannel::send()
// and SlcanChannel::receive(), the simulated follower sink and the Dynamixel follower sink (send, with its
// pose reads, and receive), and the recording hook (EpisodeSampler::on_step, with a camera ring) are run
// 10^5 / 10^4 times each while every operator new / malloc / calloc /
// realloc of the calling thread is counted (the log's writer thread and the fake adapter may allocate: they
// are not the real-time thread). Set-up (opening, constructing) is outside the count.
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <string>
#include <thread>

#include "allocation_counter.hpp"
#include "bridge/bridge_pipeline.hpp"
#include "bridge/candump_log.hpp"
#include "bridge/dynamixel_follower.hpp"
#include "bridge/episode_sampler.hpp"
#include "bridge/sim_follower.hpp"
#include "bridge/slcan_channel.hpp"
#include "bridge_test_config.hpp"
#include "can_bus_pair.hpp"

namespace {

using namespace airec;
using namespace airec::host::bridge;
namespace recording = airec::host::recording;
namespace camera = airec::host::camera;

template <typename F>
long count(F&& body) {
  return airec::test::count_allocations_in(body);
}

// ACKs every command line (not frames), and sends one classic frame each time it is poked.
class Responder {
 public:
  Responder() {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) == 0) path_ = name;
    thread_ = std::thread([this] {
      std::string line;
      while (!stop_) {
        pollfd p{master_, POLLIN, 0};
        if (::poll(&p, 1, 5) <= 0) continue;
        char buf[4096];
        const ssize_t n = ::read(master_, buf, sizeof buf);
        for (ssize_t i = 0; i < n; ++i) {
          if (buf[i] != '\r') {
            line += buf[i];
          } else {
            if (!line.empty() && line[0] != 't' && line[0] != 'b') (void)!::write(master_, "\r", 1);
            line.clear();
          }
        }
      }
    });
  }
  ~Responder() {
    stop_ = true;
    thread_.join();
    ::close(master_);
    ::close(slave_);
  }
  void inject(const char* s, std::size_t n) { (void)!::write(master_, s, n); }
  const std::string& path() const { return path_; }

 private:
  int master_ = -1, slave_ = -1;
  std::string path_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A Dynamixel bus of servos that always answer (no allocation of its own, so any count is the follower's):
// a Sync Read gets one status per id (Present Position 2048, or a health block with torque on), a Write one
// empty status, a Sync Write nothing.
class AnsweringServoBus {
 public:
  bool send(std::span<const std::uint8_t> tx) {
    if (tx.size() < 10) return true;
    const std::uint8_t instruction = tx[7];
    if (instruction == 0x03) return queue_status(tx[4], {});  // Write
    if (instruction != 0x82 || tx.size() < 14) return true;   // Sync Read: address, length, ids, CRC
    const std::size_t length = static_cast<std::size_t>(tx[10] | (tx[11] << 8));
    std::array<std::uint8_t, 64> params{};
    if (length == 4)
      params[1] = 0x08;  // 2048, little-endian
    else
      params[0] = 1;  // Torque Enable on, no hardware error, watchdog running
    for (std::size_t i = 12; i + 2 < tx.size(); ++i)
      if (!queue_status(tx[i], std::span<const std::uint8_t>(params.data(), std::min(length, params.size()))))
        return false;
    return true;
  }
  std::size_t receive(std::span<std::uint8_t> rx, std::uint64_t) {
    std::size_t n = 0;
    while (n < rx.size() && head_ < tail_) rx[n++] = queue_[head_++];
    return n;
  }
  std::uint32_t baud_rate() const { return 4'000'000; }

 private:
  bool queue_status(std::uint8_t id, std::span<const std::uint8_t> params) {
    if (head_ == tail_) head_ = tail_ = 0;
    const auto r = dxl::encode_status(id, 0, params, std::span<std::uint8_t>(queue_).subspan(tail_));
    if (!r.ok()) return false;
    tail_ += r.size_bytes;
    return true;
  }
  std::array<std::uint8_t, 4096> queue_{};
  std::size_t head_ = 0, tail_ = 0;
};
static_assert(hal::ServoBus<AnsweringServoBus>);

struct CountingClock {
  std::uint64_t t = 0;
  std::uint64_t now_ns() { return t += 1000; }
};

}  // namespace

int main() {
  // The counter must see allocations at all, or a zero below would prove nothing.
  if (!airec::test::allocation_counter_works()) {
    std::fprintf(stderr, "FAIL: the allocation counter does not work\n");
    return 1;
  }
  int failures = 0;
  hal::CanFrame f;
  f.id = 0x123;
  f.fd = true;
  f.bit_rate_switch = true;
  f.length_bytes = 64;

  const std::string path = "/tmp/airec_bridge_io_alloc_" + std::to_string(::getpid()) + ".log";
  {
    CandumpLogWriter writer(path, {"can0", "can1"}, 1 << 17);
    long logged = 0;
    const long in_log = count([&] {
      for (int i = 0; i < 100'000; ++i) logged += writer.log(static_cast<std::uint64_t>(i), i % 2, f) ? 1 : 0;
    });
    writer.close();
    std::printf("CandumpLogWriter::log: %ld calls, %ld allocations\n", logged, in_log);
    failures += in_log != 0 || logged != 100'000;
  }
  std::remove(path.c_str());

  Responder adapter;
  SlcanChannel channel(adapter.path(), SlcanOptions{});
  long sent = 0;
  const long in_send = count([&] {
    for (int i = 0; i < 10'000; ++i) sent += channel.send(f) ? 1 : 0;
  });
  std::printf("SlcanChannel::send: %ld of 10000 frames queued, %ld allocations\n", sent, in_send);
  failures += in_send != 0 || sent == 0;

  const char kFrames[] = "t1232AABB\rt12G\rb7FF1AA\r";  // two frames and a malformed line
  long received = 0;
  const long in_receive = count([&] {
    ReceivedCanFrame rx;
    for (int i = 0; i < 2'000; ++i) {
      airec::test::t_counting_allocations =
          false;  // the fake adapter's write is the test's doing, not the RT path
      adapter.inject(kFrames, sizeof kFrames - 1);
      airec::test::t_counting_allocations = true;
      for (int spin = 0; spin < 1000 && received < 2 * (i + 1); ++spin) {
        if (channel.receive(rx)) {
          ++received;
        } else {
          airec::test::t_counting_allocations = false;
          pollfd p{channel.readable_fd(), POLLIN, 0};
          ::poll(&p, 1, 1);
          airec::test::t_counting_allocations = true;
        }
      }
    }
  });
  std::printf("SlcanChannel::receive: %ld frames, %llu malformed lines, %ld allocations\n", received,
              static_cast<unsigned long long>(channel.counters().malformed), in_receive);
  failures += in_receive != 0 || received != 4'000;
  {
    // The pipeline itself, per frame and per deadline, with the in-memory link and the simulated follower
    // as its I/O: 10^5 leader states through decode, validate, map, safety, encode, and their sends.
    BridgeConfig config = testing::test_bridge_config();
    config.engage_on_start = true;
    BridgePipeline pipeline(config);
    testing::CanBusPair link("can0", "leader");
    std::uint64_t now = 1'000'000'000;
    SimFollowerSink follower(sim_follower_config_for(config), [&now] { return now; });
    hal::CanFrame state_frame;
    link::LeaderState s;
    s.app_state = link::LeaderAppState::kRunning;
    long commands = 0;
    auto sink = [&](const OutputFrame& o, std::uint64_t) {
      commands += follower.send(o.follower, o.frame) ? 1 : 0;
    };
    // The recording hook (`airec bridge --record`) as the loop calls it after each wake: an episode running,
    // a camera ring written every 33 ms (a 30 Hz camera, here on this thread: FrameRing's writer does not
    // allocate either), 50 Hz samples into a pool large enough that the writer thread never drops one.
    const std::filesystem::path dataset =
        std::filesystem::temp_directory_path() / ("bridge_io_alloc_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dataset);
    recording::RecorderOptions recorder_options;
    recorder_options.slot_count = 6000;
    recording::EpisodeRecorder recorder(dataset, recorder_options);
    camera::FrameRing head(3, 32, 24);
    EpisodeSampler sampler(recorder, 50.0, 0, {{&head, 50'000'000}});  // 1.5 periods, as BridgeRecording
    recording::EpisodeLayout layout;
    layout.joint_names = recording::robot_channel_names();
    layout.leader_channel_count = kRecordedLeaderChannels;
    layout.cameras = {{"head", 24, 32}};
    recorder.start_episode(layout);
    sampler.begin_episode(layout);
    const long in_pipeline = count([&] {
      ReceivedCanFrame rx;
      for (int i = 0; i < 100'000; ++i) {
        now += 1'000'000;
        while (follower.receive(rx)) pipeline.on_frame(Bus::kFollower, rx.frame, rx.rx_time_ns);
        s.sequence = static_cast<std::uint16_t>(i + 1);
        s.leader_time_us = static_cast<std::uint32_t>(i);
        s.position_rad.fill(static_cast<float>(0.3 * std::sin(i * 1e-3)));
        s.position_rad[8] = 0.5f;
        link::encode(i % 2 ? link::Arm::kRight : link::Arm::kLeft, s, state_frame);
        link.b().send(state_frame);
        while (link.a().receive(rx)) {
          pipeline.advance_to(now, sink);
          pipeline.on_frame(Bus::kLeader, rx.frame, now);
          for (const OutputFrame& o : pipeline.outputs()) sink(o, now);
          pipeline.clear_outputs();
        }
        if (i % 33 == 0) {
          const auto image = head.begin_write();
          std::fill(image.begin(), image.end(), static_cast<std::uint8_t>(i));
          head.end_write(static_cast<std::int64_t>(now), static_cast<std::uint32_t>(i));
        }
        sampler.on_step(now, pipeline);
      }
    });
    const EpisodeSampleFigures recorded = sampler.figures();
    sampler.end_episode();
    const bool saved = recorder.save_episode().ok;
    std::filesystem::remove_all(dataset);
    std::printf(
        "EpisodeSampler::on_step (the recording hook): %lld samples, %lld dropped, %lld camera frames too "
        "far, %lld missing, saved %s\n",
        static_cast<long long>(recorded.samples), static_cast<long long>(recorder.counters().dropped),
        static_cast<long long>(recorded.frames_late[0]), static_cast<long long>(recorded.frames_missing[0]),
        saved ? "yes" : "NO");
    // 100 s of pipeline time at 50 Hz; every sample with its camera frame matched (the copying path ran).
    failures += recorded.samples < 4999 || recorder.counters().dropped != 0 || !saved ||
                recorded.frames_late[0] != 0 || recorded.frames_missing[0] != 0;
    std::printf(
        "BridgePipeline (on_frame, advance_to) + in-memory CAN + simulated follower + "
        "EpisodeSampler::on_step: "
        "%ld leader states, "
        "%ld outputs, %ld allocations\n",
        static_cast<long>(pipeline.stats().arms[0].leader_frames + pipeline.stats().arms[1].leader_frames),
        commands, in_pipeline);
    failures += in_pipeline != 0 || commands < 90'000;
  }
  {
    // The Dynamixel follower sink per step: the pipeline's typed commands (two joints and the gripper on
    // four servos, a tandem pair), one Sync Write each, a pose and health read every 10, their
    // FollowerStates.
    const ArmBridgeConfig arm = testing::dynamixel_follower_arm_config();
    AnsweringServoBus bus;
    CountingClock clock;
    // Not open()ed: bring-up's pings and confirmed reads are set-up, not the per-step path measured here.
    DynamixelFollower<AnsweringServoBus, CountingClock> follower(bus, clock, link::Arm::kLeft, arm, "dxl",
                                                                 10);
    FollowerOutput out;
    out.kind = FollowerOutputKind::kCommand;
    out.command.state = link::FollowerCommandState::kEngaged;
    out.command.channel_count = 3;
    out.actuator_count = 4;
    const hal::CanFrame no_frame{};
    long written = 0, states = 0;
    const long in_dxl = count([&] {
      ReceivedCanFrame rx;
      for (int i = 0; i < 100'000; ++i) {
        const double q = 0.3 * std::sin(i * 1e-3);
        out.command.target_rad = {q, -q, 0.4};
        out.actuator_target_rad = {q, -q, -q + 0.1, 0.4};
        written += follower.send(out, no_frame) ? 1 : 0;
        while (follower.receive(rx)) ++states;
      }
    });
    std::printf(
        "DynamixelFollower (send, pose reads, receive): %ld commands, %llu sync writes, %ld states, "
        "%llu incomplete reads, %ld allocations\n",
        written, static_cast<unsigned long long>(follower.dxl_counters().sync_writes), states,
        static_cast<unsigned long long>(follower.dxl_counters().incomplete_pose_reads), in_dxl);
    failures += in_dxl != 0 || follower.dxl_counters().sync_writes != 100'000 || states < 10'000 ||
                follower.dxl_counters().incomplete_pose_reads != 0;
  }
  if (failures) {
    std::fprintf(stderr, "FAIL: a real-time bridge I/O call allocated or lost frames\n");
    return 1;
  }
  std::printf("ok: no allocation on the bridge's real-time I/O paths\n");
  return 0;
}
