// The follower is a CAN (FD) bus (`[follower] kind = "can"`): the follower arms' own controllers take the
// FollowerCommand frames. The encoded frames go out as they are; every received frame comes back (the
// pipeline keeps the FollowerStates and counts the rest).
#pragma once

#include <memory>

#include "bridge/can_channel.hpp"
#include "bridge/follower_sink.hpp"

namespace airec::host::bridge {

class CanFollowerSink final : public FollowerSink {
 public:
  // Over a bus that someone else owns (a test's in-memory link).
  explicit CanFollowerSink(CanChannel& bus) : bus_(bus) {}
  // Owning the bus (the registry's: opened from the configuration).
  explicit CanFollowerSink(std::unique_ptr<CanChannel> bus) : owned_(std::move(bus)), bus_(*owned_) {}

  const std::string& name() const override { return bus_.name(); }
  bool send(const FollowerOutput&, const hal::CanFrame& frame) override { return bus_.send(frame); }
  bool receive(ReceivedCanFrame& out) override { return bus_.receive(out); }
  int readable_fd() const override { return bus_.readable_fd(); }
  CanBusState bus_state() const override { return bus_.bus_state(); }
  const CanChannelCounters& counters() const override { return bus_.counters(); }

 private:
  std::unique_ptr<CanChannel> owned_;
  CanChannel& bus_;
};

}  // namespace airec::host::bridge
