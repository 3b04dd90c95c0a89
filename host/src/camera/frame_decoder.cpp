#include "camera/frame_decoder.hpp"

#include <turbojpeg.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace airec::host::camera {

std::string_view pixel_format_name(PixelFormat f) {
  return f == PixelFormat::kYuyv ? "YUYV" : "MJPEG";
}

std::string_view decode_status_name(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kShortPayload:
      return "short payload";
    case DecodeStatus::kBadJpeg:
      return "bad JPEG";
    case DecodeStatus::kWrongJpegSize:
      return "JPEG of another size";
    case DecodeStatus::kOutputTooSmall:
      return "output buffer too small";
    case DecodeStatus::kBadGeometry:
      return "impossible frame geometry";
  }
  return "?";
}

namespace {

std::uint8_t clamp_u8(int v) {
  return static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
}

}  // namespace

// BT.601 limited range: R = 1.164 (Y−16) + 1.596 (Cr−128), G = 1.164 (Y−16) − 0.392 (Cb−128) − 0.813
// (Cr−128), B = 1.164 (Y−16) + 2.017 (Cb−128); the coefficients × 256, rounded, and +128 to round the result.
Rgb ycbcr_to_rgb(std::uint8_t y, std::uint8_t cb, std::uint8_t cr) {
  const int c = 298 * (static_cast<int>(y) - 16);
  const int d = static_cast<int>(cb) - 128;
  const int e = static_cast<int>(cr) - 128;
  return Rgb{clamp_u8((c + 409 * e + 128) >> 8), clamp_u8((c - 100 * d - 208 * e + 128) >> 8),
             clamp_u8((c + 516 * d + 128) >> 8)};
}

DecodeStatus yuyv_to_rgb(std::span<const std::uint8_t> yuyv, int width_px, int height_px, int stride_bytes,
                         std::span<std::uint8_t> rgb) {
  // YUYV pairs pixels: V4L2 gives it even widths only.
  if (width_px <= 0 || height_px <= 0 || width_px % 2 != 0 || stride_bytes < 2 * width_px)
    return DecodeStatus::kBadGeometry;
  const std::size_t w = static_cast<std::size_t>(width_px);
  const std::size_t h = static_cast<std::size_t>(height_px);
  if (rgb.size() < w * h * 3) return DecodeStatus::kOutputTooSmall;
  // The last row needs only its pixels, not its padding.
  const std::size_t needed = static_cast<std::size_t>(stride_bytes) * (h - 1) + 2 * w;
  if (yuyv.size() < needed) return DecodeStatus::kShortPayload;
  for (std::size_t row = 0; row < h; ++row) {
    const std::uint8_t* in = yuyv.data() + row * static_cast<std::size_t>(stride_bytes);
    std::uint8_t* out = rgb.data() + row * w * 3;
    // A macropixel is two pixels sharing one Cb and one Cr: Y0 Cb Y1 Cr.
    for (std::size_t x = 0; x < w; x += 2) {
      const std::uint8_t* m = in + x * 2;
      const Rgb p0 = ycbcr_to_rgb(m[0], m[1], m[3]);
      const Rgb p1 = ycbcr_to_rgb(m[2], m[1], m[3]);
      std::uint8_t* o = out + x * 3;
      o[0] = p0.r, o[1] = p0.g, o[2] = p0.b;
      o[3] = p1.r, o[4] = p1.g, o[5] = p1.b;
    }
  }
  return DecodeStatus::kOk;
}

void crop_resize_rgb(std::span<const std::uint8_t> src, int src_width_px, int src_height_px,
                     std::span<std::uint8_t> dst, int dst_width_px, int dst_height_px) {
  crop_resize_rgb(src, src_width_px, src_height_px, PixelRegion{0, 0, src_width_px, src_height_px}, dst,
                  dst_width_px, dst_height_px);
}

bool region_fits(const PixelRegion& r, int width_px, int height_px) {
  return r.x_px >= 0 && r.y_px >= 0 && r.width_px > 0 && r.height_px > 0 && r.x_px <= width_px - r.width_px &&
         r.y_px <= height_px - r.height_px;
}

void crop_resize_rgb(std::span<const std::uint8_t> src, int src_width_px, int src_height_px,
                     const PixelRegion& region, std::span<std::uint8_t> dst, int dst_width_px,
                     int dst_height_px) {
  if (src_width_px <= 0 || src_height_px <= 0 || dst_width_px <= 0 || dst_height_px <= 0) return;
  if (!region_fits(region, src_width_px, src_height_px)) return;
  const std::size_t sw = static_cast<std::size_t>(src_width_px), sh = static_cast<std::size_t>(src_height_px);
  const std::size_t dw = static_cast<std::size_t>(dst_width_px), dh = static_cast<std::size_t>(dst_height_px);
  if (src.size() < sw * sh * 3 || dst.size() < dw * dh * 3) return;
  const std::size_t rw = static_cast<std::size_t>(region.width_px),
                    rh = static_cast<std::size_t>(region.height_px);
  const std::size_t rx = static_cast<std::size_t>(region.x_px), ry = static_cast<std::size_t>(region.y_px);
  if (rw == sw && rh == sh && sw == dw && sh == dh) {
    std::memcpy(dst.data(), src.data(), dw * dh * 3);
    return;
  }
  // The centred crop of the region with the target's aspect ratio: compare rw/rh with dw/dh without division.
  std::size_t crop_w = rw, crop_h = rh;
  if (rw * dh > dw * rh) {
    crop_w = std::max<std::size_t>(1, rh * dw / dh);  // region wider: trim the sides
  } else {
    crop_h = std::max<std::size_t>(1, rw * dh / dw);  // region taller: trim top and bottom
  }
  const std::size_t x0 = rx + (rw - crop_w) / 2, y0 = ry + (rh - crop_h) / 2;
  for (std::size_t y = 0; y < dh; ++y) {
    // The source pixel whose centre is nearest the target pixel's centre.
    const std::size_t sy = y0 + std::min(crop_h - 1, (2 * y + 1) * crop_h / (2 * dh));
    const std::uint8_t* in = src.data() + sy * sw * 3;
    std::uint8_t* out = dst.data() + y * dw * 3;
    for (std::size_t x = 0; x < dw; ++x) {
      const std::size_t sx = x0 + std::min(crop_w - 1, (2 * x + 1) * crop_w / (2 * dw));
      std::memcpy(out + x * 3, in + sx * 3, 3);
    }
  }
}

FrameDecoder::FrameDecoder(PixelFormat format, int width_px, int height_px, int stride_bytes)
    : format_(format), width_px_(width_px), height_px_(height_px), stride_bytes_(stride_bytes) {
  if (width_px <= 0 || height_px <= 0) throw std::runtime_error("frame decoder: no frame size");
  if (format_ == PixelFormat::kMjpeg) {
    turbojpeg_ = tjInitDecompress();
    if (turbojpeg_ == nullptr)
      throw std::runtime_error(std::string("frame decoder: TurboJPEG: ") + tjGetErrorStr2(nullptr));
  }
}

FrameDecoder::~FrameDecoder() {
  if (turbojpeg_ != nullptr) tjDestroy(turbojpeg_);
}

DecodeStatus FrameDecoder::decode(std::span<const std::uint8_t> payload, std::span<std::uint8_t> rgb) {
  if (rgb.size() < rgb_bytes()) return DecodeStatus::kOutputTooSmall;
  if (format_ == PixelFormat::kYuyv) return yuyv_to_rgb(payload, width_px_, height_px_, stride_bytes_, rgb);

  // TurboJPEG takes an unsigned long size and a non-const pointer in this (2.1) API; it does not write to it.
  auto* jpeg = const_cast<unsigned char*>(payload.data());
  const auto jpeg_bytes = static_cast<unsigned long>(payload.size());
  if (payload.size() < 4) return DecodeStatus::kBadJpeg;
  int w = 0, h = 0, subsampling = 0, colorspace = 0;
  if (tjDecompressHeader3(turbojpeg_, jpeg, jpeg_bytes, &w, &h, &subsampling, &colorspace) != 0)
    return DecodeStatus::kBadJpeg;
  // A header cut short is only a warning to libjpeg: the call succeeds without a size (2.1.5, seen in
  // MjpegDecode.RefusesCorruptTruncatedAndWrongSizedJpegs).
  if (w <= 0 || h <= 0) return DecodeStatus::kBadJpeg;
  if (w != width_px_ || h != height_px_) return DecodeStatus::kWrongJpegSize;
  // STOPONWARNING: a truncated JPEG or corrupt entropy data is a warning to libjpeg, which would hand back a
  // partly grey image; for a dataset that is a corrupt frame. LIMITSCANS: a progressive JPEG with hundreds of
  // scans (no camera sends one; a fuzzer does) is refused instead of taking seconds.
  if (tjDecompress2(turbojpeg_, jpeg, jpeg_bytes, rgb.data(), width_px_, width_px_ * 3, height_px_, TJPF_RGB,
                    TJFLAG_STOPONWARNING | TJFLAG_LIMITSCANS) != 0)
    return DecodeStatus::kBadJpeg;
  return DecodeStatus::kOk;
}

}  // namespace airec::host::camera
