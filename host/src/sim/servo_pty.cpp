#include "sim/servo_pty.hpp"

#include "dxl/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace airec::host {
namespace {

std::runtime_error os_error(const std::string& what) {
  return std::runtime_error(what + ": " + std::strerror(errno));
}

}  // namespace

ServoPty::ServoPty(std::uint32_t baud_bps, const std::string& link) {
  termios raw{};
  cfmakeraw(&raw);
  raw.c_cflag |= CLOCAL | CREAD;
  if (speed_t speed{}; termios_speed_of(baud_bps, speed)) cfsetspeed(&raw, speed);
  char name[128] = {};
  if (openpty(&master_, &slave_, name, &raw, nullptr) != 0) throw os_error("cannot open a pseudo-terminal");
  slave_path_ = name;
  fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  if (link.empty()) return;
  struct stat st {};
  if (lstat(link.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) {
      ::close(master_);
      ::close(slave_);
      throw std::runtime_error(link + " exists and is not a symlink: not replaced");
    }
    ::unlink(link.c_str());
  }
  if (::symlink(slave_path_.c_str(), link.c_str()) != 0) {
    const auto e = os_error("cannot create the symlink " + link);
    ::close(master_);
    ::close(slave_);
    throw e;
  }
  link_ = link;
}

ServoPty::~ServoPty() {
  // Only our own link: a later server may have replaced it with its own.
  if (!link_.empty()) {
    char target[256] = {};
    const ssize_t n = ::readlink(link_.c_str(), target, sizeof target - 1);
    if (n > 0 && slave_path_ == std::string(target, static_cast<std::size_t>(n))) ::unlink(link_.c_str());
  }
  ::close(master_);
  ::close(slave_);
}

std::size_t ServoPty::read(std::span<std::uint8_t> buffer, std::uint64_t timeout_ns) {
  pollfd p{master_, POLLIN, 0};
  const timespec timeout{static_cast<time_t>(timeout_ns / 1'000'000'000),
                         static_cast<long>(timeout_ns % 1'000'000'000)};
  if (ppoll(&p, 1, &timeout, nullptr) <= 0 || !(p.revents & POLLIN)) return 0;
  const ssize_t n = ::read(master_, buffer.data(), buffer.size());
  return n > 0 ? static_cast<std::size_t>(n) : 0;
}

void ServoPty::write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(master_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EAGAIN) {
      // The client is not reading and the pty's buffer (4 KiB) is full: as a UART overrun, the rest is lost
      // rather than the simulation stalled.
      return;
    } else if (n < 0 && errno != EINTR) {
      return;
    }
  }
}

std::uint32_t ServoPty::client_baud_bps() const {
  termios t{};
  if (tcgetattr(slave_, &t) != 0) return 0;
  return baud_of_termios_speed(cfgetospeed(&t));
}

void sleep_until_monotonic_ns(std::uint64_t t_ns) {
  const timespec t{static_cast<time_t>(t_ns / 1'000'000'000), static_cast<long>(t_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

}  // namespace airec::host
