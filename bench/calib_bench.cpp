// The gravity fit (`airec calib fit`) at the size: two arms (the leader and the follower), 200 poses
// each approached from both directions, on perturbed MuJoCo arms with friction and noise. Target: both fits,
// the identifiability analysis and the covariance included, in < 0.5 s on this machine.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "calibration/gravity_fit.hpp"
#include "summary_reporter.hpp"
#include "synthetic_gravity_samples.hpp"

namespace {

struct ArmData {
  airec::host::UrdfArm arm;
  airec::host::GravitySampleSet samples;
};

ArmData make_arm(const char* urdf, const char* mjcf, std::uint64_t seed) {
  ArmData d{airec::testing::load_test_arm(std::string(AIREC_MODELS_DIR) + "/" + urdf), {}};
  airec::testing::SyntheticGravityOptions o;
  o.mjcf_path = std::string(AIREC_MODELS_DIR) + "/" + mjcf;
  o.perturbation_seed = seed;
  o.poses = 200;
  d.samples = airec::testing::synthetic_gravity_samples(d.arm, o);
  return d;
}

void BM_FitTwoArms(benchmark::State& state) {
  static const ArmData leader = make_arm("leader_arm.urdf", "leader_arm.xml", 3);
  static const ArmData follower = make_arm("follower_arm.urdf", "follower_arm.xml", 4);
  for (auto _ : state) {
    for (const ArmData* d : {&leader, &follower}) {
      const airec::host::GravityFitResult r = airec::host::fit_gravity(d->arm, d->samples, {});
      if (!r.ok) state.SkipWithError(r.error.c_str());
      benchmark::DoNotOptimize(r.calibration.gravity.links[0].mass_kg);
    }
  }
  state.counters["samples_per_arm"] = static_cast<double>(leader.samples.samples.size());
}
BENCHMARK(BM_FitTwoArms)->Name("calib_fit/2_arms_x_200_poses_x_2_directions")->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // --write-samples DIR: the benchmark's data as CSV files (DIR/leader_fit.csv, leader_held_out.csv, ...), to
  // run `airec calib fit` / `validate` on by hand; then exit.
  if (argc == 3 && std::string(argv[1]) == "--write-samples") {
    const std::string dir = argv[2];
    const ArmData leader = make_arm("leader_arm.urdf", "leader_arm.xml", 3);
    airec::testing::SyntheticGravityOptions held_out;
    held_out.pose_seed = 2;
    held_out.poses = 100;
    airec::host::save_gravity_samples(leader.samples, dir + "/leader_fit.csv");
    airec::host::save_gravity_samples(airec::testing::synthetic_gravity_samples(leader.arm, held_out),
                                      dir + "/leader_held_out.csv");
    std::printf("wrote %s/leader_fit.csv and leader_held_out.csv\n", dir.c_str());
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  airec::bench::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  int failed = 0;
  const auto it = reporter.ns_per_iteration.find("calib_fit/2_arms_x_200_poses_x_2_directions");
  std::printf("\nsummary (this machine, figures from this run)\n");
  if (it != reporter.ns_per_iteration.end()) {
    const double s = it->second * 1e-3;  // the benchmark's unit is ms
    const bool ok = s < 0.5;
    failed += !ok;
    std::printf("  gravity fit, 2 arms x 200 poses x 2 directions: %.3f s   target < 0.5 s   %s\n", s,
                ok ? "met" : "MISSED");
  } else {
    failed = 1;
  }
  benchmark::Shutdown();
  return failed == 0 ? 0 : 1;
}
