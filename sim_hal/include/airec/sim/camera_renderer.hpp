// Offscreen rendering of an MJCF's cameras (the simulated robot's `head`, `left_wrist`, `right_wrist`) into
// RGB images, as the recorder stores them: H x W x 3 uint8, row-major, top row first. Host-side, not
// real-time: errors are exceptions.
//
// Debian's MuJoCo 2.2.2 has no EGL backend; the renderer owns an OSMesa (software) GL context, makes it
// current on the calling thread for each call, and draws into MuJoCo's offscreen framebuffer, whose size is
// the model's <visual><global offwidth offheight> (models/follower_robot.xml: 640 x 480). See
// docs/sim_hal.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

struct mjModel_;
struct mjData_;

namespace airec::sim {

struct ImageSize {
  int height_px = 240;  // ACT/ALOHA-style default, 240 x 320
  int width_px = 320;
};

class CameraRenderer {
 public:
  // Makes the GL context and uploads the model's meshes and textures. The model must outlive the renderer
  // and must not change. Throws std::invalid_argument if the size is not positive or exceeds the model's
  // offscreen buffer, std::runtime_error if no OSMesa context can be made.
  explicit CameraRenderer(const mjModel_& model, ImageSize size = {});
  ~CameraRenderer();
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;
  CameraRenderer(CameraRenderer&&) noexcept;
  CameraRenderer& operator=(CameraRenderer&&) noexcept;

  ImageSize size() const { return size_; }
  std::size_t image_bytes() const {
    return static_cast<std::size_t>(size_.height_px) * static_cast<std::size_t>(size_.width_px) * 3u;
  }
  // The camera's id in the model; throws std::invalid_argument for a name the model does not have.
  int camera_id(std::string_view camera) const;

  // Renders the named (or numbered) camera at the state in data (its kinematics must be current: after
  // mj_step or mj_forward) into rgb_out, which must hold exactly image_bytes(). Throws std::invalid_argument
  // for an unknown camera or a wrong buffer size. The context is made current on the calling thread first,
  // so several renderers may take turns on one thread; one renderer must not be used by two threads at once.
  void render(const mjData_& data, std::string_view camera, std::span<std::uint8_t> rgb_out);
  void render(const mjData_& data, int camera_id, std::span<std::uint8_t> rgb_out);

 private:
  struct Gl;  // OSMesa context, MuJoCo's scene and GPU context (camera_renderer.cpp)
  const mjModel_* model_;
  ImageSize size_;
  std::unique_ptr<Gl> gl_;
};

}  // namespace airec::sim
