// A main() for camera_frame_fuzz.cpp without libFuzzer: YUYV payloads of every length around a whole frame's
// (the boundary the decoder must get exactly right), JPEGs the target encodes and damages itself, raw noise
// as MJPEG. Arguments: [inputs (default 20000)] [seed]; further arguments are files replayed first (crash
// files libFuzzer wrote).
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

#include "fuzz_harness.hpp"

int main(int argc, char** argv) {
  for (int i = 3; i < argc; ++i) {
    std::ifstream file(argv[i], std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(file)),
                                          std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    std::printf("ran %s (%zu bytes)\n", argv[i], bytes.size());
  }
  const long inputs = airec::fuzz::input_count(argc, argv, 20000);
  airec::fuzz::Xorshift64 rng(airec::fuzz::seed_argument(argc, argv, 0x5EED0CA3ull));
  long yuyv = 0, encoded = 0, noise = 0;
  for (long i = 0; i < inputs; ++i) {
    std::vector<std::uint8_t> in(4);
    for (auto& b : in) b = rng.byte();
    const int kind = static_cast<int>(rng.below(3));
    in[0] = static_cast<std::uint8_t>(kind == 0 ? 0 : (kind == 1 ? 3 : 1));
    const std::size_t w = 2 * (1 + in[1] % 32), h = 1 + in[2] % 32, stride = 2 * w + 2 * (in[3] % 4);
    std::size_t n = 0;
    if (kind == 0) {  // YUYV: a whole frame's bytes, give or take a few
      const std::size_t needed = stride * (h - 1) + 2 * w;
      n = needed + rng.below(7) - 3 + (rng.below(8) == 0 ? rng.below(needed + 1) : 0);
      if (n > 4 * needed) n = needed;
      ++yuyv;
    } else if (kind == 1) {  // pixels to encode, then damage bytes
      n = 22 + rng.below(200);
      ++encoded;
    } else {  // noise that starts like a JPEG half the time
      n = rng.below(600);
      ++noise;
    }
    for (std::size_t k = 0; k < n; ++k) in.push_back(rng.byte());
    if (kind == 1 && rng.below(2) == 0) in[4 + 20] = 255;  // half the JPEGs stay whole
    if (kind == 2 && n >= 2 && rng.below(2) == 0) in[4] = 0xFF, in[5] = 0xD8;
    LLVMFuzzerTestOneInput(in.data(), in.size());
  }
  std::printf(
      "camera_frame_fuzz: %ld inputs (%ld YUYV, %ld encoded JPEGs damaged, %ld noise), all invariants held\n",
      inputs, yuyv, encoded, noise);
  return 0;
}
