#include "bridge/slcan_channel.hpp"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <thread>

#include "dxl/serial_port.hpp"

namespace airec::host::bridge {

namespace {

std::uint64_t monotonic_ms() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000ull +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1'000'000ull;
}

}  // namespace

int slcan_bitrate_code(std::uint32_t bitrate_kbit) {
  // Lawicel's table; CANable 2.0's original firmware has 750 kbit/s at S7, its fork and Lawicel 800.
  constexpr std::uint32_t kRates[] = {10, 20, 50, 100, 125, 250, 500, 800, 1000};
  for (int code = 0; code < 9; ++code)
    if (kRates[code] == bitrate_kbit) return code;
  return -1;
}

int slcan_data_bitrate_code(std::uint32_t data_bitrate_kbit) {
  switch (data_bitrate_kbit) {
    case 500:  // Y0 and Y8: the CANable 2.0 fork's firmware only
      return 0;
    case 1000:
      return 1;
    case 2000:
      return 2;
    case 4000:
      return 4;
    case 5000:
      return 5;
    case 8000:
      return 8;
    default:
      return -1;
  }
}

void SlcanChannel::open(const std::string& device, const SlcanOptions& options) {
  close();
  const int s_code = slcan_bitrate_code(options.bitrate_kbit);
  if (s_code < 0)
    throw std::runtime_error(
        device + ": slcan cannot set " + std::to_string(options.bitrate_kbit) +
        " kbit/s; its rates are 10, 20, 50, 100, 125, 250, 500, 800, 1000 kbit/s (S0..S8)");
  const int y_code = options.fd ? slcan_data_bitrate_code(options.data_bitrate_kbit) : 0;
  if (y_code < 0)
    throw std::runtime_error(device + ": slcan cannot set a CAN FD data rate of " +
                             std::to_string(options.data_bitrate_kbit) +
                             " kbit/s; its rates are 500, 1000, 2000, 4000, 5000, 8000 kbit/s (Y0..Y8)");
  std::string error;
  const int fd = open_raw_serial_fd(device, options.serial_baud, error);
  if (fd < 0) throw std::runtime_error("slcan " + error);
  fd_ = fd;
  device_ = device;
  name_ = options.name;
  reply_timeout_ms_ = options.reply_timeout_ms;
  counters_ = {};
  remote_frames_ = nacks_ = 0;
  status_flags_ = 0;
  tx_pending_length_ = rx_length_ = rx_position_ = 0;
  decoder_.reset();
  try {
    // Empty commands end whatever half line an earlier program left in the adapter. Their replies (a CANable
    // NACKs each, a Lawicel ACKs) are waited for and dropped here: one that came after the first command was
    // sent would be taken for that command's reply, and every later reply for the one before it (a fixed
    // 20 ms sleep did that whenever the adapter answered late, 2026-12-17). An adapter that does not answer
    // an empty line costs one reply timeout.
    tcflush(fd_, TCIFLUSH);  // what an earlier program left unread
    write_line("\r\r\r", 3);
    const std::uint64_t replies_deadline = monotonic_ms() + static_cast<std::uint64_t>(reply_timeout_ms_);
    for (int replies = 0;
         replies < 3 && next_reply(replies_deadline, "the empty commands") != SlcanEventKind::kNone;
         ++replies) {
    }
    command_or_throw("C", "the close command (C)", /*nack_is_ok=*/true);  // NACK: it was closed already
    command_or_throw("S" + std::to_string(s_code),
                     "S" + std::to_string(s_code) + " (" + std::to_string(options.bitrate_kbit) + " kbit/s)",
                     false);
    if (options.fd)
      command_or_throw("Y" + std::to_string(y_code),
                       "Y" + std::to_string(y_code) + " (CAN FD data rate " +
                           std::to_string(options.data_bitrate_kbit) +
                           " kbit/s; CAN FD needs the CANable 2.0 firmware)",
                       false);
    command_or_throw("O", "the open command (O)", false);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  state_ = CanBusState::kErrorActive;
}

void SlcanChannel::command_or_throw(const std::string& command, const std::string& what, bool nack_is_ok) {
  const std::string line = command + "\r";
  if (!write_line(line.data(), line.size()) || !flush_pending_tx())
    throw std::runtime_error(device_ + ": cannot write " + what + ": " + std::strerror(errno));
  const SlcanEventKind reply =
      next_reply(monotonic_ms() + static_cast<std::uint64_t>(reply_timeout_ms_), what);
  if (reply == SlcanEventKind::kAck || (reply == SlcanEventKind::kNack && nack_is_ok)) return;
  if (reply == SlcanEventKind::kNack)
    throw std::runtime_error(device_ + ": the adapter refused " + what + " (NACK)");
  throw std::runtime_error(device_ + ": no reply to " + what + " within " +
                           std::to_string(reply_timeout_ms_) +
                           " ms: is this an slcan adapter? (check the device and the serial rate)");
}

SlcanEventKind SlcanChannel::next_reply(std::uint64_t deadline_ms, const std::string& what) {
  for (;;) {
    while (rx_position_ < rx_length_) {
      SlcanEvent e;
      if (!decoder_.push(rx_[rx_position_++], e)) continue;
      if (e.kind == SlcanEventKind::kAck || e.kind == SlcanEventKind::kNack) return e.kind;
      // Frames of a bus that is already up, version text...: not a reply.
    }
    const std::uint64_t now = monotonic_ms();
    if (now >= deadline_ms) return SlcanEventKind::kNone;
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(deadline_ms - now));
    if (!fill_rx() && (p.revents & (POLLERR | POLLHUP)))
      throw std::runtime_error(device_ + ": the device hung up while waiting for a reply to " + what);
  }
}

void SlcanChannel::close() {
  if (fd_ < 0) return;
  write_line("C\r", 2);  // best effort: leave the adapter off the bus
  tcdrain(fd_);
  ::close(fd_);
  fd_ = -1;
  state_ = CanBusState::kStopped;
}

bool SlcanChannel::flush_pending_tx() {
  while (tx_pending_length_ > 0) {
    const ssize_t n = ::write(fd_, tx_pending_.data(), tx_pending_length_);
    if (n <= 0) return false;  // EAGAIN: the tty is full, try again on the next call
    std::memmove(tx_pending_.data(), tx_pending_.data() + n,
                 tx_pending_length_ - static_cast<std::size_t>(n));
    tx_pending_length_ -= static_cast<std::size_t>(n);
  }
  return true;
}

// Writes a whole line or keeps the part the tty did not take in tx_pending_ (it is sent before anything
// else).
bool SlcanChannel::write_line(const char* line, std::size_t size) {
  if (fd_ < 0 || !flush_pending_tx()) return false;
  const ssize_t n = ::write(fd_, line, size);
  if (n < 0) {
    if (errno != EAGAIN && errno != EINTR) state_ = CanBusState::kStopped;  // unplugged (EIO)
    return false;
  }
  const std::size_t rest = size - static_cast<std::size_t>(n);
  if (rest > tx_pending_.size()) return false;  // cannot happen: lines are shorter than the buffer
  std::memcpy(tx_pending_.data(), line + n, rest);
  tx_pending_length_ = rest;
  return true;
}

bool SlcanChannel::send(const hal::CanFrame& frame) {
  std::array<char, kSlcanMaxLineBytes> line{};
  const std::size_t size = encode_slcan_frame(frame, line);
  if (size == 0 || fd_ < 0 || !write_line(line.data(), size)) {
    ++counters_.tx_dropped;
    return false;
  }
  ++counters_.tx_frames;
  return true;
}

bool SlcanChannel::request_status() {
  return write_line("F\r", 2);
}

bool SlcanChannel::fill_rx() {
  const ssize_t n = ::read(fd_, rx_.data(), rx_.size());
  if (n <= 0) {
    if (n < 0 && errno != EAGAIN && errno != EINTR) state_ = CanBusState::kStopped;
    return false;
  }
  rx_time_ns_ = monotonic_now_ns();  // D1: the bridge's control clock
  rx_length_ = static_cast<std::size_t>(n);
  rx_position_ = 0;
  return true;
}

void SlcanChannel::apply(const SlcanEvent& e) {
  switch (e.kind) {
    case SlcanEventKind::kBadLine:
      ++counters_.malformed;
      break;
    case SlcanEventKind::kRemoteFrame:
      ++remote_frames_;
      break;
    case SlcanEventKind::kNack:
      // After open, a NACK answers a frame the adapter could not queue (bus closed, TX FIFO full).
      ++nacks_;
      ++counters_.tx_dropped;
      break;
    case SlcanEventKind::kStatus:
      status_flags_ = e.status_flags;
      if (e.status_flags & kSlcanStatusErrorPassive) {
        state_ = CanBusState::kErrorPassive;
      } else if (e.status_flags & kSlcanStatusErrorWarning) {
        state_ = CanBusState::kErrorWarning;
      } else {
        state_ = CanBusState::kErrorActive;
      }
      if (e.status_flags & (kSlcanStatusDataOverrun | kSlcanStatusRxFifoFull)) ++counters_.rx_dropped;
      if (e.status_flags & kSlcanStatusBusError) ++counters_.error_frames;
      break;
    default:  // ACK, z/Z, version text
      break;
  }
}

bool SlcanChannel::receive(ReceivedCanFrame& out) {
  if (fd_ < 0) return false;
  flush_pending_tx();
  for (;;) {
    while (rx_position_ < rx_length_) {
      SlcanEvent e;
      if (!decoder_.push(rx_[rx_position_++], e)) continue;
      if (e.kind == SlcanEventKind::kFrame) {
        out.frame = e.frame;
        out.rx_time_ns = rx_time_ns_;
        ++counters_.rx_frames;
        return true;
      }
      apply(e);
    }
    if (!fill_rx()) return false;
  }
}

}  // namespace airec::host::bridge
