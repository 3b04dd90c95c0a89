#include "bridge/memory_can_channel.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace airec::host::bridge {

namespace {
int make_event_fd() {
  const int fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (fd < 0) throw std::runtime_error(std::string("eventfd: ") + std::strerror(errno));
  return fd;
}
}  // namespace

MemoryCanEndpoint::MemoryCanEndpoint(std::string name, Ring& rx, Ring& tx, int rx_event_fd, int peer_event_fd,
                                     std::uint64_t (*stamp_clock)())
    : name_(std::move(name)),
      rx_(rx),
      tx_(tx),
      event_fd_(rx_event_fd),
      peer_event_fd_(peer_event_fd),
      stamp_clock_(stamp_clock) {}

MemoryCanEndpoint::~MemoryCanEndpoint() {
  ::close(event_fd_);
}

bool MemoryCanEndpoint::send(const hal::CanFrame& frame) {
  if (!hal::is_valid_length(frame.fd, frame.length_bytes)) {
    ++counters_.tx_dropped;
    return false;
  }
  const std::size_t head = tx_.head.load(std::memory_order_relaxed);
  if (head - tx_.tail.load(std::memory_order_acquire) == kRingFrames) {
    ++counters_.tx_dropped;
    return false;
  }
  tx_.slots[head % kRingFrames] = ReceivedCanFrame{frame, stamp_clock_()};
  tx_.head.store(head + 1, std::memory_order_release);
  const std::uint64_t one = 1;
  // A failed write only means the counter is saturated (readable already): nothing to do.
  [[maybe_unused]] const ssize_t n = ::write(peer_event_fd_, &one, sizeof one);
  ++counters_.tx_frames;
  return true;
}

bool MemoryCanEndpoint::receive(ReceivedCanFrame& out) {
  const std::size_t tail = rx_.tail.load(std::memory_order_relaxed);
  if (tail == rx_.head.load(std::memory_order_acquire)) {
    std::uint64_t drained = 0;
    [[maybe_unused]] const ssize_t n = ::read(event_fd_, &drained, sizeof drained);
    // A frame may have landed between the check and the read: look again so none waits for the next wake.
    if (tail == rx_.head.load(std::memory_order_acquire)) return false;
  }
  out = rx_.slots[tail % kRingFrames];
  rx_.tail.store(tail + 1, std::memory_order_release);
  ++counters_.rx_frames;
  return true;
}

MemoryCanLink::MemoryCanLink(const std::string& name_a, const std::string& name_b,
                             std::uint64_t (*stamp_clock)())
    : a_to_b_(std::make_unique<MemoryCanEndpoint::Ring>()),
      b_to_a_(std::make_unique<MemoryCanEndpoint::Ring>()) {
  const int fd_a = make_event_fd();
  const int fd_b = make_event_fd();
  a_.reset(new MemoryCanEndpoint(name_a, *b_to_a_, *a_to_b_, fd_a, fd_b, stamp_clock));
  b_.reset(new MemoryCanEndpoint(name_b, *a_to_b_, *b_to_a_, fd_b, fd_a, stamp_clock));
}

}  // namespace airec::host::bridge
