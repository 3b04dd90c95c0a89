// Camera payloads → RGB24 images (H × W × 3, row-major, channel-last: the recorder's image layout,
// docs/dataset.md). Two payloads, the ones UVC cameras (the robot's ZED 2 and gripper fisheyes) send:
//   YUYV (V4L2_PIX_FMT_YUYV, 4:2:2 packed Y0 U Y1 V), converted here by our own integer BT.601 converter;
//   MJPEG (V4L2_PIX_FMT_MJPEG, one JPEG per frame), decoded by libjpeg-turbo's TurboJPEG API.
// A payload that cannot be a whole frame of the negotiated size (too short, a bad or truncated JPEG, a JPEG
// of another size) is refused with a reason and leaves no half-written promise: the caller skips and counts
// it.
//
// Memory: FrameDecoder creates its TurboJPEG handle when constructed; decode() allocates nothing of ours (it
// writes into the caller's buffer). libjpeg-turbo's decompressor takes its own working memory from malloc for
// each JPEG it decodes (its memory manager; the TurboJPEG API offers no way to hand it a pool), so the MJPEG
// path does allocate inside the library — which is why decoding runs on a capture thread, never on the
// real-time one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace airec::host::camera {

enum class PixelFormat { kYuyv, kMjpeg };

std::string_view pixel_format_name(PixelFormat f);  // "YUYV", "MJPEG"

enum class DecodeStatus {
  kOk,
  kShortPayload,    // fewer bytes than a whole frame of the negotiated size (YUYV)
  kBadJpeg,         // libjpeg-turbo refused the bytes, or warned (truncated, corrupt entropy data)
  kWrongJpegSize,   // a valid JPEG, but not of the negotiated width × height
  kOutputTooSmall,  // the caller's RGB buffer is smaller than H × W × 3 (a programming error, refused)
  kBadGeometry,     // no frame has this size: width or height ≤ 0, an odd YUYV width, a stride < 2 × width
};

std::string_view decode_status_name(DecodeStatus s);

// YUYV → RGB24 with BT.601 limited range (Y 16..235, Cb/Cr 16..240), the UVC default: integer fixed point,
// 8 fractional bits. `stride_bytes` is the driver's bytesperline (≥ 2 × width; rows may be padded).
// `yuyv` must hold stride_bytes × (height − 1) + 2 × width bytes; `rgb` width × height × 3.
DecodeStatus yuyv_to_rgb(std::span<const std::uint8_t> yuyv, int width_px, int height_px, int stride_bytes,
                         std::span<std::uint8_t> rgb);

// One YUYV macropixel's colour conversion, for tests and the converter itself.
struct Rgb {
  std::uint8_t r, g, b;
};
Rgb ycbcr_to_rgb(std::uint8_t y, std::uint8_t cb, std::uint8_t cr);

// Crop-and-scale from one RGB24 image to another size: the largest centred region of the source with the
// target's aspect ratio, sampled nearest-neighbour (no filtering: the datasets are 240 × 320 and the policy
// sees what the camera saw, only smaller; no colour is invented). Equal sizes copy.
void crop_resize_rgb(std::span<const std::uint8_t> src, int src_width_px, int src_height_px,
                     std::span<std::uint8_t> dst, int dst_width_px, int dst_height_px);

// A rectangle of a frame, in pixels. The ZED 2 sends both eyes side by side in one frame (e.g. 1344 × 376);
// the dataset's `head` is its left eye: the region {0, 0, 672, 376}.
struct PixelRegion {
  int x_px = 0, y_px = 0;
  int width_px = 0, height_px = 0;  // 0 × 0: the whole frame (CaptureOptions)
};
bool region_fits(const PixelRegion& r, int width_px, int height_px);
// The same, from `region` of the source only (the crop to the target's aspect ratio is centred in it). Does
// nothing if the region does not fit the source.
void crop_resize_rgb(std::span<const std::uint8_t> src, int src_width_px, int src_height_px,
                     const PixelRegion& region, std::span<std::uint8_t> dst, int dst_width_px,
                     int dst_height_px);

// The decoder of one negotiated stream: its format and size. Not thread-safe: one per capture thread.
class FrameDecoder {
 public:
  // Throws std::runtime_error if the TurboJPEG decompressor cannot be created (MJPEG only).
  FrameDecoder(PixelFormat format, int width_px, int height_px, int stride_bytes);
  ~FrameDecoder();
  FrameDecoder(const FrameDecoder&) = delete;
  FrameDecoder& operator=(const FrameDecoder&) = delete;

  // Decodes one payload into `rgb` (width × height × 3 bytes, the negotiated size).
  DecodeStatus decode(std::span<const std::uint8_t> payload, std::span<std::uint8_t> rgb);

  PixelFormat format() const { return format_; }
  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  std::size_t rgb_bytes() const { return static_cast<std::size_t>(width_px_) * height_px_ * 3; }

 private:
  PixelFormat format_;
  int width_px_;
  int height_px_;
  int stride_bytes_;
  void* turbojpeg_ = nullptr;  // tjhandle, MJPEG only
};

}  // namespace airec::host::camera
