// Two ports of one sim::CanBus, as the bridge's loop tests and the in-process bench join a simulated leader
// to the loop: a() is the bridge's side, b() the leaders'. Each port holds 4096 frames (ten seconds of a
// stalled loop's leader states would not fit, four seconds of one arm do), stamps on the given clock at
// send().
#pragma once

#include <cstdint>
#include <string>
#include <thread>

#include "airec/sim/can_bus.hpp"
#include "bridge/can_channel.hpp"

namespace airec::host::bridge::testing {

class CanBusPair {
 public:
  static constexpr std::size_t kPortFrames = 4096;
  explicit CanBusPair(std::string name_a = "mem0", std::string name_b = "mem1",
                      std::uint64_t (*stamp_clock)() = host::bridge::monotonic_now_ns)
      : bus_(stamp_clock),
        a_(bus_.add_port(kPortFrames, std::move(name_a))),
        b_(bus_.add_port(kPortFrames, std::move(name_b))) {}
  sim::CanBusPort& a() { return a_; }
  sim::CanBusPort& b() { return b_; }
  // Waits (yields) until `to` has room, then sends on `from`: a sender that loses nothing.
  // (The bus drops what a full port cannot take, as a full RX FIFO does.)
  static bool send_without_loss(sim::CanBusPort& from, const sim::CanBusPort& to, const hal::CanFrame& f) {
    while (to.pending() >= to.capacity()) std::this_thread::yield();
    return from.send(f);
  }

 private:
  sim::CanBus bus_;
  sim::CanBusPort& a_;
  sim::CanBusPort& b_;
};

}  // namespace airec::host::bridge::testing
