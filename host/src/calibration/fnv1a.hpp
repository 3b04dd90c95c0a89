// FNV-1a 64 (Fowler-Noll-Vo: offset basis 14695981039346656037, prime 1099511628211), the calibration files'
// content hashes and fingerprints: a joint calibration's servos, a URDF chain's kinematics, a capture's pose
// set, the samples a fit came from. Not cryptographic: it tells an edited or mismatched file apart.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace airec::host {

inline constexpr std::uint64_t kFnv1aOffsetBasis = 14695981039346656037ull;

class Fnv1a64 {
 public:
  void byte(std::uint8_t b) {
    h_ ^= b;
    h_ *= 1099511628211ull;
  }
  void text(std::string_view s) {
    for (const char c : s) byte(static_cast<std::uint8_t>(c));
  }
  // v's 8 bytes, least significant first.
  void word(std::uint64_t v) {
    for (int b = 0; b < 8; ++b) byte(static_cast<std::uint8_t>(v >> (8 * b)));
  }
  std::uint64_t value() const { return h_; }
  // 16 lowercase hex digits.
  std::string hex() const {
    char out[17];
    std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h_));
    return out;
  }

 private:
  std::uint64_t h_ = kFnv1aOffsetBasis;
};

}  // namespace airec::host
