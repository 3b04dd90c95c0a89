// The follower backends by kind (`[follower] kind = ...`): what a kind is called in the configuration and
// how its sinks are made. Adding a backend is one file (its FollowerSink and its factory) and one line in
// the table in follower_registry.cpp (plus its FollowerKind value and its source in host/CMakeLists.txt);
// the configuration parser looks kinds up here, run_live makes the follower through here.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "bridge/bridge_config.hpp"
#include "bridge/follower_sink.hpp"

namespace airec::host::bridge {

// What a backend is made from.
struct FollowerContext {
  const BridgeConfig& config;
  std::string name;                              // the follower's name in the log and the report
  std::uint64_t (*now_ns)() = monotonic_now_ns;  // the bridge's clock (the loop's, before its session shift)
};

// One sink, or one per arm (a bus each); the loop takes at most two.
using FollowerSinks = std::vector<std::unique_ptr<FollowerSink>>;
// Opens and brings up the follower; throws std::runtime_error naming what failed.
using FollowerFactory = FollowerSinks (*)(const FollowerContext& context);

struct FollowerBackend {
  std::string_view kind;  // as the configuration names it
  FollowerKind id;
  FollowerFactory make;
};

std::span<const FollowerBackend> follower_backends();
// The backend of a kind, nullptr if there is none.
const FollowerBackend* find_follower_backend(std::string_view kind);
// The known kinds for a message: "\"can\", \"dynamixel\" or \"sim\"".
std::string follower_kinds_list();
// The sinks of the configured kind (context.config.follower). Throws std::invalid_argument for a kind no
// backend serves, std::runtime_error when the backend fails.
FollowerSinks make_follower_sinks(const FollowerContext& context);
// The same for a kind by name: std::invalid_argument "\"x\" is not a follower kind; use ..." if unknown.
FollowerSinks make_follower_sinks(std::string_view kind, const FollowerContext& context);

// The backends' factories (each in its backend's file).
FollowerSinks make_can_follower(const FollowerContext& context);
FollowerSinks make_dynamixel_follower(const FollowerContext& context);
FollowerSinks make_sim_follower(const FollowerContext& context);

}  // namespace airec::host::bridge
