// The pseudo-terminal `airec sim servos --pty` serves its servo chain on: the OS side in one file
// (servo_pty.cpp). A client (DynamixelSDK, Dynamixel Wizard, LeRobot's motor bus, the project's own
// SerialPort) opens the slave like a USB adapter's /dev/ttyUSB0; this side reads its requests from the master
// and writes the answers there. The slave is put in raw mode (no echo, no line editing, 8N1) so that a client
// that does not set the terminal up itself (a plain open()) still sees the bytes unchanged; this side holds a
// slave descriptor of its own, so the pty survives clients that come and go.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace airec::host {

class ServoPty {
 public:
  // Opens the pty with its slave at baud_bps (what the client reads back before it sets its own); link, if
  // not empty, is made a symlink to the slave (an existing symlink there is replaced, any other file is
  // not). Throws std::runtime_error naming what failed.
  ServoPty(std::uint32_t baud_bps, const std::string& link);
  ~ServoPty();  // removes the symlink
  ServoPty(const ServoPty&) = delete;
  ServoPty& operator=(const ServoPty&) = delete;

  const std::string& slave_path() const { return slave_path_; }
  const std::string& link() const { return link_; }

  // Waits up to timeout_ns for the client's bytes; reads what is there (0: none yet).
  std::size_t read(std::span<std::uint8_t> buffer, std::uint64_t timeout_ns);
  void write(std::span<const std::uint8_t> bytes);
  // The rate the client set the slave to (bps), or 0 if it is none of termios' fixed rates (e.g. a custom
  // rate set through termios2).
  std::uint32_t client_baud_bps() const;

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
  std::string link_;
};

// Sleeps until CLOCK_MONOTONIC (HostClock, dxl/serial_port.hpp) reaches t_ns.
void sleep_until_monotonic_ns(std::uint64_t t_ns);

}  // namespace airec::host
