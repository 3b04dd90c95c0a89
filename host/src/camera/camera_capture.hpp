// One camera's capture thread: dequeues V4L2 frames, converts them to the recording's RGB24 H × W, and keeps
// the latest few in a FrameRing with their CLOCK_MONOTONIC capture times, for the recorder's producer to
// match with joint samples (docs/cameras.md). Never the real-time thread: decoding takes milliseconds.
//
//   CameraCapture cam({.path = "/dev/video0", .request = {640, 480, 30}, .output_width_px = 320,
//                      .output_height_px = 240});          // opens and negotiates (throws on failure)
//   cam.start();                                           // allocations end here
//   FrameMatch m = cam.ring().copy_nearest(sample_ns, cam.max_offset_ns(), image);   // any thread
//   if (cam.state() == CaptureState::kLost) ... cam.lost_at_ns() ...
//
// The thread never throws and never blocks for longer than its poll timeout; a camera that vanishes
// (unplugged, driver unbound) ends it with state kLost and the time, and the ring keeps the frames it had.
//
// Memory: the constructor opens the device, maps its buffers and allocates the ring and the scratch image;
// start() creates the thread. The capture loop allocates nothing of ours (libjpeg-turbo's own working memory
// per MJPEG frame aside, see frame_decoder.hpp).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "camera/frame_decoder.hpp"
#include "camera/frame_ring.hpp"
#include "camera/v4l2_camera.hpp"

namespace airec::host::camera {

struct CaptureOptions {
  std::string path;  // /dev/videoN or a /dev/v4l/by-id link
  StreamRequest request;
  int output_width_px = 0;  // the recording's image size; 0: the granted size
  int output_height_px = 0;
  // The part of the granted frame the recording keeps, before the crop/resize to the output size; 0 × 0: the
  // whole frame. The ZED 2's left eye in its side-by-side 1344 × 376 is {0, 0, 672, 376}.
  PixelRegion source_region;
  std::size_t ring_slots = 4;  // the latest frames kept (≥ 3)
  // A frame dequeued more than this after its capture time is late (the thread fell behind: the recording
  // may still use it, the count says the thread could not keep up). 0: two frame periods at the granted rate
  // (100 ms if the driver gives no rate).
  std::int64_t late_after_ns = 0;
  // The thread's poll timeout: a camera silent this long is counted in `timeouts` (not lost: UVC cameras
  // pause when re-negotiating exposure). Also bounds how long stop() can take if the wake-up were missed.
  std::int64_t poll_timeout_ns = 500'000'000;
};

enum class CaptureState { kIdle, kRunning, kLost, kStopped };

std::string_view capture_state_name(CaptureState s);

// Counters of one camera, readable from any thread while it runs.
struct CaptureCounters {
  std::int64_t frames = 0;         // converted and in the ring
  std::int64_t late = 0;           // of those, dequeued more than late_after_ns after capture
  std::int64_t sequence_gaps = 0;  // frames the driver dropped: jumps of v4l2_buffer.sequence, summed
  std::int64_t corrupt = 0;        // skipped: the driver's error flag, a short YUYV payload, a bad JPEG
  std::int64_t timeouts = 0;       // poll timeouts without a frame
  std::int64_t ring_full = 0;      // no ring slot free (readers held them all): frame dropped
  std::int64_t not_monotonic = 0;  // frames stamped at dequeue: the driver's clock was not CLOCK_MONOTONIC
};

class CameraCapture {
 public:
  // Opens and negotiates (V4l2Camera), allocates the ring. Throws std::runtime_error as V4l2Camera does, and
  // when source_region does not fit the granted frame.
  explicit CameraCapture(CaptureOptions options);
  ~CameraCapture();  // stops the thread
  CameraCapture(const CameraCapture&) = delete;
  CameraCapture& operator=(const CameraCapture&) = delete;

  // Starts streaming and the thread. Throws std::runtime_error if the driver refuses to stream.
  void start();
  // Wakes the thread and joins it (quick: it waits on an eventfd beside the camera). Idempotent.
  void stop();

  const GrantedStream& granted() const { return camera_->granted(); }
  const std::string& path() const { return options_.path; }
  const std::string& card() const { return camera_->card(); }
  const FrameRing& ring() const { return ring_; }
  // The matcher's bound for this camera: half a frame period (a frame farther from a sample than that has a
  // nearer neighbour, unless that one was dropped), at least 1 ms; 20 ms without a granted rate.
  std::int64_t max_offset_ns() const;

  CaptureState state() const { return state_.load(std::memory_order_acquire); }
  // When the thread saw the camera vanish (CLOCK_MONOTONIC ns); 0 unless state() == kLost.
  std::int64_t lost_at_ns() const { return lost_at_ns_.load(std::memory_order_acquire); }
  // Why (the call and errno text); valid once state() == kLost.
  std::string lost_reason() const;
  CaptureCounters counters() const;

 private:
  void run() noexcept;
  void handle_frame(const V4l2Frame& f) noexcept;

  CaptureOptions options_;
  std::unique_ptr<V4l2Camera> camera_;
  FrameDecoder decoder_;
  FrameRing ring_;
  std::vector<std::uint8_t> scratch_;  // the decoded granted-size RGB image, before crop/resize into the ring
  PixelRegion region_;                 // source_region, or the whole granted frame
  std::int64_t late_after_ns_ = 0;
  int wake_fd_ = -1;
  std::thread thread_;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;

  std::atomic<CaptureState> state_{CaptureState::kIdle};
  std::atomic<std::int64_t> lost_at_ns_{0};
  std::atomic<std::int64_t> frames_{0}, late_{0}, sequence_gaps_{0}, corrupt_{0}, timeouts_{0}, ring_full_{0},
      not_monotonic_{0};
};

}  // namespace airec::host::camera
