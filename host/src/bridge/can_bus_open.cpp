#include "bridge/can_bus_open.hpp"

#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"

namespace airec::host::bridge {

std::vector<CanReceiveFilter> leader_bus_filters(const BridgeConfig& c) {
  std::vector<CanReceiveFilter> f{{link::kEstopId, 0x7FF, false}, {link::kBridgeControlId, 0x7FF, false}};
  for (const ArmBridgeConfig& arm : c.arms)
    if (arm.enabled)  // the arm's 64 identifiers: base + 0x00 .. base + 0x3F
      f.push_back({link::kArmBaseId[static_cast<int>(arm.arm)], 0x7C0, false});
  return f;
}

std::vector<CanReceiveFilter> follower_bus_filters(const BridgeConfig& c) {
  std::vector<CanReceiveFilter> f;
  for (const ArmBridgeConfig& arm : c.arms)
    if (arm.enabled)
      f.push_back({link::follower_frame_id(arm.arm, link::FollowerMessage::kState), 0x7FF, false});
  return f;
}

OpenedCanBus open_can(const CanBusConfig& b, const std::string& log_name,
                      std::vector<CanReceiveFilter> filters) {
  OpenedCanBus opened;
  if (b.backend == CanBackend::kSocketCan) {
    SocketCanOptions o;
    o.fd = b.fd;
    o.filters = std::move(filters);
    // Room for ~100 ms of both arms' states at full rate should the thread ever stall, instead of the
    // kernel's default (a few dozen FD frames).
    o.receive_buffer_bytes = 1 << 20;
    opened.socketcan = SocketCanChannel::open(b.interface, o);
    return opened;
  }
  SlcanOptions o;
  o.name = log_name;
  o.serial_baud = static_cast<std::uint32_t>(b.slcan_serial_baud);
  o.bitrate_kbit = static_cast<std::uint32_t>(b.slcan_bitrate_kbit);
  o.fd = b.fd;
  opened.slcan = std::make_unique<SlcanChannel>(b.interface, o);
  return opened;
}

}  // namespace airec::host::bridge
