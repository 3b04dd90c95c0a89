#include "camera/v4l2_camera.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace airec::host::camera {
namespace {

// ioctl restarted on EINTR (a signal to the process must not look like a device error).
int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ioctl(fd, request, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

std::int64_t monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string text_of(const __u8* bytes, std::size_t n) {
  std::size_t len = 0;
  while (len < n && bytes[len] != 0) ++len;
  return std::string(reinterpret_cast<const char*>(bytes), len);
}

std::runtime_error device_error(const std::string& path, const std::string& what, int err = 0) {
  std::string m = path + ": " + what;
  if (err != 0) m += std::string(" (") + std::strerror(err) + ")";
  return std::runtime_error(m);
}

// The capabilities of this node (device_caps when the driver fills it: a UVC camera has a capture node and a
// metadata node, and `capabilities` is the union of both).
std::uint32_t node_caps(const v4l2_capability& cap) {
  return (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
}

bool is_streaming_capture(std::uint32_t caps) {
  return (caps & V4L2_CAP_VIDEO_CAPTURE) && (caps & V4L2_CAP_STREAMING);
}

std::vector<double> frame_rates(int fd, std::uint32_t fourcc, int w, int h) {
  std::vector<double> rates;
  for (std::uint32_t i = 0;; ++i) {
    v4l2_frmivalenum iv{};
    iv.index = i;
    iv.pixel_format = fourcc;
    iv.width = static_cast<std::uint32_t>(w);
    iv.height = static_cast<std::uint32_t>(h);
    if (xioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv) != 0) break;
    if (iv.type != V4L2_FRMIVAL_TYPE_DISCRETE) break;  // a continuous range: no list to print
    if (iv.discrete.numerator != 0)
      rates.push_back(static_cast<double>(iv.discrete.denominator) / iv.discrete.numerator);
  }
  return rates;
}

std::vector<FormatInfo> enumerate_formats(int fd) {
  std::vector<FormatInfo> formats;
  for (std::uint32_t i = 0;; ++i) {
    v4l2_fmtdesc d{};
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(fd, VIDIOC_ENUM_FMT, &d) != 0) break;
    FormatInfo f;
    f.fourcc = d.pixelformat;
    f.fourcc_text = fourcc_text(d.pixelformat);
    f.description = text_of(d.description, sizeof d.description);
    f.compressed = (d.flags & V4L2_FMT_FLAG_COMPRESSED) != 0;
    for (std::uint32_t k = 0;; ++k) {
      v4l2_frmsizeenum s{};
      s.index = k;
      s.pixel_format = d.pixelformat;
      if (xioctl(fd, VIDIOC_ENUM_FRAMESIZES, &s) != 0) break;
      FrameSizeInfo size;
      if (s.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        size.width_px = static_cast<int>(s.discrete.width);
        size.height_px = static_cast<int>(s.discrete.height);
        size.fps = frame_rates(fd, d.pixelformat, size.width_px, size.height_px);
        f.sizes.push_back(size);
      } else {
        size.stepwise = true;
        size.width_px = static_cast<int>(s.stepwise.min_width);
        size.height_px = static_cast<int>(s.stepwise.min_height);
        size.max_width_px = static_cast<int>(s.stepwise.max_width);
        size.max_height_px = static_cast<int>(s.stepwise.max_height);
        f.sizes.push_back(size);
        break;  // stepwise/continuous: one entry describes them all
      }
    }
    formats.push_back(std::move(f));
  }
  return formats;
}

}  // namespace

std::string fourcc_text(std::uint32_t fourcc) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xFF);
    s += (c >= 32 && c < 127) ? c : '.';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

DeviceInfo query_device(const std::string& path) {
  DeviceInfo info;
  info.path = path;
  const int fd = open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    info.error = std::strerror(errno);
    return info;
  }
  v4l2_capability cap{};
  if (xioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) {
    info.error = std::string("not a V4L2 device (") + std::strerror(errno) + ")";
    close(fd);
    return info;
  }
  info.card = text_of(cap.card, sizeof cap.card);
  info.driver = text_of(cap.driver, sizeof cap.driver);
  info.bus_info = text_of(cap.bus_info, sizeof cap.bus_info);
  info.capture = is_streaming_capture(node_caps(cap));
  if (info.capture) info.formats = enumerate_formats(fd);
  close(fd);
  return info;
}

std::vector<DeviceInfo> list_devices() {
  std::vector<std::pair<int, std::string>> nodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("video", 0) != 0 || name.size() == 5) continue;
    const std::string digits = name.substr(5);
    if (digits.find_first_not_of("0123456789") != std::string::npos) continue;
    nodes.emplace_back(std::stoi(digits), e.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  std::vector<DeviceInfo> out;
  for (const auto& n : nodes) out.push_back(query_device(n.second));
  return out;
}

std::vector<std::string> stable_names_of(const std::string& path) {
  std::vector<std::string> names;
  std::error_code ec;
  const auto target = std::filesystem::canonical(path, ec);
  if (ec) return names;
  for (const auto& e : std::filesystem::directory_iterator("/dev/v4l/by-id", ec)) {
    std::error_code ec2;
    if (std::filesystem::canonical(e.path(), ec2) == target && !ec2) names.push_back(e.path().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

V4l2Camera::V4l2Camera(std::string path, const StreamRequest& request) : path_(std::move(path)) {
  // Non-blocking: DQBUF returns EAGAIN instead of sleeping, so the only wait is poll with its timeout.
  fd_ = open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw device_error(path_, "cannot open", errno);
  try {
    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) != 0) throw device_error(path_, "not a V4L2 device", errno);
    card_ = text_of(cap.card, sizeof cap.card);
    const std::uint32_t caps = node_caps(cap);
    if (!is_streaming_capture(caps)) {
      throw device_error(path_, "not a single-planar video capture device with streaming I/O (" + card_ +
                                    "; a UVC camera's second node is its metadata node)");
    }
    negotiate(request);
    map_buffers(request.buffer_count);
  } catch (...) {
    for (const Mapping& m : buffers_) munmap(m.start, m.length);
    close(fd_);
    throw;
  }
}

V4l2Camera::~V4l2Camera() {
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);  // fails with ENODEV on a vanished device: nothing to stop then
  }
  for (const Mapping& m : buffers_) munmap(m.start, m.length);
  if (fd_ >= 0) close(fd_);
}

void V4l2Camera::negotiate(const StreamRequest& request) {
  const std::vector<FormatInfo> offered = enumerate_formats(fd_);
  const auto offers = [&](std::uint32_t fourcc) {
    return std::any_of(offered.begin(), offered.end(),
                       [&](const FormatInfo& f) { return f.fourcc == fourcc; });
  };
  std::string offered_text;
  for (const auto& f : offered) offered_text += (offered_text.empty() ? "" : ", ") + f.fourcc_text;
  if (offered_text.empty()) offered_text = "none";

  std::uint32_t fourcc = 0;
  switch (request.format) {
    case FormatChoice::kYuyv:
      if (!offers(V4L2_PIX_FMT_YUYV))
        throw device_error(path_, "does not offer YUYV; it offers: " + offered_text);
      fourcc = V4L2_PIX_FMT_YUYV;
      break;
    case FormatChoice::kMjpeg:
      if (!offers(V4L2_PIX_FMT_MJPEG))
        throw device_error(path_, "does not offer MJPEG; it offers: " + offered_text);
      fourcc = V4L2_PIX_FMT_MJPEG;
      break;
    case FormatChoice::kAny:
      if (offers(V4L2_PIX_FMT_YUYV)) {
        fourcc = V4L2_PIX_FMT_YUYV;
      } else if (offers(V4L2_PIX_FMT_MJPEG)) {
        fourcc = V4L2_PIX_FMT_MJPEG;
      } else {
        throw device_error(
            path_, "offers neither YUYV nor MJPEG, the formats airec decodes; it offers: " + offered_text);
      }
      break;
  }

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<std::uint32_t>(request.width_px);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(request.height_px);
  fmt.fmt.pix.pixelformat = fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) != 0) throw device_error(path_, "VIDIOC_S_FMT refused", errno);
  // The driver may answer with another format than asked (S_FMT never fails for that): check.
  if (fmt.fmt.pix.pixelformat != fourcc) {
    throw device_error(path_, "asked for " + fourcc_text(fourcc) + ", the driver set " +
                                  fourcc_text(fmt.fmt.pix.pixelformat));
  }
  granted_.format = fourcc == V4L2_PIX_FMT_YUYV ? PixelFormat::kYuyv : PixelFormat::kMjpeg;
  granted_.width_px = static_cast<int>(fmt.fmt.pix.width);
  granted_.height_px = static_cast<int>(fmt.fmt.pix.height);
  granted_.image_bytes = fmt.fmt.pix.sizeimage;
  if (granted_.format == PixelFormat::kYuyv) {
    granted_.stride_bytes = std::max(static_cast<int>(fmt.fmt.pix.bytesperline), 2 * granted_.width_px);
  }
  if (granted_.width_px <= 0 || granted_.height_px <= 0)
    throw device_error(path_, "the driver granted no size");

  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    if (request.fps > 0) {
      parm.parm.capture.timeperframe.numerator = 1;
      parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(request.fps);
      xioctl(fd_, VIDIOC_S_PARM, &parm);  // the driver picks its nearest rate; read back below
      xioctl(fd_, VIDIOC_G_PARM, &parm);
    }
    const v4l2_fract& t = parm.parm.capture.timeperframe;
    if (t.numerator != 0) granted_.fps = static_cast<double>(t.denominator) / t.numerator;
  }
}

void V4l2Camera::map_buffers(int count) {
  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(std::max(2, count));
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) != 0) throw device_error(path_, "no mmap streaming buffers", errno);
  if (req.count < 2) throw device_error(path_, "the driver granted fewer than 2 buffers");
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &b) != 0) throw device_error(path_, "VIDIOC_QUERYBUF", errno);
    void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (p == MAP_FAILED) throw device_error(path_, "mmap of a buffer", errno);
    buffers_.push_back(Mapping{p, b.length});
  }
  granted_.buffer_count = static_cast<int>(req.count);
}

void V4l2Camera::start_streaming() {
  for (std::uint32_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) throw device_error(path_, "VIDIOC_QBUF", errno);
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) != 0) throw device_error(path_, "VIDIOC_STREAMON", errno);
  streaming_ = true;
}

WaitResult V4l2Camera::lost(const char* call, int err) {
  std::snprintf(lost_reason_, sizeof lost_reason_, "%s: %s", call,
                err != 0 ? std::strerror(err) : "POLLERR/POLLHUP");
  return WaitResult::kLost;
}

WaitResult V4l2Camera::wait_frame(std::int64_t timeout_ns, V4l2Frame& frame, int wake_fd) {
  if (lost_reason_[0] != 0) return WaitResult::kLost;
  pollfd fds[2] = {{fd_, POLLIN, 0}, {wake_fd, POLLIN, 0}};
  const nfds_t n = wake_fd >= 0 ? 2 : 1;
  const std::int64_t deadline_ns = monotonic_now_ns() + timeout_ns;
  for (;;) {
    const std::int64_t left_ns = deadline_ns - monotonic_now_ns();
    if (left_ns <= 0) return WaitResult::kTimeout;
    timespec ts{static_cast<time_t>(left_ns / 1'000'000'000), static_cast<long>(left_ns % 1'000'000'000)};
    const int r = ppoll(fds, n, &ts, nullptr);
    if (r < 0) {
      if (errno == EINTR) continue;
      return lost("poll", errno);
    }
    if (r == 0) return WaitResult::kTimeout;
    if (n == 2 && (fds[1].revents & POLLIN)) return WaitResult::kWoken;
    if (fds[0].revents & POLLNVAL) return lost("poll", EBADF);
    // POLLERR on a V4L2 node: the device was unregistered (unplug, unbind), or streaming stopped under us.
    // Try DQBUF anyway: it says which (ENODEV) and a frame still queued is not thrown away.
    if (fds[0].revents & (POLLIN | POLLERR | POLLHUP)) break;
  }
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
    const int err = errno;
    if (err == EAGAIN) {
      // Readable but empty: after POLLERR that is a device that stopped; otherwise a spurious wake-up.
      if (fds[0].revents & (POLLERR | POLLHUP)) return lost("poll", 0);
      return WaitResult::kTimeout;
    }
    return lost("VIDIOC_DQBUF", err);  // ENODEV (unplugged), EIO (USB error), EPIPE (stream stopped)
  }
  if (b.index >= buffers_.size()) return lost("VIDIOC_DQBUF", EINVAL);
  frame.index = b.index;
  frame.sequence = b.sequence;
  const std::uint32_t used =
      std::min<std::uint32_t>(b.bytesused, static_cast<std::uint32_t>(buffers_[b.index].length));
  frame.payload = {static_cast<const std::uint8_t*>(buffers_[b.index].start), used};
  frame.driver_error = (b.flags & V4L2_BUF_FLAG_ERROR) != 0;
  // The kernel's stamp is on CLOCK_MONOTONIC only when it says so; UVC and vivid say so. Any other clock
  // (UNKNOWN, COPY from an output device) cannot be compared with the joint samples: stamp it ourselves.
  if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
    frame.timestamp_ns = static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000'000 +
                         static_cast<std::int64_t>(b.timestamp.tv_usec) * 1000;
    frame.driver_timestamp = true;
  } else {
    frame.timestamp_ns = monotonic_now_ns();
    frame.driver_timestamp = false;
  }
  return WaitResult::kFrame;
}

bool V4l2Camera::release(const V4l2Frame& frame) {
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = frame.index;
  if (xioctl(fd_, VIDIOC_QBUF, &b) != 0) {
    if (errno == ENODEV || errno == EIO) lost("VIDIOC_QBUF", errno);
    return false;
  }
  return true;
}

}  // namespace airec::host::camera
