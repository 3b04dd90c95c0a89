#include "dxl/serial_port.hpp"

#include "bridge/can_channel.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>

#include "airec/hal/servo_bus.hpp"

namespace airec::host {

static_assert(hal::ServoBus<SerialPort>);

std::uint64_t HostClock::now_ns() {
  return bridge::monotonic_now_ns();  // one clock for the host's control time (D1, bridge/can_channel.hpp)
}

namespace {
// Every rate the host's serial code takes, as termios names it; the Dynamixel rates first.
struct TermiosRate {
  std::uint32_t baud_bps;
  speed_t speed;
};
constexpr TermiosRate kTermiosRates[] = {
    {9600, B9600},       {57600, B57600},     {115200, B115200}, {1000000, B1000000}, {2000000, B2000000},
    {3000000, B3000000}, {4000000, B4000000}, {19200, B19200},   {38400, B38400},     {230400, B230400},
    {460800, B460800},   {500000, B500000},   {921600, B921600}};
// The rates the servos (XM430/XM540 Baud Rate register) can be set to: the first seven above.
constexpr std::size_t kDynamixelRateCount = 7;

bool baud_constant(std::uint32_t baud, speed_t& out) {
  for (std::size_t i = 0; i < kDynamixelRateCount; ++i)
    if (kTermiosRates[i].baud_bps == baud) {
      out = kTermiosRates[i].speed;
      return true;
    }
  return false;
}
}  // namespace

bool termios_speed_of(std::uint32_t baud_bps, speed_t& out) {
  for (const TermiosRate& r : kTermiosRates)
    if (r.baud_bps == baud_bps) {
      out = r.speed;
      return true;
    }
  return false;
}

std::uint32_t baud_of_termios_speed(speed_t speed) {
  for (const TermiosRate& r : kTermiosRates)
    if (r.speed == speed) return r.baud_bps;
  return 0;
}

int open_raw_serial_fd(const std::string& device, std::uint32_t baud, std::string& error) {
  speed_t speed{};
  if (!termios_speed_of(baud, speed)) {
    error =
        device + ": serial rate " + std::to_string(baud) +
        " is not one of 9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 921600, 1000000, 2000000, "
        "3000000, 4000000";
    return -1;
  }
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    error =
        device + ": " + std::strerror(errno) +
        (errno == EACCES ? " (add yourself to group dialout, or install udev/99-airec-dynamixel.rules)" : "");
    return -1;
  }
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    error = device + ": not a serial port (" + std::strerror(errno) + ")";
    ::close(fd);
    return -1;
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  cfsetispeed(&tio, speed);
  cfsetospeed(&tio, speed);
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    error = device + ": cannot set " + std::to_string(baud) + " baud (" + std::strerror(errno) + ")";
    ::close(fd);
    return -1;
  }
  tcflush(fd, TCIOFLUSH);
  return fd;
}

SerialPort::~SerialPort() {
  close();
}

bool SerialPort::open(const std::string& device, std::uint32_t baud) {
  close();
  speed_t speed{};
  if (!baud_constant(baud, speed)) {
    error_ = "baud rate " + std::to_string(baud) +
             " is not one of 9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000";
    return false;
  }
  // The Dynamixel rates are a subset of what open_raw_serial_fd() takes: the same raw 8N1 set-up.
  fd_ = open_raw_serial_fd(device, baud, error_);
  if (fd_ < 0) return false;
  baud_ = baud;
  flush_input();
  return true;
}

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SerialPort::flush_input() {
  if (fd_ >= 0) tcflush(fd_, TCIFLUSH);
}

bool SerialPort::send(std::span<const std::uint8_t> bytes) {
  if (fd_ < 0) return false;
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + sent, bytes.size() - sent);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EAGAIN) {
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 10);
    } else if (n < 0 && errno != EINTR) {
      error_ = std::string("write: ") + std::strerror(errno);
      return false;
    }
  }
  // Half-duplex: the reply may only come after our last byte has left the UART.
  tcdrain(fd_);
  return true;
}

std::size_t SerialPort::receive(std::span<std::uint8_t> buffer, std::uint64_t deadline_ns) {
  if (fd_ < 0) return 0;
  HostClock clock;
  std::size_t got = 0;
  while (got < buffer.size()) {
    const ssize_t n = ::read(fd_, buffer.data() + got, buffer.size() - got);
    if (n > 0) {
      got += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      error_ = std::string("read: ") + std::strerror(errno);
      break;
    }
    const std::uint64_t now = clock.now_ns();
    if (now >= deadline_ns) break;
    const std::uint64_t wait_ms = (deadline_ns - now + 999'999) / 1'000'000;
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(wait_ms > INT_MAX ? INT_MAX : wait_ms));
  }
  return got;
}

std::string usb_latency_warning(const std::string& device) {
  char resolved[PATH_MAX];
  if (!realpath(device.c_str(), resolved)) return "";
  const std::string name = std::string(resolved).substr(std::string(resolved).find_last_of('/') + 1);
  const std::string path = "/sys/bus/usb-serial/devices/" + name + "/latency_timer";
  std::ifstream in(path);
  int ms = 0;
  if (!(in >> ms) || ms == 1) return "";
  return "warning: " + device + " (" + name + ") has a USB latency timer of " + std::to_string(ms) +
         " ms: replies arrive up to that late, so a 1 kHz loop cannot run. Fix now: echo 1 > " + path +
         " (as root); for good: install udev/99-airec-dynamixel.rules (see docs/dynamixel.md).";
}

}  // namespace airec::host
