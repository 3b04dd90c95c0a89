// Fuzz target: camera payloads into the frame decoders (host/src/camera/frame_decoder), the bytes a UVC
// camera or a damaged USB transfer can hand the capture thread. Input:
// [mode][width][height][padding][payload...]
//   mode bit 0: 0 YUYV, 1 MJPEG; bit 1 (MJPEG): the payload's bytes are first encoded as a JPEG of the frame
//   size by libjpeg-turbo, then damaged as the rest says (so the fuzzer reaches the decoder's deep paths
//   without a corpus); width 2..64 (even), height 1..32, YUYV row padding 0..6 bytes.
// Invariants: no crash, no read or write out of bounds (ASan); YUYV accepts exactly the payloads that hold a
// whole frame, and a refused one leaves the image untouched; an accepted payload writes every output byte
// the same way twice (decoded into buffers of two different fills: equal); the crop/resize to another size
// stays in bounds, from the whole frame or from any region (one that does not fit is refused).
#include <turbojpeg.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "camera/frame_decoder.hpp"
#include "fuzz_harness.hpp"

using namespace airec::host::camera;

namespace {

std::vector<std::uint8_t> encode_then_damage(const std::uint8_t* data, std::size_t size, int w, int h) {
  // Pixels from the input (repeated), a JPEG of w x h at a quality and subsampling the input picks.
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w * h * 3));
  for (std::size_t i = 0; i < rgb.size(); ++i)
    rgb[i] = size > 0 ? data[i % size] : static_cast<std::uint8_t>(i);
  const int quality = size > 0 ? 10 + data[0] % 90 : 75;
  static constexpr int kSampling[] = {TJSAMP_444, TJSAMP_422, TJSAMP_420, TJSAMP_GRAY};
  const int sampling = kSampling[size > 1 ? data[1] % 4 : 1];
  tjhandle tj = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long jpeg_size = 0;
  std::vector<std::uint8_t> out;
  if (tjCompress2(tj, rgb.data(), w, w * 3, h, TJPF_RGB, &jpeg, &jpeg_size, sampling, quality, 0) == 0)
    out.assign(jpeg, jpeg + jpeg_size);
  tjFree(jpeg);
  tjDestroy(tj);
  // Damage: pairs of (position, xor) bytes after the first two, then an optional cut.
  for (std::size_t i = 2; i + 1 < size && i < 2 + 2 * 8 && !out.empty(); i += 2)
    out[data[i] * out.size() / 256] ^= data[i + 1];
  if (size > 20 && !out.empty() && data[20] < 64) out.resize(out.size() * data[20] / 64);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  const bool mjpeg = data[0] & 1;
  const int w = 2 * (1 + data[1] % 32);
  const int h = 1 + data[2] % 32;
  const int stride = 2 * w + 2 * (data[3] % 4);
  const std::uint8_t* payload = data + 4;
  const std::size_t payload_size = size - 4;

  std::vector<std::uint8_t> bytes(payload, payload + payload_size);
  if (mjpeg && (data[0] & 2)) bytes = encode_then_damage(payload, payload_size, w, h);

  FrameDecoder decoder(mjpeg ? PixelFormat::kMjpeg : PixelFormat::kYuyv, w, h, stride);
  std::vector<std::uint8_t> zeros(decoder.rgb_bytes(), 0x00), ones(decoder.rgb_bytes(), 0xFF);
  const DecodeStatus a = decoder.decode(bytes, zeros);
  const DecodeStatus b = decoder.decode(bytes, ones);
  FUZZ_CHECK(a == b);
  if (!mjpeg) {
    const std::size_t needed =
        static_cast<std::size_t>(stride) * static_cast<std::size_t>(h - 1) + 2u * static_cast<std::size_t>(w);
    airec::fuzz::require((a == DecodeStatus::kOk) == (bytes.size() >= needed),
                         "YUYV accepts exactly the payloads holding a whole frame");
    if (a != DecodeStatus::kOk) {
      for (std::size_t i = 0; i < zeros.size(); ++i) FUZZ_CHECK(zeros[i] == 0x00 && ones[i] == 0xFF);
    }
  }
  if (a == DecodeStatus::kOk) {
    airec::fuzz::require(zeros == ones, "an accepted payload writes every output byte");
    // To a size the input picks (crop one way or the other, or scale up).
    const int dw = 1 + (payload_size > 0 ? payload[0] % 48 : 7),
              dh = 1 + (payload_size > 1 ? payload[1] % 48 : 5);
    std::vector<std::uint8_t> dst(static_cast<std::size_t>(dw * dh * 3));
    crop_resize_rgb(zeros, w, h, dst, dw, dh);
    // From a region the input picks (fitting or not: one that does not fit must be refused, not read past).
    if (payload_size > 5) {
      const PixelRegion r{payload[2] % 70 - 2, payload[3] % 40 - 2, payload[4] % 70, payload[5] % 40};
      crop_resize_rgb(zeros, w, h, r, dst, dw, dh);
    }
  }
  return 0;
}
