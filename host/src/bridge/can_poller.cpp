#include "bridge/can_poller.hpp"

#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace airec::host::bridge {

namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

std::int64_t monotonic_ns() {
  return static_cast<std::int64_t>(monotonic_now_ns());
}

}  // namespace

CanPoller::CanPoller() : epoll_fd_(::epoll_create1(EPOLL_CLOEXEC)) {
  if (epoll_fd_ < 0)
    throw std::runtime_error(std::string("CanPoller: epoll_create1: ") + std::strerror(errno));
}

CanPoller::~CanPoller() {
  ::close(epoll_fd_);
}

void CanPoller::add(AnyCanPort channel) {
  add_fd(channel.readable_fd(), channel.name());
}

void CanPoller::add(FollowerSink& sink) {
  add_fd(sink.readable_fd(), sink.name());
}

void CanPoller::add_fd(int fd, const std::string& name) {
  if (fd < 0) {
    throw std::invalid_argument("CanPoller: channel " + name +
                                " has no file descriptor to wait on; poll it with receive() instead");
  }
  if (count_ == kMaxChannels) {
    throw std::invalid_argument("CanPoller: more than " + std::to_string(kMaxChannels) + " channels");
  }
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.fd = fd;
  if (::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &event) != 0) {
    throw std::runtime_error("CanPoller: cannot wait on " + name + ": " + std::strerror(errno));
  }
  ++count_;
}

int CanPoller::wait(std::int64_t timeout_ns) {
  // epoll_pwait2 (Linux 5.11) takes a timespec: epoll_wait's milliseconds are too coarse for a 1 kHz tick.
  const std::int64_t deadline_ns = monotonic_ns() + (timeout_ns > 0 ? timeout_ns : 0);
  std::int64_t remaining_ns = timeout_ns > 0 ? timeout_ns : 0;
  for (;;) {
    const timespec timeout{static_cast<time_t>(remaining_ns / kNsPerSecond),
                           static_cast<long>(remaining_ns % kNsPerSecond)};
    const int ready =
        ::epoll_pwait2(epoll_fd_, events_.data(), static_cast<int>(kMaxChannels), &timeout, nullptr);
    if (ready >= 0) return ready;
    if (errno != EINTR)
      throw std::runtime_error(std::string("CanPoller: epoll_pwait2: ") + std::strerror(errno));
    remaining_ns = deadline_ns - monotonic_ns();
    if (remaining_ns < 0) remaining_ns = 0;
  }
}

}  // namespace airec::host::bridge
