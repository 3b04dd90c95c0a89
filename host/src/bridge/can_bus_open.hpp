// Opening the bridge's CAN buses from the configuration (SocketCAN or an slcan adapter), with the kernel
// receive filters of each bus: before the real-time loop starts, so these may allocate and throw.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "bridge/any_can_port.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/slcan_channel.hpp"
#include "bridge/socketcan_channel.hpp"

namespace airec::host::bridge {

// Kernel receive filters: only the identifiers the pipeline takes reach the socket (the other nodes' traffic
// on a shared bus costs the real-time thread nothing).
std::vector<CanReceiveFilter> leader_bus_filters(const BridgeConfig& c);
std::vector<CanReceiveFilter> follower_bus_filters(const BridgeConfig& c);

// One opened CAN bus of either backend, owned here; the loop and the CAN follower see it through AnyCanPort.
struct OpenedCanBus {
  std::unique_ptr<SocketCanChannel> socketcan;
  std::unique_ptr<SlcanChannel> slcan;
  AnyCanPort port() const { return socketcan ? AnyCanPort(*socketcan) : AnyCanPort(*slcan); }
};

// Throws std::runtime_error (the interface or device and why) when the bus cannot be opened.
OpenedCanBus open_can(const CanBusConfig& b, const std::string& log_name,
                      std::vector<CanReceiveFilter> filters);

}  // namespace airec::host::bridge
