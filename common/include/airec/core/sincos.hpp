// sin and cos of one angle together, for the kinematics. The double instantiation is std::sin / std::cos,
// unchanged: the host's gravity is checked against KDL and MuJoCo to 1e-9 with it. The float one, which the
// Cortex-M4F runs every tick, is a polynomial with Cody-Waite range reduction: newlib's sinf + cosf cost
// about 60 instructions per joint (two range reductions, two kernels, two calls), this about 30
// (2026-12-12). Its error against the double std::sin / std::cos is 7.8e-8 (held to 1.2e-7) over |x| <= 8192
// rad (tests/unit/core/sincos_test.cpp); outside that range, and for NaN and infinities, it falls back to
// std::sin / std::cos.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

namespace airec::core {

namespace detail {

// The range where q * kPio2Hi_f below is exact (q needs at most 16 bits next to kPio2Hi_f's 8).
inline constexpr float kFastSinCosLimit_rad = 8192.0f;

inline void sincos_poly_f(float x_rad, float& s, float& c) {
  // pi/2 in three parts (cephes' DP1..DP3 doubled): x - q*pi/2 is then exact to float precision.
  constexpr float kTwoOverPi = 0.636619772367581343f;
  constexpr float kPio2Hi = 1.5703125f;
  constexpr float kPio2Mid = 4.837512969970703125e-4f;
  constexpr float kPio2Lo = 7.54978995489188216e-8f;
  // Nearest quadrant, rounding half away from zero (the M4 has no round-to-integer instruction).
  const float scaled = x_rad * kTwoOverPi;
  const auto q = static_cast<std::int32_t>(scaled + (scaled >= 0.0f ? 0.5f : -0.5f));
  const auto qf = static_cast<float>(q);
  const float r = ((x_rad - qf * kPio2Hi) - qf * kPio2Mid) - qf * kPio2Lo;  // in [-pi/4, pi/4] (about)
  const float z = r * r;
  // cephes sinf / cosf minimax polynomials on [-pi/4, pi/4].
  const float sr = ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * r + r;
  const float cr = ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z -
                   0.5f * z + 1.0f;
  switch (static_cast<std::uint32_t>(q) & 3u) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}

}  // namespace detail

// Always inlined: once a joint inside the chain's forward pass (kinematics.hpp), where GCC's size
// heuristics at -O2 called it out of line, 14 instructions a joint more on the M4 with s and c through
// memory (2026-12-17).
template <typename Scalar>
[[gnu::always_inline]] inline void sin_cos(Scalar x_rad, Scalar& s, Scalar& c) {
  if constexpr (std::is_same_v<Scalar, float>) {
    if (std::fabs(x_rad) <= detail::kFastSinCosLimit_rad) {  // false for NaN
      detail::sincos_poly_f(x_rad, s, c);
      return;
    }
  }
  s = std::sin(x_rad);
  c = std::cos(x_rad);
}

}  // namespace airec::core
