#include "bridge/uart_carrier_port.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "dxl/serial_port.hpp"

namespace airec::host::bridge {

std::unique_ptr<UartCarrierPort> UartCarrierPort::open_tty(const std::string& device, std::uint32_t baud,
                                                           std::string name) {
  std::string error;
  const int fd = open_raw_serial_fd(device, baud, error);
  if (fd < 0) throw std::runtime_error("UART carrier " + error);
  return std::unique_ptr<UartCarrierPort>(new UartCarrierPort(fd, std::move(name), false));
}

std::unique_ptr<UartCarrierPort> UartCarrierPort::adopt(int fd, std::string name) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0)
    throw std::runtime_error("UART carrier " + name + ": fcntl: " + std::strerror(errno));
  return std::unique_ptr<UartCarrierPort>(new UartCarrierPort(fd, std::move(name), true));
}

void UartCarrierPort::close() {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
}

bool UartCarrierPort::flush_pending_tx() {
  while (tx_pending_length_ > 0) {
    const ssize_t n = ::write(fd_, tx_pending_.data(), tx_pending_length_);
    if (n <= 0) {
      if (n < 0 && errno != EAGAIN && errno != EINTR) state_ = CanBusState::kStopped;  // hung up
      return false;
    }
    std::memmove(tx_pending_.data(), tx_pending_.data() + n,
                 tx_pending_length_ - static_cast<std::size_t>(n));
    tx_pending_length_ -= static_cast<std::size_t>(n);
  }
  return true;
}

bool UartCarrierPort::send(const hal::CanFrame& frame) {
  std::array<std::uint8_t, link::kCarrierFrameMaxBytes> bytes{};
  const std::size_t size = hal::is_valid_frame(frame) ? link::encode_carrier_frame(frame, bytes) : 0;
  if (size == 0 || fd_ < 0 || state_ == CanBusState::kStopped || !flush_pending_tx()) {
    ++counters_.tx_dropped;
    return false;
  }
  const ssize_t n = ::write(fd_, bytes.data(), size);
  if (n < 0) {
    if (errno != EAGAIN && errno != EINTR) state_ = CanBusState::kStopped;
    ++counters_.tx_dropped;
    return false;
  }
  const std::size_t rest = size - static_cast<std::size_t>(n);
  std::memcpy(tx_pending_.data(), bytes.data() + n, rest);
  tx_pending_length_ = rest;
  ++counters_.tx_frames;
  return true;
}

bool UartCarrierPort::receive(hal::ReceivedCanFrame& out) {
  if (fd_ < 0) return false;
  for (;;) {
    while (rx_position_ < rx_length_) {
      const link::CarrierEvent e = decoder_.push_byte(rx_[rx_position_++]);
      if (e == link::CarrierEvent::kFrame) {
        out.frame = decoder_.frame();
        out.rx_time_ns = rx_time_ns_;
        ++counters_.rx_frames;
        return true;
      }
      if (e != link::CarrierEvent::kNone) ++counters_.malformed;
    }
    const ssize_t n = ::read(fd_, rx_.data(), rx_.size());
    if (n <= 0) {
      // 0 from a socket: the peer closed (a raw tty with VMIN = VTIME = 0 returns 0 for "nothing"); EIO: a
      // pty whose other side closed.
      if (n == 0 ? zero_read_is_hangup_ : (errno != EAGAIN && errno != EINTR)) state_ = CanBusState::kStopped;
      return false;
    }
    rx_time_ns_ = monotonic_now_ns();  // D1: the bridge's control clock
    rx_length_ = static_cast<std::size_t>(n);
    rx_position_ = 0;
  }
}

}  // namespace airec::host::bridge
