// The follower is a CAN (FD) bus (`[follower] kind = "can"`): the follower arms' own controllers take the
// FollowerCommand frames. The encoded frames go out as they are; every received frame comes back (the
// pipeline keeps the FollowerStates and counts the rest). Any hal::CanPort serves, seen through AnyCanPort.
#pragma once

#include <optional>
#include <utility>

#include "bridge/any_can_port.hpp"
#include "bridge/can_bus_open.hpp"
#include "bridge/follower_sink.hpp"

namespace airec::host::bridge {

class CanFollowerSink final : public FollowerSink {
 public:
  // Over a port that someone else owns (a test's in-memory bus); it must outlive the sink.
  explicit CanFollowerSink(AnyCanPort bus) : bus_(bus) {}
  // Owning the bus (the registry's: opened from the configuration).
  explicit CanFollowerSink(OpenedCanBus bus) : owned_(std::move(bus)), bus_(owned_.port()) {}

  const std::string& name() const override { return bus_.name(); }
  bool send(const FollowerOutput&, const hal::CanFrame& frame) override { return bus_.send(frame); }
  bool receive(ReceivedCanFrame& out) override { return bus_.receive(out); }
  int readable_fd() const override { return bus_.readable_fd(); }
  CanBusState bus_state() const override { return bus_.bus_state(); }
  CanChannelCounters counters() const override { return bus_.counters(); }

 private:
  OpenedCanBus owned_;  // empty over a port owned elsewhere
  AnyCanPort bus_;
};

}  // namespace airec::host::bridge
