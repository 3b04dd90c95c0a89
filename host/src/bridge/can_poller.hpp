// Sleeps the bridge's pipeline thread until a CAN channel has a frame or the tick deadline comes, whichever
// is first (epoll with a nanosecond timeout). Channels are added before the loop starts; wait() allocates
// nothing.
#pragma once

#include <sys/epoll.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "bridge/any_can_port.hpp"
#include "bridge/follower_sink.hpp"

namespace airec::host::bridge {

class CanPoller {
 public:
  static constexpr std::size_t kMaxChannels = 8;  // two arms' buses, the leader link, spares

  CanPoller();  // throws std::runtime_error if epoll cannot be created
  ~CanPoller();
  CanPoller(const CanPoller&) = delete;
  CanPoller& operator=(const CanPoller&) = delete;

  // Throws std::invalid_argument for a channel without a readable_fd() (those are polled, not waited on) or
  // when kMaxChannels are already added, std::runtime_error if epoll refuses the descriptor.
  void add(AnyCanPort channel);
  // A follower sink's descriptor, on the same terms.
  void add(FollowerSink& sink);

  // Returns how many channels are readable (0: `timeout_ns` passed without a frame; a timeout <= 0 only
  // looks). A signal (EINTR) does not cut the wait short: it resumes with what is left of the timeout. Throws
  // std::runtime_error on any other epoll failure (a programming error, not a runtime condition).
  int wait(std::int64_t timeout_ns);
  // The descriptor (readable_fd()) of the i-th readable channel of the last wait(), i < its return value.
  // The loop itself only waits, then receives from every channel.
  int ready(int i) const { return events_[static_cast<std::size_t>(i)].data.fd; }

  std::size_t size() const { return count_; }

 private:
  void add_fd(int fd, const std::string& name);
  int epoll_fd_ = -1;
  std::size_t count_ = 0;
  std::array<epoll_event, kMaxChannels> events_{};
};

}  // namespace airec::host::bridge
