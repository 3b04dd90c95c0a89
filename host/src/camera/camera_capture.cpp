#include "camera/camera_capture.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace airec::host::camera {
namespace {

std::int64_t monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

int output_or_granted(int requested, int granted) {
  return requested > 0 ? requested : granted;
}

}  // namespace

std::string_view capture_state_name(CaptureState s) {
  switch (s) {
    case CaptureState::kIdle:
      return "idle";
    case CaptureState::kRunning:
      return "running";
    case CaptureState::kLost:
      return "lost";
    case CaptureState::kStopped:
      return "stopped";
  }
  return "?";
}

CameraCapture::CameraCapture(CaptureOptions options)
    : options_(std::move(options)),
      camera_(std::make_unique<V4l2Camera>(options_.path, options_.request)),
      decoder_(camera_->granted().format, camera_->granted().width_px, camera_->granted().height_px,
               camera_->granted().stride_bytes),
      ring_(options_.ring_slots, output_or_granted(options_.output_width_px, camera_->granted().width_px),
            output_or_granted(options_.output_height_px, camera_->granted().height_px)) {
  const GrantedStream& g = camera_->granted();
  scratch_.assign(decoder_.rgb_bytes(), 0);
  region_ = options_.source_region;
  if (region_.width_px == 0 && region_.height_px == 0) region_ = PixelRegion{0, 0, g.width_px, g.height_px};
  if (!region_fits(region_, g.width_px, g.height_px)) {
    throw std::runtime_error(options_.path + ": the source region " + std::to_string(region_.width_px) + "x" +
                             std::to_string(region_.height_px) + "+" + std::to_string(region_.x_px) + "+" +
                             std::to_string(region_.y_px) + " does not fit the granted " +
                             std::to_string(g.width_px) + "x" + std::to_string(g.height_px));
  }
  late_after_ns_ = options_.late_after_ns > 0 ? options_.late_after_ns
                   : g.fps > 0                ? static_cast<std::int64_t>(2e9 / g.fps)
                                              : 100'000'000;
  wake_fd_ = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake_fd_ < 0) throw std::runtime_error(std::string("camera capture: eventfd: ") + std::strerror(errno));
}

CameraCapture::~CameraCapture() {
  stop();
  if (wake_fd_ >= 0) close(wake_fd_);
}

std::int64_t CameraCapture::max_offset_ns() const {
  const double fps = camera_->granted().fps;
  if (fps <= 0) return 20'000'000;
  return std::max<std::int64_t>(1'000'000, static_cast<std::int64_t>(0.5e9 / fps));
}

void CameraCapture::start() {
  if (thread_.joinable() || state() != CaptureState::kIdle) return;
  camera_->start_streaming();
  state_.store(CaptureState::kRunning, std::memory_order_release);
  thread_ = std::thread([this] { run(); });
}

void CameraCapture::stop() {
  if (!thread_.joinable()) return;
  const std::uint64_t one = 1;
  // A failed write (cannot happen on a fresh eventfd) leaves the poll timeout to end the thread.
  [[maybe_unused]] const ssize_t w = write(wake_fd_, &one, sizeof one);
  thread_.join();
  CaptureState expected = CaptureState::kRunning;
  state_.compare_exchange_strong(expected, CaptureState::kStopped);
}

std::string CameraCapture::lost_reason() const {
  return state() == CaptureState::kLost ? std::string(camera_->lost_reason()) : std::string();
}

CaptureCounters CameraCapture::counters() const {
  CaptureCounters c;
  c.frames = frames_.load(std::memory_order_relaxed);
  c.late = late_.load(std::memory_order_relaxed);
  c.sequence_gaps = sequence_gaps_.load(std::memory_order_relaxed);
  c.corrupt = corrupt_.load(std::memory_order_relaxed);
  c.timeouts = timeouts_.load(std::memory_order_relaxed);
  c.ring_full = ring_full_.load(std::memory_order_relaxed);
  c.not_monotonic = not_monotonic_.load(std::memory_order_relaxed);
  return c;
}

void CameraCapture::handle_frame(const V4l2Frame& f) noexcept {
  // Gaps first: a corrupt frame still consumed its sequence number, so it is not also a gap.
  if (have_sequence_ && f.sequence != last_sequence_ + 1) {
    // A sequence going backwards is a driver restart, not drops; unsigned difference covers wrap-around.
    const std::uint32_t jump = f.sequence - last_sequence_ - 1;
    if (f.sequence > last_sequence_ || jump < (1u << 31))
      sequence_gaps_.fetch_add(jump, std::memory_order_relaxed);
  }
  have_sequence_ = true;
  last_sequence_ = f.sequence;
  if (!f.driver_timestamp) not_monotonic_.fetch_add(1, std::memory_order_relaxed);
  if (f.driver_error) {
    corrupt_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // Decode outside the ring: a payload refused halfway must not damage a frame a reader may still want, and
  // the slot stays locked only for the copy.
  if (decoder_.decode(f.payload, scratch_) != DecodeStatus::kOk) {
    corrupt_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::span<std::uint8_t> slot = ring_.begin_write();
  if (slot.empty()) {
    ring_full_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  crop_resize_rgb(scratch_, decoder_.width_px(), decoder_.height_px(), region_, slot, ring_.width_px(),
                  ring_.height_px());
  ring_.end_write(f.timestamp_ns, f.sequence);
  frames_.fetch_add(1, std::memory_order_relaxed);
  if (monotonic_now_ns() - f.timestamp_ns > late_after_ns_) late_.fetch_add(1, std::memory_order_relaxed);
}

void CameraCapture::run() noexcept {
  V4l2Frame f;
  for (;;) {
    const WaitResult r = camera_->wait_frame(options_.poll_timeout_ns, f, wake_fd_);
    if (r == WaitResult::kWoken) return;
    if (r == WaitResult::kTimeout) {
      timeouts_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    if (r == WaitResult::kFrame) {
      handle_frame(f);
      if (camera_->release(f)) continue;
      // QBUF failed: the device vanished between DQBUF and now; the next wait reports it as lost.
      if (camera_->wait_frame(0, f, -1) != WaitResult::kLost) continue;
    }
    lost_at_ns_.store(monotonic_now_ns(), std::memory_order_release);
    state_.store(CaptureState::kLost, std::memory_order_release);
    return;
  }
}

}  // namespace airec::host::camera
