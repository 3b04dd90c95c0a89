// The simulation's random numbers (bus faults, the Present Current reading's noise, the arm as built):
// splitmix64 (Steele, Lea, Flood 2014), exact and the same on every platform, as std's distributions are not,
// so a seed gives the same run everywhere. Internal to sim_hal.
#pragma once

#include <cstdint>

namespace airec::sim {

inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// [0, 1) from the top 53 bits.
inline double unit_interval(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

}  // namespace airec::sim
