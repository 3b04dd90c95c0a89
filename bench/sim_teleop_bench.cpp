// `make bench`: the whole robot in simulation (host::TeleopSession) against its targets, in virtual time:
// leader sample -> Goal Position on the follower's wire p99 <= 2 ms at 1 kHz, no leader loop overrun, no
// frame dropped or refused, no stale hold or e-stop; and the follower's tracking error per joint. Then the
// real-time factor (virtual / wall time) without and with the three cameras (240 x 320, 50 Hz), measured
// on this machine. Exit status 1 when a target is missed.
//
// Usage: airec_sim_teleop_bench [EPISODES] [SECONDS]   (default 3 episodes of 10 s)
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "airec/sim/camera_renderer.hpp"
#include "bridge/bridge_config.hpp"
#include "recording/episode_layout.hpp"
#include "sim/teleop_session.hpp"

using namespace airec;

namespace {

std::vector<sim::PathWaypoint> task(double t) {
  return {{0.0, {0.0, 0.0, 0.0}},         {0.25 * t, {0.04, 0.0, -0.02}}, {0.45 * t, {0.04, 0.0, -0.02}},
          {0.65 * t, {0.04, 0.02, 0.02}}, {0.85 * t, {0.02, 0.03, 0.02}}, {t, {0.0, 0.0, 0.0}}};
}

struct Run {
  host::TeleopFigures figures;
  double wall_s = 0.0;
};

Run run(const host::bridge::BridgeConfig& config, std::uint64_t seed, double seconds, bool cameras) {
  host::TeleopOptions o;
  o.seed = seed;
  const double t = seconds;
  o.trigger_schedule[0] =
      o.trigger_schedule[1] = {{0.0, 0.0}, {0.3 * t, 0.0}, {0.42 * t, 0.5}, {0.8 * t, 0.5}, {0.92 * t, 0.0}};
  host::TeleopSession s(config, o);
  if (!s.engage()) {
    std::fprintf(stderr, "the arms did not engage\n");
    std::exit(1);
  }
  s.grab(task(seconds), 0);
  std::vector<std::unique_ptr<sim::CameraRenderer>> renderers;
  std::vector<std::uint8_t> image;
  if (cameras)
    for (int k = 0; k < 3; ++k)
      renderers.push_back(std::make_unique<sim::CameraRenderer>(s.robot().plant().model()));
  if (cameras) image.resize(renderers[0]->image_bytes());
  const char* names[3] = {"head", "left_wrist", "right_wrist"};
  s.start_measuring();
  const auto start = std::chrono::steady_clock::now();
  const int samples = static_cast<int>(seconds * 50.0);
  for (int k = 0; k < samples; ++k) {
    s.step_ms(20);
    for (std::size_t c = 0; c < renderers.size(); ++c)
      renderers[c]->render(s.robot().plant().data(), names[c], image);
  }
  Run r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.figures = s.figures();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int episodes = argc > 1 ? std::atoi(argv[1]) : 3;
  const double seconds = argc > 2 ? std::atof(argv[2]) : 10.0;
  const host::bridge::BridgeConfig config =
      host::bridge::load_bridge_config(std::string(AIREC_CONFIG_DIR) + "/sim.toml");
  const std::vector<std::string> names = host::recording::robot_channel_names();
  bool ok = true;
  double worst_p99 = 0, wall = 0, virt = 0;
  for (int e = 0; e < episodes; ++e) {
    const Run r = run(config, 1 + static_cast<std::uint64_t>(e), seconds, false);
    const host::TeleopFigures& f = r.figures;
    wall += r.wall_s;
    virt += f.seconds;
    worst_p99 = std::max(worst_p99, f.latency_p99_us);
    std::printf(
        "episode %d: %.0f s virtual, %llu commands: latency p50 %.0f us, p99 %.0f us, max %.0f us; "
        "overruns %llu, dropped %llu, refused %llu, clipped %llu, stale holds %llu, e-stops %llu\n",
        e, f.seconds, static_cast<unsigned long long>(f.latency_samples), f.latency_p50_us, f.latency_p99_us,
        f.latency_max_us, static_cast<unsigned long long>(f.leader_overruns),
        static_cast<unsigned long long>(f.dropped_frames), static_cast<unsigned long long>(f.refused_states),
        static_cast<unsigned long long>(f.clipped_commands), static_cast<unsigned long long>(f.stale_holds),
        static_cast<unsigned long long>(f.estops));
    std::printf("  tracking rms / max, rad:");
    for (std::size_t i = 0; i < f.tracking_rms.size(); ++i)
      std::printf("%s %s %.3f/%.3f", i % 3 == 0 ? "\n   " : "", names[i].c_str(), f.tracking_rms[i],
                  f.tracking_max[i]);
    std::printf("\n");
    ok = ok && f.latency_p99_us <= 2000.0 && f.leader_overruns == 0 && f.dropped_frames == 0 &&
         f.refused_states == 0 && f.stale_holds == 0 && f.estops == 0;
  }
  std::printf(
      "target: latency p99 <= 2000 us (worst episode %.0f us), 0 overruns, 0 dropped or refused, 0 stale "
      "holds, 0 e-stops: %s\n",
      worst_p99, ok ? "met" : "MISSED");
  std::printf("real-time factor without cameras: %.1f (%.0f s virtual in %.1f s wall, %d episodes)\n",
              virt / wall, virt, wall, episodes);
  const Run cam = run(config, 1, 2.0, true);
  std::printf("real-time factor with 3 cameras at 240x320, 50 Hz: %.2f (%.0f s virtual in %.1f s wall)\n",
              cam.figures.seconds / cam.wall_s, cam.figures.seconds, cam.wall_s);
  return ok ? 0 : 1;
}
