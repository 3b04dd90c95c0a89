#include "bridge/can_follower.hpp"

#include "bridge/can_bus_open.hpp"
#include "bridge/follower_registry.hpp"

namespace airec::host::bridge {

FollowerSinks make_can_follower(const FollowerContext& context) {
  FollowerSinks sinks;
  sinks.push_back(std::make_unique<CanFollowerSink>(
      open_can(context.config.follower_bus, context.name, follower_bus_filters(context.config))));
  return sinks;
}

}  // namespace airec::host::bridge
