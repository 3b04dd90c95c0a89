// Little-endian field access and the common checks inside a CAN frame's data, shared by the link codecs
// (leader_link, follower_link). Bounds are the caller's: every message checks its length before reading
// fields.
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "airec/hal/can_frame.hpp"
#include "airec/link/leader_link.hpp"

namespace airec::link::wire {

// On a little-endian machine (the Cortex-M4, x86, ARM64) the field is copied as it is: one halfword or word
// store instead of two or four byte stores, ~80 instructions a LeaderState on the M4 (docs/firmware.md).
inline void put_u16(hal::CanFrame& f, int at, std::uint16_t v) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(&f.data[static_cast<std::size_t>(at)], &v, sizeof v);
  } else {
    f.data[static_cast<std::size_t>(at)] = static_cast<std::uint8_t>(v & 0xFF);
    f.data[static_cast<std::size_t>(at + 1)] = static_cast<std::uint8_t>(v >> 8);
  }
}
inline void put_u32(hal::CanFrame& f, int at, std::uint32_t v) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(&f.data[static_cast<std::size_t>(at)], &v, sizeof v);
  } else {
    for (int i = 0; i < 4; ++i)
      f.data[static_cast<std::size_t>(at + i)] = static_cast<std::uint8_t>(v >> (8 * i));
  }
}
inline std::uint16_t get_u16(const hal::CanFrame& f, int at) {
  return static_cast<std::uint16_t>(f.data[static_cast<std::size_t>(at)] |
                                    (f.data[static_cast<std::size_t>(at + 1)] << 8));
}
inline std::uint32_t get_u32(const hal::CanFrame& f, int at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(f.data[static_cast<std::size_t>(at + i)]) << (8 * i);
  return v;
}
inline std::int16_t get_i16(const hal::CanFrame& f, int at) {
  const std::uint16_t u = get_u16(f, at);
  return u >= 0x8000u ? static_cast<std::int16_t>(static_cast<int>(u) - 0x10000)
                      : static_cast<std::int16_t>(u);
}

// A fresh frame with id, format and length set and every data byte 0 (reserved bytes are 0 on the wire).
inline void start(hal::CanFrame& f, std::uint32_t id, bool fd, std::uint8_t length) {
  f = hal::CanFrame{};
  f.id = id;
  f.fd = fd;
  f.bit_rate_switch = fd;
  f.length_bytes = length;
}

// Every decoder's first check: a standard id, this message's id, its format (FD or classic) and length.
inline LinkStatus check(const hal::CanFrame& f, std::uint32_t id, bool fd, std::uint8_t length) {
  if (f.extended) return LinkStatus::kWrongFormat;
  if (f.id != id) return LinkStatus::kWrongId;
  if (f.fd != fd) return LinkStatus::kWrongFormat;
  if (f.length_bytes != length) return LinkStatus::kWrongLength;
  return LinkStatus::kOk;
}

// value / per_lsb rounded into int16; false if it does not fit or is not finite (never wraps).
inline bool to_i16(double value, double per_lsb, std::int16_t& out) {
  const double lsb = std::round(value / per_lsb);
  if (!(lsb >= -kI16MaxLsb && lsb <= kI16MaxLsb)) return false;
  out = static_cast<std::int16_t>(lsb);
  return true;
}

}  // namespace airec::link::wire
