// camera_probe: the capture module (host/src/camera, CameraCapture exactly as the bridge will run it) on
// vivid, the kernel's virtual camera, in the VM (tests/vm/scripts/camera.sh). Two cameras capture at once;
// then the first is unplugged, and the second must go on:
//
//   camera_probe --device /dev/video0 --device /dev/video1 [--frames 20] [--after 15]
//                [--unplug control|unbind:/sys/bus/platform/drivers/vivid/unbind=vivid.0]
//
// Checks, each printed as "camera_probe: PASS|FAIL what": before the unplug, every camera delivers frames
// whose kernel timestamps are CLOCK_MONOTONIC (within this process's own clock readings), strictly
// increasing and spaced at the granted rate (mean within 10 %), whose images differ (vivid's pattern moves),
// converted to the recording's 240 x 320; the matcher given a frame's time + 3 ms returns that frame.
// The unplug: `control` presses vivid's "Disconnect" control of the first camera (vivid's emulation of a USB
// disconnect: the node is unregistered for its open handles, ENODEV/POLLERR, as uvcvideo does on unplug; it
// touches that instance only); `unbind:FILE=NAME` writes NAME to FILE (the driver unbinds: every instance of
// it vanishes). Then: the unplugged camera is lost within 2 s with a time after the unplug and a reason;
// its last frame is still in the ring, byte for byte as copied before; the others (with `control`) capture
// --after more frames and are still running; stop() returns at once for all. Exit 0 if every check passed.
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "camera/camera_capture.hpp"

using namespace airec::host::camera;

namespace {

int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("camera_probe: %s %s\n", ok ? "PASS" : "FAIL", what.c_str());
  if (!ok) ++failures;
}

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::uint64_t digest(const std::vector<std::uint8_t>& rgb) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::uint8_t b : rgb) h = (h ^ b) * 1099511628211ull;
  return h;
}

struct Seen {
  std::uint32_t sequence;
  std::int64_t timestamp_ns;
  std::uint64_t digest;
};

// Takes every frame of `cam` not taken yet (oldest first) into `seen`.
void collect(const CameraCapture& cam, std::vector<Seen>& seen, std::vector<std::uint8_t>& image) {
  std::vector<FrameStamp> stamps(cam.ring().slot_count());
  cam.ring().stamps(stamps);
  for (;;) {
    std::size_t pick = stamps.size();
    for (std::size_t i = 0; i < stamps.size(); ++i) {
      if (!stamps[i].valid || (!seen.empty() && stamps[i].sequence <= seen.back().sequence)) continue;
      if (pick == stamps.size() || stamps[i].sequence < stamps[pick].sequence) pick = i;
    }
    if (pick == stamps.size()) return;
    if (cam.ring().copy_frame(pick, stamps[pick].sequence, image))
      seen.push_back(Seen{stamps[pick].sequence, stamps[pick].timestamp_ns, digest(image)});
    stamps[pick].valid = false;
  }
}

// Presses vivid's "Disconnect" button control (found by name: its id is vivid's private one).
bool press_disconnect(const std::string& path) {
  const int fd = open(path.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return false;
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  bool done = false;
  while (ioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    if (std::strcmp(reinterpret_cast<const char*>(q.name), "Disconnect") == 0) {
      v4l2_control c{};
      c.id = q.id;
      c.value = 1;
      done = ioctl(fd, VIDIOC_S_CTRL, &c) == 0;
      if (!done) std::printf("camera_probe: VIDIOC_S_CTRL Disconnect: %s\n", std::strerror(errno));
      break;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  close(fd);
  return done;
}

bool write_file(const std::string& file, const std::string& text) {
  const int fd = open(file.c_str(), O_WRONLY);
  if (fd < 0) return false;
  const bool ok = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  close(fd);
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> devices;
  int frames_before = 20, frames_after = 15;
  std::string unplug = "control";
  // --disconnect PATH: only press vivid's Disconnect on PATH (another process streams it: the bridge).
  if (argc == 3 && std::string(argv[1]) == "--disconnect") {
    const bool pressed = press_disconnect(argv[2]);
    std::printf("camera_probe: Disconnect on %s: %s\n", argv[2], pressed ? "pressed" : "FAILED");
    return pressed ? 0 : 1;
  }
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--device")
      devices.push_back(argv[i + 1]);
    else if (a == "--frames")
      frames_before = std::atoi(argv[i + 1]);
    else if (a == "--after")
      frames_after = std::atoi(argv[i + 1]);
    else if (a == "--unplug")
      unplug = argv[i + 1];
    else {
      std::fprintf(stderr, "camera_probe: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (devices.empty()) {
    std::fprintf(stderr, "camera_probe: no --device\n");
    return 2;
  }

  const std::int64_t start_ns = now_ns();
  std::vector<std::unique_ptr<CameraCapture>> cams;
  for (const std::string& d : devices) {
    CaptureOptions o;
    o.path = d;
    o.request = StreamRequest{640, 480, 30, FormatChoice::kYuyv, 4};
    o.output_width_px = 320;  // the recording's default 240 x 320: the crop/resize path
    o.output_height_px = 240;
    try {
      cams.push_back(std::make_unique<CameraCapture>(o));
    } catch (const std::exception& e) {
      check(false, std::string("open ") + e.what());
      return 1;
    }
    const GrantedStream& g = cams.back()->granted();
    std::printf("camera_probe: %s granted %s %dx%d at %g fps, %d buffers\n", d.c_str(),
                std::string(pixel_format_name(g.format)).c_str(), g.width_px, g.height_px, g.fps,
                g.buffer_count);
  }
  for (auto& c : cams) c->start();

  std::vector<std::vector<Seen>> seen(cams.size());
  std::vector<std::uint8_t> image(cams[0]->ring().frame_bytes());
  const auto all_have = [&](std::size_t from, int n, std::vector<std::size_t> base) {
    for (std::size_t i = from; i < cams.size(); ++i)
      if (seen[i].size() < base[i] + static_cast<std::size_t>(n)) return false;
    return true;
  };
  const std::vector<std::size_t> zero(cams.size(), 0);
  std::int64_t deadline_ns = now_ns() + 20'000'000'000;
  while (!all_have(0, frames_before, zero) && now_ns() < deadline_ns) {
    for (std::size_t i = 0; i < cams.size(); ++i) collect(*cams[i], seen[i], image);
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  const std::int64_t before_unplug_ns = now_ns();

  for (std::size_t i = 0; i < cams.size(); ++i) {
    const std::vector<Seen>& s = seen[i];
    const std::string name = devices[i];
    check(s.size() >= static_cast<std::size_t>(frames_before), name + ": " + std::to_string(s.size()) +
                                                                   " frames before the unplug (want " +
                                                                   std::to_string(frames_before) + ")");
    if (s.size() < 2) continue;
    bool increasing = true, inside = true;
    std::size_t distinct = 0;
    // vivid stamps a frame with the end of its frame period as scheduled, and hands it over up to a period
    // before that (seen in this VM, 2026-12-22: the newest frame 12-28 ms "ahead" at 25 fps); a UVC camera's
    // stamps are from before the dequeue. So: after the start, and at most one period past now.
    const std::int64_t period_ns =
        cams[i]->granted().fps > 0 ? static_cast<std::int64_t>(1e9 / cams[i]->granted().fps) : 100'000'000;
    for (std::size_t k = 0; k < s.size(); ++k) {
      inside = inside && s[k].timestamp_ns > start_ns && s[k].timestamp_ns < before_unplug_ns + period_ns;
      if (k == 0) continue;
      increasing =
          increasing && s[k].timestamp_ns > s[k - 1].timestamp_ns && s[k].sequence > s[k - 1].sequence;
      distinct += s[k].digest != s[k - 1].digest;
    }
    const double fps = cams[i]->granted().fps;
    // Mean interval per sequence step, so a frame the driver dropped does not count as a slow frame.
    const double mean_ms = static_cast<double>(s.back().timestamp_ns - s.front().timestamp_ns) / 1e6 /
                           static_cast<double>(s.back().sequence - s.front().sequence);
    char line[200];
    std::snprintf(line, sizeof line, ": mean interval %.2f ms per frame, granted %g fps = %.2f ms", mean_ms,
                  fps, fps > 0 ? 1000.0 / fps : 0.0);
    check(increasing, name + ": timestamps and sequence numbers strictly increasing");
    check(inside, name + ": timestamps on CLOCK_MONOTONIC (first " +
                      std::to_string((s.front().timestamp_ns - start_ns) / 1'000'000) +
                      " ms after the probe's start, last " +
                      std::to_string((s.back().timestamp_ns - before_unplug_ns) / 1'000'000) +
                      " ms after now, within a frame period)");
    check(fps > 0 && mean_ms > 0.9 * 1000.0 / fps && mean_ms < 1.1 * 1000.0 / fps, name + line);
    check(distinct + 1 >= s.size() / 2, name + ": " + std::to_string(distinct) + " of " +
                                            std::to_string(s.size() - 1) +
                                            " frames differ from the one before");
    const CaptureCounters k = cams[i]->counters();
    std::printf(
        "camera_probe: %s frames=%lld gaps=%lld corrupt=%lld late=%lld timeouts=%lld ring_full=%lld\n",
        name.c_str(), static_cast<long long>(k.frames), static_cast<long long>(k.sequence_gaps),
        static_cast<long long>(k.corrupt), static_cast<long long>(k.late), static_cast<long long>(k.timeouts),
        static_cast<long long>(k.ring_full));
    check(k.not_monotonic == 0 && k.corrupt == 0,
          name + ": no corrupt frame, every stamp the driver's monotonic one");
  }
  // The matcher on live frames: a joint sample 3 ms after the newest frame matches it, offset −3 ms.
  {
    std::vector<FrameStamp> stamps(cams[0]->ring().slot_count());
    cams[0]->ring().stamps(stamps);
    const FrameMatch latest = match_nearest_frame(stamps, now_ns(), INT64_MAX);
    const FrameMatch m =
        cams[0]->ring().copy_nearest(latest.timestamp_ns + 3'000'000, cams[0]->max_offset_ns(), image);
    check(m.status == MatchStatus::kMatched && m.sequence == latest.sequence && m.offset_ns == -3'000'000,
          "the matcher pairs a sample 3 ms after a frame with that frame (offset " +
              std::to_string(m.offset_ns) + " ns)");
  }

  // The first camera's last frame as taken before the unplug: the ring must still hold it intact.
  collect(*cams[0], seen[0], image);
  const Seen last_before = seen[0].back();
  const std::int64_t unplug_ns = now_ns();
  bool unplugged = false;
  if (unplug == "control") {
    unplugged = press_disconnect(devices[0]);
  } else if (unplug.rfind("unbind:", 0) == 0) {
    const std::string spec = unplug.substr(7);
    const std::size_t eq = spec.find('=');
    unplugged = eq != std::string::npos && write_file(spec.substr(0, eq), spec.substr(eq + 1));
  }
  const std::int64_t unplugged_ns = now_ns();
  check(unplugged, "unplug (" + unplug + ") of " + devices[0] + " done in " +
                       std::to_string((unplugged_ns - unplug_ns) / 1'000'000) + " ms");
  const std::size_t vanishing = unplug == "control" ? 1 : cams.size();  // unbind takes every instance
  deadline_ns = now_ns() + 2'000'000'000;
  const auto lost_count = [&] {
    std::size_t n = 0;
    for (std::size_t i = 0; i < vanishing; ++i) n += cams[i]->state() == CaptureState::kLost;
    return n;
  };
  while (lost_count() < vanishing && now_ns() < deadline_ns)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  for (std::size_t i = 0; i < vanishing; ++i) {
    const CameraCapture& c = *cams[i];
    const bool lost = c.state() == CaptureState::kLost;
    check(lost,
          devices[i] + ": lost after the unplug (state " + std::string(capture_state_name(c.state())) + ")");
    if (!lost) continue;
    check(c.lost_at_ns() >= unplug_ns && c.lost_at_ns() < unplug_ns + 2'000'000'000,
          devices[i] + ": lost " + std::to_string((c.lost_at_ns() - unplug_ns) / 1'000'000) +
              " ms after the unplug began: " + c.lost_reason());
  }
  // The frames from before the unplug are intact: the one taken last is still there, the same bytes.
  std::vector<FrameStamp> stamps(cams[0]->ring().slot_count());
  cams[0]->ring().stamps(stamps);
  bool intact = false;
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    if (stamps[i].valid && stamps[i].sequence == last_before.sequence &&
        cams[0]->ring().copy_frame(i, last_before.sequence, image))
      intact = digest(image) == last_before.digest;
  }
  check(intact, devices[0] + ": its last frame before the unplug (sequence " +
                    std::to_string(last_before.sequence) + ") is still in the ring, unchanged");
  const FrameMatch after = cams[0]->ring().copy_latest(image);
  check(after.status == MatchStatus::kMatched && after.timestamp_ns < unplugged_ns + 1'000'000'000,
        devices[0] + ": no frame after it was lost");

  if (vanishing < cams.size()) {
    std::vector<std::size_t> base(cams.size());
    for (std::size_t i = 0; i < cams.size(); ++i) base[i] = seen[i].size();
    deadline_ns = now_ns() + 10'000'000'000;
    while (!all_have(vanishing, frames_after, base) && now_ns() < deadline_ns) {
      for (std::size_t i = vanishing; i < cams.size(); ++i) collect(*cams[i], seen[i], image);
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
    }
    for (std::size_t i = vanishing; i < cams.size(); ++i) {
      const std::size_t more = seen[i].size() - base[i];
      check(more >= static_cast<std::size_t>(frames_after) && cams[i]->state() == CaptureState::kRunning,
            devices[i] + ": " + std::to_string(more) +
                " more frames after the other camera was lost, still " +
                std::string(capture_state_name(cams[i]->state())));
    }
  }

  for (std::size_t i = 0; i < cams.size(); ++i) {
    const std::int64_t t0 = now_ns();
    cams[i]->stop();
    const std::int64_t stop_ms = (now_ns() - t0) / 1'000'000;
    check(stop_ms < 1000, devices[i] + ": stop() returned in " + std::to_string(stop_ms) + " ms");
  }
  cams.clear();  // closes the devices (also the vanished ones) without throwing
  std::printf("camera_probe: %s (%d failed)\n", failures == 0 ? "all checks passed" : "FAILED", failures);
  return failures == 0 ? 0 : 1;
}
