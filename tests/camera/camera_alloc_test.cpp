// Proof that the camera path allocates nothing once built (host/src/camera, docs/cameras.md "Memory"): what
// the capture thread does per YUYV frame (decode into the scratch image, take a ring slot, crop/resize into
// it, publish) and what the recorder's real-time producer does per sample (match and copy the nearest frame,
// the latest frame), 2000 times each on this thread, every operator new / malloc / calloc / realloc counted.
// The MJPEG decode is counted too and only reported: libjpeg-turbo takes its working memory from malloc for
// every JPEG (which is why decoding is the capture thread's, never the real-time thread's).
#include <turbojpeg.h>

#include <cstdio>
#include <vector>

#include "allocation_counter.hpp"
#include "camera/frame_decoder.hpp"
#include "camera/frame_ring.hpp"

int main() {
  using namespace airec::host::camera;
  if (!airec::test::allocation_counter_works()) {
    std::printf("FAIL: the allocation counter does not see allocations\n");
    return 1;
  }
  constexpr int kW = 640, kH = 480, kOutW = 320, kOutH = 240, kFrames = 2000;
  constexpr std::int64_t kPeriodNs = 33'333'333;
  // Built before counting, as CameraCapture's constructor does.
  FrameDecoder yuyv(PixelFormat::kYuyv, kW, kH, 2 * kW);
  FrameRing ring(4, kOutW, kOutH);
  std::vector<std::uint8_t> payload(static_cast<std::size_t>(kW * kH * 2));
  std::vector<std::uint8_t> scratch(yuyv.rgb_bytes()), sample_image(ring.frame_bytes());
  long matched = 0, refused = 0;
  const long allocations = airec::test::count_allocations_in([&] {
    for (int i = 0; i < kFrames; ++i) {
      for (std::size_t k = 0; k < payload.size(); k += 97) payload[k] = static_cast<std::uint8_t>(i + k);
      if (yuyv.decode(payload, scratch) != DecodeStatus::kOk) continue;
      const auto slot = ring.begin_write();
      if (slot.empty()) continue;
      crop_resize_rgb(scratch, kW, kH, slot, kOutW, kOutH);
      const std::int64_t t = i * kPeriodNs;
      ring.end_write(t, static_cast<std::uint32_t>(i));
      // A joint sample 5 ms after the frame, and one far from every frame.
      matched +=
          ring.copy_nearest(t + 5'000'000, kPeriodNs / 2, sample_image).status == MatchStatus::kMatched;
      refused +=
          ring.copy_nearest(t + 10 * kPeriodNs, kPeriodNs / 2, sample_image).status == MatchStatus::kTooFar;
      (void)ring.copy_latest(sample_image);
      // Refused payloads: short, cut.
      refused += yuyv.decode({payload.data(), payload.size() - 1}, scratch) == DecodeStatus::kShortPayload;
    }
  });
  std::printf(
      "camera path: %d YUYV frames decoded, resized and published, %ld samples matched, %ld refusals: %ld "
      "allocations\n",
      kFrames, matched, refused, allocations);
  int status = allocations == 0 && matched == kFrames && refused == 2 * kFrames ? 0 : 1;

  // MJPEG, for the record.
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(kW * kH * 3), 128);
  tjhandle tj = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long jpeg_size = 0;
  tjCompress2(tj, rgb.data(), kW, kW * 3, kH, TJPF_RGB, &jpeg, &jpeg_size, TJSAMP_422, 85, 0);
  FrameDecoder mjpeg(PixelFormat::kMjpeg, kW, kH, 0);
  int decoded = 0;
  const long mjpeg_allocations = airec::test::count_allocations_in([&] {
    for (int i = 0; i < 10; ++i) decoded += mjpeg.decode({jpeg, jpeg_size}, scratch) == DecodeStatus::kOk;
  });
  tjFree(jpeg);
  tjDestroy(tj);
  std::printf("MJPEG (libjpeg-turbo, for the record): %d of 10 decoded, %ld allocations inside the library\n",
              decoded, mjpeg_allocations);
  if (decoded != 10) status = 1;
  std::printf(status == 0 ? "ok: the camera path allocates nothing\n" : "FAIL\n");
  return status;
}
