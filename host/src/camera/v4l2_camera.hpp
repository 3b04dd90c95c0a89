// A UVC camera through V4L2 (video capture, single-planar, mmap streaming): every V4L2 ioctl of airec is in
// v4l2_camera.cpp. docs/cameras.md says what is negotiated and why.
//
//   V4l2Camera cam("/dev/v4l/by-id/usb-Stereolabs_ZED_2-video-index0", {640, 480, 30, FormatChoice::kAny});
//   cam.start_streaming();
//   while (...) { V4l2Frame f; if (cam.wait_frame(100'000'000, f) == WaitResult::kFrame) { use f;
//   cam.release(f); } }
//
// Not thread-safe: one capture thread owns a camera.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "camera/frame_decoder.hpp"

namespace airec::host::camera {

enum class FormatChoice { kAny, kYuyv, kMjpeg };  // kAny: YUYV if offered (no decode cost), else MJPEG

struct StreamRequest {
  int width_px = 640;
  int height_px = 480;
  int fps = 30;  // 0: leave the driver's frame rate
  FormatChoice format = FormatChoice::kAny;
  int buffer_count = 4;  // mmap buffers asked for; the driver may grant more or fewer (at least 2 accepted)
};

// What the driver granted (it may change the size and the rate to ones it has).
struct GrantedStream {
  PixelFormat format = PixelFormat::kYuyv;
  int width_px = 0;
  int height_px = 0;
  int stride_bytes = 0;           // bytesperline (YUYV); 0 for MJPEG
  std::uint32_t image_bytes = 0;  // sizeimage: the largest payload
  double fps = 0;                 // 0 when the driver does not say (no V4L2_CAP_TIMEPERFRAME)
  int buffer_count = 0;
};

// One format of V4L2_ENUM_FMT with its frame sizes (ENUM_FRAMESIZES) and, per discrete size, its rates.
struct FrameSizeInfo {
  int width_px = 0, height_px = 0;
  bool stepwise = false;  // a range: width/height are the minimum, max_* the maximum
  int max_width_px = 0, max_height_px = 0;
  std::vector<double> fps;  // discrete frame rates of this size, if the driver enumerates them
};
struct FormatInfo {
  std::uint32_t fourcc = 0;
  std::string fourcc_text;  // "YUYV", "MJPG", ...
  std::string description;  // the driver's
  bool compressed = false;
  std::vector<FrameSizeInfo> sizes;
};
struct DeviceInfo {
  std::string path;
  std::string card;    // VIDIOC_QUERYCAP card: "ZED 2", "vivid", ...
  std::string driver;  // "uvcvideo", "vivid", ...
  std::string bus_info;
  bool capture = false;  // single-planar video capture with streaming I/O: what airec can use
  std::vector<FormatInfo> formats;
  std::string error;  // why it could not be opened or queried; empty when it could
};

// Queries one device node (opens it read-only for the ioctls, never streams).
DeviceInfo query_device(const std::string& path);
// /dev/video* in numeric order, each queried; stable /dev/v4l/by-id names are printed beside by the CLI.
std::vector<DeviceInfo> list_devices();
// The /dev/v4l/by-id links that point at `path`, if udev made any.
std::vector<std::string> stable_names_of(const std::string& path);

std::string fourcc_text(std::uint32_t fourcc);

// One dequeued buffer: its payload stays valid until release().
struct V4l2Frame {
  std::span<const std::uint8_t> payload;
  std::uint32_t index = 0;
  std::uint32_t sequence = 0;
  std::int64_t timestamp_ns = 0;  // CLOCK_MONOTONIC
  bool driver_timestamp = false;  // false: the driver's stamp was not monotonic; this is the dequeue time
  bool driver_error = false;      // V4L2_BUF_FLAG_ERROR: the driver says the data is damaged
};

enum class WaitResult {
  kFrame,    // `frame` filled; release it
  kTimeout,  // nothing within the timeout
  kWoken,    // the wake descriptor became readable (stop)
  kLost,  // the device is gone (unplugged, driver unbound): ENODEV/EIO, POLLERR/POLLHUP; lost_reason() says
};

class V4l2Camera {
 public:
  // Opens, checks it is a streaming video-capture device, negotiates the format, size and rate, maps the
  // buffers. Throws std::runtime_error naming the device and the problem: no such device, not a capture
  // device, neither YUYV nor MJPEG offered (naming what is), the chosen format not offered, no buffers.
  V4l2Camera(std::string path, const StreamRequest& request);
  ~V4l2Camera();  // stops streaming, unmaps, closes; never throws (also after the device vanished)
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  const GrantedStream& granted() const { return granted_; }
  const std::string& path() const { return path_; }
  const std::string& card() const { return card_; }

  // Queues every buffer and starts the stream. Throws std::runtime_error if the driver refuses.
  void start_streaming();
  // Waits up to timeout_ns for a frame (poll), then dequeues it. `wake_fd` (≥ 0) is also polled: readable →
  // kWoken. Never throws; makes no allocation.
  WaitResult wait_frame(std::int64_t timeout_ns, V4l2Frame& frame, int wake_fd = -1);
  // Gives a buffer back to the driver. False if the device is gone (then the next wait reports kLost).
  bool release(const V4l2Frame& frame);
  // errno text and the call that saw the device vanish; empty until then.
  const char* lost_reason() const { return lost_reason_; }

 private:
  void negotiate(const StreamRequest& request);
  void map_buffers(int count);
  WaitResult lost(const char* call, int err);

  std::string path_;
  std::string card_;
  int fd_ = -1;
  GrantedStream granted_;
  struct Mapping {
    void* start = nullptr;
    std::size_t length = 0;
  };
  std::vector<Mapping> buffers_;
  bool streaming_ = false;
  char lost_reason_[96] = {};
};

}  // namespace airec::host::camera
