// A serial port for a Dynamixel bus adapter (U2D2, FTDI USB-RS485/TTL, a UART on the robot's computer), as a
// hal::ServoBus: raw 8N1, half-duplex (the adapter switches direction), deadlines on CLOCK_MONOTONIC.
// The host's serial termios code lives in serial_port.cpp (its rate table too, shared with the simulated
// servos' pseudo-terminal, host/src/sim/servo_pty.cpp).
#pragma once

#include <termios.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace airec::host {

// CLOCK_MONOTONIC in ns: the host's hal::MonotonicClock.
struct HostClock {
  std::uint64_t now_ns();
};

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens and configures the port; false with error() set (naming the device and the reason) on failure.
  // Supported rates: 9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000 (the Dynamixel Baud Rate
  // values).
  bool open(const std::string& device, std::uint32_t baud);
  void close();
  bool is_open() const { return fd_ >= 0; }
  const std::string& error() const { return error_; }

  // hal::ServoBus
  bool send(std::span<const std::uint8_t> bytes);
  std::size_t receive(std::span<std::uint8_t> buffer, std::uint64_t deadline_ns);
  std::uint32_t baud_rate() const { return baud_; }

  // Drops whatever is waiting in the receive buffer (stale replies after a timeout).
  void flush_input();

 private:
  int fd_ = -1;
  std::uint32_t baud_ = 0;
  std::string error_;
};

// A raw 8N1, non-blocking file descriptor on `device` for byte-stream protocols that own their framing (the
// slcan CAN adapter): no echo, no line editing, reads return at once. Rates: those of SerialPort plus 19200,
// 38400, 230400, 460800, 500000, 921600 (USB CDC adapters ignore the rate). Returns -1 with `error` set,
// naming the device and the reason.
int open_raw_serial_fd(const std::string& device, std::uint32_t baud, std::string& error);

// The termios speed of a rate open_raw_serial_fd() takes (false for any other), and back (0 for a speed not
// among them): one table for the host's serial code (the simulated servos' pseudo-terminal uses it too).
bool termios_speed_of(std::uint32_t baud_bps, speed_t& out);
std::uint32_t baud_of_termios_speed(speed_t speed);

// FTDI-based USB adapters hold received bytes up to their latency timer (16 ms by default) before passing
// them on, which makes a 1 kHz loop impossible. Returns a warning with the fix if the device's timer is not 1
// ms, or an empty string if it is (or the device has no such timer).
std::string usb_latency_warning(const std::string& device);

}  // namespace airec::host
