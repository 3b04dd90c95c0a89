// What every fuzz target (tests/fuzz/*_fuzz.cpp) and its deterministic driver (*_driver*.cpp, the main() of
// the plain builds) share: the checks that end a run on a broken invariant, the drivers' command line and
// random numbers, and the driver of the CAN-frame targets. Header-only, so each target and driver stays one
// executable with no extra library.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include "airec/hal/can_frame.hpp"

// libFuzzer's entry point, defined by each target; the deterministic drivers call it.
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

// Aborts with the condition's text and place when an invariant does not hold: a crash under libFuzzer (which
// saves the input), a failed test under the deterministic driver. Unlike assert(), never compiled out.
#define FUZZ_CHECK(condition)                                                      \
  do {                                                                             \
    if (!(condition)) ::airec::fuzz::check_failed(#condition, __FILE__, __LINE__); \
  } while (0)

namespace airec::fuzz {

[[noreturn]] inline void check_failed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "fuzz check failed: %s (%s:%d)\n", condition, file, line);
  std::abort();
}

// FUZZ_CHECK with the invariant said in words instead of the condition's text.
inline void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant violated: %s\n", what);
    std::abort();
  }
}

// Byte-for-byte equality of two views (sizes included).
inline bool same_bytes(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

// The drivers' arguments: [inputs] [seed].
inline long input_count(int argc, char** argv, long default_inputs) {
  return argc > 1 ? std::strtol(argv[1], nullptr, 10) : default_inputs;
}
inline std::uint64_t seed_argument(int argc, char** argv, std::uint64_t default_seed) {
  return argc > 2 ? std::strtoull(argv[2], nullptr, 10) : default_seed;
}

// Marsaglia's xorshift64 (13, 7, 17): deterministic, so a driver's run is reproducible from its seed. A zero
// seed (which would stay zero) is replaced.
class Xorshift64 {
 public:
  explicit Xorshift64(std::uint64_t seed) : state_(seed != 0 ? seed : 0x9E3779B97F4A7C15ull) {}
  // The whole 64-bit state.
  std::uint64_t next_u64() {
    state_ ^= state_ << 13;
    state_ ^= state_ >> 7;
    state_ ^= state_ << 17;
    return state_;
  }
  // 32 bits from the middle of the state.
  std::uint32_t next() { return static_cast<std::uint32_t>(next_u64() >> 16); }
  // 0 .. bound-1 (0 for a bound of 0, without a draw).
  std::uint32_t below(std::size_t bound) {
    return bound == 0 ? 0 : next() % static_cast<std::uint32_t>(bound);
  }
  std::uint8_t byte() { return static_cast<std::uint8_t>(next()); }

 private:
  std::uint64_t state_;
};

// The CAN-frame targets' reading of their input: [id selector][flags][length][data...]. The id is
// ids[selector % ids.size()] (ids concentrated on the decoders' own, so their deep paths are reached); flags
// bit 0 is FD, bits 1 and 2 both set mean an extended id; the length is taken modulo 65 and need not be valid
// for the FD flag (the decoders must refuse that). False for an input shorter than the header.
inline bool can_frame_from_input(const std::uint8_t* data, std::size_t size,
                                 std::span<const std::uint32_t> ids, hal::CanFrame& f) {
  if (size < 3) return false;
  f = hal::CanFrame{};
  f.id = ids[data[0] % ids.size()];
  f.fd = data[1] & 1;
  f.extended = (data[1] & 6) == 6;
  f.length_bytes = static_cast<std::uint8_t>(data[2] % 65);
  const std::size_t n = size - 3 < f.data.size() ? size - 3 : f.data.size();
  for (std::size_t i = 0; i < n; ++i) f.data[i] = data[3 + i];
  return true;
}

// The driver of the CAN-frame targets (leader_link_fuzz, follower_link_fuzz), which read their input as
// [id selector][fd flag][length][64 data bytes]: input i is seed frame i % seeds.size() laid out that way
// with its selector (an index into the target's id table), then up to three random bytes changed, and one
// input in eight pure noise.
inline void run_can_frame_inputs(std::span<const hal::CanFrame> seeds,
                                 std::span<const std::uint8_t> selectors, long inputs, std::uint64_t seed) {
  Xorshift64 rng(seed);
  for (long i = 0; i < inputs; ++i) {
    const std::size_t k = static_cast<std::size_t>(i) % seeds.size();
    std::vector<std::uint8_t> in(3 + 64);
    in[0] = selectors[k];
    in[1] = seeds[k].fd ? 1 : 0;
    in[2] = seeds[k].length_bytes;
    for (std::size_t b = 0; b < 64; ++b) in[3 + b] = seeds[k].data[b];
    const int mutations = static_cast<int>(rng.next_u64() % 4);
    for (int m = 0; m < mutations; ++m) {
      // The value is drawn before the place, as the drivers did before they shared this.
      const auto value = static_cast<std::uint8_t>(rng.next_u64());
      in[rng.next_u64() % in.size()] = value;
    }
    if (rng.next_u64() % 8 == 0)
      for (auto& b : in) b = static_cast<std::uint8_t>(rng.next_u64());
    LLVMFuzzerTestOneInput(in.data(), in.size());
  }
}

// A CAN-frame target's main(): arguments [inputs (default 200000)] [seed (default `default_seed`)], the
// inputs run, and the line that says they held (a broken invariant has aborted before).
inline int can_frame_driver_main(int argc, char** argv, const char* target,
                                 std::span<const hal::CanFrame> seeds,
                                 std::span<const std::uint8_t> selectors, std::uint64_t default_seed) {
  const long inputs = input_count(argc, argv, 200000);
  run_can_frame_inputs(seeds, selectors, inputs, seed_argument(argc, argv, default_seed));
  std::printf("%s: %ld inputs, all invariants held\n", target, inputs);
  return 0;
}

}  // namespace airec::fuzz
