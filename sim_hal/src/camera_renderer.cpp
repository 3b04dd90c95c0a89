// CameraRenderer: see camera_renderer.hpp. The only file that touches OSMesa (the OS/GL adapter).
#include "airec/sim/camera_renderer.hpp"

#include <GL/osmesa.h>
#include <mujoco/mujoco.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace airec::sim {

namespace {

// OSMesa's own (window) framebuffer is never read: MuJoCo draws into its offscreen FBO. OSMesaMakeCurrent
// needs one; like MuJoCo's sample record.cc we make it as large as the offscreen buffer (2.4 MB at 640 x 480)
// rather than rely on a smaller one we have not tried.
constexpr GLint kDepthBits = 24;
constexpr GLint kStencilBits = 8;
// Room for the robot's geoms plus decor; mjv_updateScene drops (and warns about) what does not fit.
constexpr int kMaxSceneGeoms = 2000;

}  // namespace

struct CameraRenderer::Gl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> window;  // OSMesa's RGBA window buffer
  int window_width = 0, window_height = 0;
  mjvScene scene;
  mjrContext gpu;
  mjvOption option;
  mjvCamera camera;
  std::vector<unsigned char> bottom_up;  // mjr_readPixels' order: bottom row first
  bool scene_made = false, gpu_made = false;

  void make_current() {
    if (!OSMesaMakeCurrent(context, window.data(), GL_UNSIGNED_BYTE, window_width, window_height))
      throw std::runtime_error("CameraRenderer: OSMesaMakeCurrent failed");
  }

  ~Gl() {
    if (context) {
      // mjr_freeContext deletes GL objects: the context must be current.
      if (gpu_made &&
          OSMesaMakeCurrent(context, window.data(), GL_UNSIGNED_BYTE, window_width, window_height))
        mjr_freeContext(&gpu);
      OSMesaDestroyContext(context);
    }
    if (scene_made) mjv_freeScene(&scene);
  }
};

CameraRenderer::CameraRenderer(const mjModel& model, ImageSize size)
    : model_(&model), size_(size), gl_(std::make_unique<Gl>()) {
  const int off_w = model.vis.global.offwidth, off_h = model.vis.global.offheight;
  if (size.height_px <= 0 || size.width_px <= 0)
    throw std::invalid_argument("CameraRenderer: image size " + std::to_string(size.height_px) + " x " +
                                std::to_string(size.width_px) + " (H x W) is not positive");
  if (size.width_px > off_w || size.height_px > off_h)
    throw std::invalid_argument("CameraRenderer: image size " + std::to_string(size.height_px) + " x " +
                                std::to_string(size.width_px) +
                                " (H x W) exceeds the model's offscreen buffer " + std::to_string(off_h) +
                                " x " + std::to_string(off_w) +
                                " (set <visual><global offwidth offheight> in the MJCF)");
  Gl& gl = *gl_;
  gl.context = OSMesaCreateContextExt(OSMESA_RGBA, kDepthBits, kStencilBits, 0, nullptr);
  if (!gl.context)
    throw std::runtime_error("CameraRenderer: OSMesaCreateContextExt failed (is Mesa installed?)");
  gl.window_width = off_w;
  gl.window_height = off_h;
  gl.window.resize(static_cast<std::size_t>(off_w) * static_cast<std::size_t>(off_h) * 4u);
  gl.make_current();

  mjv_defaultScene(&gl.scene);
  mjv_makeScene(&model, &gl.scene, kMaxSceneGeoms);
  gl.scene_made = true;
  // Shadows cost a second pass from the light in software GL: 20-32 ms instead of 8-11 ms per 240 x 320 image
  // of the robot on this 2-core machine (2026-12-21, docs/sim_hal.md); the recorder needs three cameras at
  // 50 Hz more than it needs shadows.
  gl.scene.flags[mjRND_SHADOW] = 0;
  mjr_defaultContext(&gl.gpu);
  mjr_makeContext(&model, &gl.gpu, mjFONTSCALE_100);
  gl.gpu_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &gl.gpu);
  if (gl.gpu.currentBuffer != mjFB_OFFSCREEN)
    throw std::runtime_error("CameraRenderer: MuJoCo has no offscreen framebuffer in this GL context");
  if (gl.gpu.offWidth < size.width_px || gl.gpu.offHeight < size.height_px)
    throw std::runtime_error(
        "CameraRenderer: MuJoCo made a smaller offscreen buffer than the model asks for");
  mjv_defaultOption(&gl.option);
  mjv_defaultCamera(&gl.camera);
  gl.camera.type = mjCAMERA_FIXED;
  gl.bottom_up.resize(image_bytes());
}

CameraRenderer::~CameraRenderer() = default;
CameraRenderer::CameraRenderer(CameraRenderer&&) noexcept = default;
CameraRenderer& CameraRenderer::operator=(CameraRenderer&&) noexcept = default;

int CameraRenderer::camera_id(std::string_view camera) const {
  const int id = mj_name2id(model_, mjOBJ_CAMERA, std::string(camera).c_str());
  if (id < 0)
    throw std::invalid_argument("CameraRenderer: the model has no camera named '" + std::string(camera) +
                                "'");
  return id;
}

void CameraRenderer::render(const mjData& data, std::string_view camera, std::span<std::uint8_t> rgb_out) {
  render(data, camera_id(camera), rgb_out);
}

void CameraRenderer::render(const mjData& data, int camera_id, std::span<std::uint8_t> rgb_out) {
  if (camera_id < 0 || camera_id >= model_->ncam)
    throw std::invalid_argument("CameraRenderer: camera id " + std::to_string(camera_id) +
                                " is not in the model (" + std::to_string(model_->ncam) + " cameras)");
  if (rgb_out.size() != image_bytes())
    throw std::invalid_argument("CameraRenderer: the image buffer holds " + std::to_string(rgb_out.size()) +
                                " bytes, a " + std::to_string(size_.height_px) + " x " +
                                std::to_string(size_.width_px) + " x 3 image needs " +
                                std::to_string(image_bytes()));
  Gl& gl = *gl_;
  gl.make_current();
  gl.camera.fixedcamid = camera_id;
  // mjv_updateScene takes mjData* but only reads it (poses, contacts); the caller's state stays untouched.
  mjv_updateScene(model_, const_cast<mjData*>(&data), &gl.option, nullptr, &gl.camera, mjCAT_ALL, &gl.scene);
  const mjrRect viewport = {0, 0, size_.width_px, size_.height_px};
  mjr_render(viewport, &gl.scene, &gl.gpu);
  mjr_readPixels(gl.bottom_up.data(), nullptr, viewport, &gl.gpu);
  const std::size_t row = static_cast<std::size_t>(size_.width_px) * 3u;
  const std::size_t rows = static_cast<std::size_t>(size_.height_px);
  for (std::size_t r = 0; r < rows; ++r)
    std::memcpy(rgb_out.data() + r * row, gl.bottom_up.data() + (rows - 1 - r) * row, row);
}

}  // namespace airec::sim
