// CanPoller on this host, with channels backed by eventfds (no CAN needed: it only waits on descriptors).
#include "bridge/can_poller.hpp"

#include <gtest/gtest.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace airec::host::bridge {
namespace {

class EventChannel {
 public:
  explicit EventChannel(std::string name, bool with_fd = true)
      : name_(std::move(name)), fd_(with_fd ? ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC) : -1) {}
  ~EventChannel() {
    if (fd_ >= 0) ::close(fd_);
  }
  void signal() const {
    const std::uint64_t one = 1;
    ASSERT_EQ(::write(fd_, &one, sizeof(one)), static_cast<ssize_t>(sizeof(one)));
  }
  const std::string& name() const { return name_; }
  bool send(const hal::CanFrame&) { return false; }
  bool receive(ReceivedCanFrame&) { return false; }
  int readable_fd() const { return fd_; }
  CanBusState bus_state() const { return CanBusState::kErrorActive; }
  CanChannelCounters counters() const { return counters_; }

 private:
  std::string name_;
  int fd_;
  CanChannelCounters counters_;
};

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

TEST(CanPoller, TimesOutAfterTheGivenTimeWithoutAFrame) {
  EventChannel a("a");
  CanPoller poller;
  poller.add(a);
  const std::int64_t start = now_ns();
  EXPECT_EQ(poller.wait(3'000'000), 0);
  const std::int64_t waited = now_ns() - start;
  EXPECT_GE(waited, 3'000'000);
  EXPECT_LT(waited, 200'000'000);
}

TEST(CanPoller, SubMillisecondTimeoutsAreNotRoundedUpToAMillisecond) {
  EventChannel a("a");
  CanPoller poller;
  poller.add(a);
  // The median of several short waits: robust against a scheduling hiccup on a loaded machine.
  std::int64_t shortest = INT64_MAX;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t start = now_ns();
    EXPECT_EQ(poller.wait(100'000), 0);
    shortest = std::min(shortest, now_ns() - start);
  }
  EXPECT_GE(shortest, 100'000);
  EXPECT_LT(shortest, 900'000);
}

TEST(CanPoller, ReturnsTheChannelThatBecameReadable) {
  EventChannel a("a");
  EventChannel b("b");
  CanPoller poller;
  poller.add(a);
  poller.add(b);
  EXPECT_EQ(poller.size(), 2u);
  b.signal();
  const std::int64_t start = now_ns();
  ASSERT_EQ(poller.wait(1'000'000'000), 1);
  EXPECT_LT(now_ns() - start, 100'000'000);
  EXPECT_EQ(poller.ready(0), b.readable_fd());
  EXPECT_NE(a.readable_fd(), b.readable_fd());
  a.signal();
  EXPECT_EQ(poller.wait(0), 2);
}

TEST(CanPoller, RefusesAChannelWithoutADescriptor) {
  EventChannel no_fd("replay", false);
  CanPoller poller;
  try {
    poller.add(no_fd);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("replay"), std::string::npos);
  }
}

TEST(CanPoller, RefusesMoreThanItsCapacity) {
  std::vector<std::unique_ptr<EventChannel>> channels;
  CanPoller poller;
  for (std::size_t i = 0; i < CanPoller::kMaxChannels; ++i) {
    channels.push_back(std::make_unique<EventChannel>("c" + std::to_string(i)));
    poller.add(*channels.back());
  }
  EventChannel extra("extra");
  EXPECT_THROW(poller.add(extra), std::invalid_argument);
}

}  // namespace
}  // namespace airec::host::bridge
