// The recorder at the robot's load, in real time: a producer paced at 50 Hz by clock_nanosleep(TIMER_ABSTIME)
// hands over samples with three 480x640 RGB cameras (2.76 MB a sample, 138 MB/s) for 10 s, to a dataset
// folder on this machine's disk; the writer thread is not slowed. Target (issue 11): 0 dropped samples.
// Prints drops, the producer's cost per sample (acquire + fill + commit; the fill stands in for the copy of
// a camera frame), the writer's margin, the save time and the file's size. Exit 1 when the target is missed.
//   airec_recorder_bench [SECONDS] [DIR]
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "recording/episode_recorder.hpp"

namespace {

using namespace airec::host::recording;
namespace fs = std::filesystem;

std::uint64_t now_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::uint64_t>(t.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(t.tv_nsec);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  const fs::path dir =
      argc > 2 ? fs::path(argv[2])
               : fs::temp_directory_path() / ("airec_recorder_bench_" + std::to_string(::getpid()));
  EpisodeLayout layout;
  for (const char* side : {"left", "right"}) {
    for (int j = 1; j <= 8; ++j)
      layout.joint_names.push_back(std::string(side) + "_joint" + std::to_string(j));
    layout.joint_names.push_back(std::string(side) + "_gripper");
  }
  for (const char* n : {"torso_lift", "head_pan", "head_tilt"}) layout.joint_names.push_back(n);
  for (const char* c : {"head", "left_wrist", "right_wrist"}) layout.cameras.push_back({c, 480, 640});
  layout.leader_channel_count = 18;
  layout.rate_Hz = 50.0;
  layout.episode_steps = static_cast<std::int64_t>(seconds * layout.rate_Hz);

  fs::remove_all(dir);
  EpisodeRecorder rec(dir);
  rec.start_episode(layout);
  // A camera frame to copy in: changing content, so nothing is trivially compressible or cached.
  std::vector<std::uint8_t> frame(layout.cameras[0].image_bytes());
  for (std::size_t i = 0; i < frame.size(); ++i) frame[i] = static_cast<std::uint8_t>(i * 2654435761u >> 24);

  const std::uint64_t period_ns = static_cast<std::uint64_t>(1e9 / layout.rate_Hz);
  std::vector<double> produce_us;
  std::int64_t offers = 0, late_ticks = 0, max_backlog = 0;
  std::uint64_t next = now_ns() + period_ns;
  const std::uint64_t start = now_ns();
  while (!rec.episode_has_all_samples()) {
    timespec t{static_cast<time_t>(next / 1'000'000'000ULL), static_cast<long>(next % 1'000'000'000ULL)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
    const std::uint64_t t0 = now_ns();
    if (t0 > next + period_ns) ++late_ticks;
    ++offers;
    if (RecordingSample* s = rec.try_acquire()) {
      s->timestamp_ns = t0;
      for (std::size_t i = 0; i < s->qpos.size(); ++i)
        s->qpos[i] = s->action[i] = s->action_raw[i] = 0.001 * static_cast<double>(offers);
      for (std::size_t c = 0; c < s->images.size(); ++c) {
        frame[static_cast<std::size_t>(offers) % frame.size()] ^= 0x5A;
        std::memcpy(s->images[c].data(), frame.data(), frame.size());
      }
      rec.commit(s);
    }
    produce_us.push_back(static_cast<double>(now_ns() - t0) / 1e3);
    const RecorderCounters now = rec.counters();
    max_backlog = std::max(max_backlog, now.committed - now.written);
    next += period_ns;
  }
  const double record_s = static_cast<double>(now_ns() - start) / 1e9;
  const RecorderCounters c = rec.counters();
  const std::uint64_t save_start = now_ns();
  const SaveResult saved = rec.save_episode();
  const double save_ms = static_cast<double>(now_ns() - save_start) / 1e6;
  std::error_code ec;
  const double size_mb = saved.ok ? static_cast<double>(fs::file_size(saved.path, ec)) / 1e6 : 0.0;
  const double backlog = static_cast<double>(c.committed - c.written);

  std::printf(
      "recorder: %lld samples at %.0f Hz with 3 cameras 480x640 (%.2f MB a sample), %.1f s, %zu slots\n",
      static_cast<long long>(c.committed), layout.rate_Hz,
      static_cast<double>(3 * layout.cameras[0].image_bytes()) / 1e6, record_s, rec.slot_count());
  std::printf("  dropped samples       %lld   (target 0)\n", static_cast<long long>(c.dropped));
  std::printf(
      "  producer per sample   p50 %.0f us, p99 %.0f us, max %.0f us (acquire + 2.76 MB copy + commit)\n",
      percentile(produce_us, 0.5), percentile(produce_us, 0.99), percentile(produce_us, 1.0));
  std::printf("  late producer ticks   %lld\n", static_cast<long long>(late_ticks));
  std::printf(
      "  writer backlog        max %lld of %zu slots, %.0f at the end; save (drain, fsync, rename) %.0f ms\n",
      static_cast<long long>(max_backlog), rec.slot_count(), backlog, save_ms);
  std::printf("  file                  %.0f MB, %.0f MB/s sustained; %s\n", size_mb, size_mb / record_s,
              saved.ok ? saved.path.c_str() : saved.message.c_str());
  fs::remove_all(dir);
  const bool ok = saved.ok && c.dropped == 0;
  std::printf("%s\n", ok ? "ok: no sample dropped" : "MISSED: samples were dropped (or the save failed)");
  return ok ? 0 : 1;
}
