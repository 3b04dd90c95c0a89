// Two CanChannel endpoints joined in memory, for the in-process relay benchmark, the tests and the simulated
// setups: what one endpoint sends, the other receives, stamped with monotonic_now_ns() at send() as the
// kernel stamps a SocketCAN frame on arrival. Each direction is a bounded single-producer single-consumer
// ring (one thread sends, one receives); a full ring refuses the frame and counts it, like a full socket.
// Each endpoint has an eventfd that is readable while frames wait, so the bridge's loop sleeps on it as on a
// socket.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <memory>
#include <string>

#include "bridge/can_channel.hpp"

namespace airec::host::bridge {

class MemoryCanLink;

class MemoryCanEndpoint final : public CanChannel {
 public:
  const std::string& name() const override { return name_; }
  bool send(const hal::CanFrame& frame) override;
  bool receive(ReceivedCanFrame& out) override;
  int readable_fd() const override { return event_fd_; }
  CanBusState bus_state() const override { return CanBusState::kErrorActive; }
  const CanChannelCounters& counters() const override { return counters_; }
  ~MemoryCanEndpoint() override;

 private:
  friend class MemoryCanLink;
  static constexpr std::size_t kRingFrames = 4096;
  struct Ring {
    std::array<ReceivedCanFrame, kRingFrames> slots{};
    std::atomic<std::size_t> head{0};  // written by the producer
    std::atomic<std::size_t> tail{0};  // written by the consumer
  };
  MemoryCanEndpoint(std::string name, Ring& rx, Ring& tx, int rx_event_fd, int peer_event_fd,
                    std::uint64_t (*stamp_clock)());

  std::string name_;
  Ring& rx_;
  Ring& tx_;
  int event_fd_;       // ours: signalled by the peer's send
  int peer_event_fd_;  // the peer's: we signal it
  std::uint64_t (*stamp_clock_)();
  CanChannelCounters counters_{};
};

// Owns both endpoints and their rings.
class MemoryCanLink {
 public:
  // stamp_clock: what stamps a frame at send() (a test may stamp with a wall clock that steps).
  explicit MemoryCanLink(const std::string& name_a = "mem0", const std::string& name_b = "mem1",
                         std::uint64_t (*stamp_clock)() = monotonic_now_ns);
  MemoryCanEndpoint& a() { return *a_; }
  MemoryCanEndpoint& b() { return *b_; }

 private:
  std::unique_ptr<MemoryCanEndpoint::Ring> a_to_b_, b_to_a_;
  std::unique_ptr<MemoryCanEndpoint> a_, b_;
};

}  // namespace airec::host::bridge
