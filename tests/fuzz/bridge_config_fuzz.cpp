// Fuzz target: arbitrary bytes as the bridge's TOML configuration. Invariants: nothing but BridgeConfigError
// escapes the parser (anything else reaches std::terminate and fails the run); every error names where or
// what; a configuration that parses is one the runtime stages accept (JointMap, SafetyFilter), with the
// gripper as the channel after the joints and at least one arm enabled.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "airec/core/joint_map.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/safety_filter.hpp"
#include "fuzz_harness.hpp"

using namespace airec;
using namespace airec::host::bridge;

using airec::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const BridgeConfig c = parse_bridge_config(text, "fuzz.toml");
    require(c.arms[0].enabled || c.arms[1].enabled, "an arm is enabled");
    require(c.period_s > 0.0 && c.period_s <= 0.1, "period in range");
    for (const ArmBridgeConfig& arm : c.arms) {
      if (!arm.enabled) continue;
      core::JointMap<double> map;
      require(map.configure(arm.mapping) == core::Status::kOk, "the joint map accepts a parsed arm");
      SafetyFilter filter;
      require(filter.configure(arm.safety), "the safety filter accepts a parsed arm");
      require(arm.safety.joint_count == arm.mapping.joint_count + 1,
              "gripper is the channel after the joints");
      require(arm.safety.period_s == c.period_s, "one period");
      if (c.follower == FollowerKind::kDynamixel)
        require(arm.dynamixel.actuator_count == arm.mapping.actuator_count && arm.mapping.actuator_count > 0,
                "a Dynamixel arm has its actuators");
    }
  } catch (const BridgeConfigError& e) {
    require(e.what()[0] != '\0', "an error says something");
    require(!e.location().empty() || !e.key().empty(), "an error says where or what");
  }
  return 0;
}
