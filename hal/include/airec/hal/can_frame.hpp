// A CAN or CAN FD frame as every backend passes it (SocketCAN, slcan, the in-memory bus, the MCU's FDCAN, the
// emulated board's UART carrier). Plain value type; no behaviour beyond what a frame is.
#pragma once

#include <array>
#include <cstdint>

namespace airec::hal {

inline constexpr std::uint8_t kCanClassicMaxBytes = 8;
inline constexpr std::uint8_t kCanFdMaxBytes = 64;

struct CanFrame {
  std::uint32_t id = 0;  // 11-bit (standard) or 29-bit (extended) identifier
  bool extended = false;
  bool fd = false;  // CAN FD frame (up to 64 data bytes)
  bool bit_rate_switch = false;
  std::uint8_t length_bytes = 0;
  std::array<std::uint8_t, kCanFdMaxBytes> data{};
};

// A frame as a port's receive() hands it over: the frame and when the port took it, in nanoseconds on the
// backend's monotonic clock (the host's CLOCK_MONOTONIC, an MCU's SysTick clock, a simulated bus's clock).
struct ReceivedCanFrame {
  CanFrame frame{};
  std::uint64_t rx_time_ns = 0;
};

// CAN FD carries 0..8, 12, 16, 20, 24, 32, 48 or 64 bytes; classic CAN 0..8.
constexpr bool is_valid_length(bool fd, std::uint8_t length_bytes) {
  if (length_bytes <= 8) return true;
  if (!fd) return false;
  switch (length_bytes) {
    case 12:
    case 16:
    case 20:
    case 24:
    case 32:
    case 48:
    case 64:
      return true;
    default:
      return false;
  }
}

inline constexpr std::uint32_t kCanStandardIdMax = 0x7FF;
inline constexpr std::uint32_t kCanExtendedIdMax = 0x1FFF'FFFF;

// What every port refuses to send: an identifier its format cannot carry, a length CAN (FD) cannot carry,
// or bit-rate switching on a classic frame.
constexpr bool is_valid_frame(const CanFrame& f) {
  if (f.id > (f.extended ? kCanExtendedIdMax : kCanStandardIdMax)) return false;
  if (f.bit_rate_switch && !f.fd) return false;
  return is_valid_length(f.fd, f.length_bytes);
}

}  // namespace airec::hal
