// Offscreen rendering of the follower robot's cameras (sim_hal CameraRenderer, OSMesa): time per image at the
// recorder's default 240 x 320 and at 480 x 640, for the head camera (the table, the arms) and a wrist camera
// (close to the box). A figure, not a target: camera runs of `airec sim teleop` cost this per image and
// camera. Wall time: Mesa's llvmpipe rasterises on threads of its own, so the calling thread's CPU time
// (about 2 ms of a 10 ms image here, 2026-12-21) is not the cost.
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "airec/sim/camera_renderer.hpp"

namespace {

struct Scene {
  std::unique_ptr<mjModel, void (*)(mjModel*)> model{nullptr, mj_deleteModel};
  std::unique_ptr<mjData, void (*)(mjData*)> data{nullptr, mj_deleteData};

  Scene() {
    const std::string path = std::string(AIREC_MODELS_DIR) + "/follower_robot.xml";
    std::array<char, 1024> error{};
    model.reset(mj_loadXML(path.c_str(), nullptr, error.data(), static_cast<int>(error.size())));
    if (!model) throw std::runtime_error(error.data());
    data.reset(mj_makeData(model.get()));
    mj_resetDataKeyframe(model.get(), data.get(), mj_name2id(model.get(), mjOBJ_KEY, "pregrasp"));
    mj_forward(model.get(), data.get());
  }
};

void BM_RenderCamera(benchmark::State& state, const char* camera) {
  static Scene scene;
  airec::sim::CameraRenderer renderer(*scene.model,
                                      {static_cast<int>(state.range(0)), static_cast<int>(state.range(1))});
  std::vector<std::uint8_t> rgb(renderer.image_bytes());
  renderer.render(*scene.data, camera, rgb);  // the context's first image compiles Mesa's shaders
  for (auto _ : state) {
    renderer.render(*scene.data, camera, rgb);
    benchmark::DoNotOptimize(rgb.data());
  }
}

BENCHMARK_CAPTURE(BM_RenderCamera, head, "head")
    ->Args({240, 320})
    ->Args({480, 640})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderCamera, left_wrist, "left_wrist")
    ->Args({240, 320})
    ->Args({480, 640})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
