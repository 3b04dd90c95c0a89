#include "bridge/sim_follower.hpp"

#include <memory>

#include "bridge/follower_registry.hpp"

namespace airec::host::bridge {

SimFollowerConfig sim_follower_config_for(const BridgeConfig& c) {
  SimFollowerConfig s;
  s.state_period_ns = static_cast<std::uint64_t>(c.period_s * 1e9);
  for (std::size_t k = 0; k < 2; ++k) {
    s.arm_enabled[k] = c.arms[k].enabled;
    s.channel_count[k] = c.arms[k].mapping.joint_count + 1;
    for (int j = 0; j < s.channel_count[k]; ++j) {
      const auto& l = c.arms[k].safety.joints[static_cast<std::size_t>(j)];
      s.start_pose_rad[k][static_cast<std::size_t>(j)] = 0.5 * (l.lower_rad + l.upper_rad);
    }
  }
  return s;
}

SimFollowerSink::SimFollowerSink(const SimFollowerConfig& config, std::function<std::uint64_t()> now_ns,
                                 std::string name)
    : now_ns_(std::move(now_ns)), name_(std::move(name)), follower_(config, now_ns_()) {}

bool SimFollowerSink::send(const FollowerOutput& output, const hal::CanFrame&) {
  ++counters_.tx_frames;
  if (output.kind == FollowerOutputKind::kEstop) follower_.estop(output.estop.latch, now_ns_());
  if (output.kind == FollowerOutputKind::kCommand) follower_.command(output.arm, output.command, now_ns_());
  return true;
}

bool SimFollowerSink::receive(ReceivedCanFrame& out) {
  const std::uint64_t now = now_ns_();
  if (!follower_.next_state(now, out.frame)) return false;
  out.rx_time_ns = now;
  ++counters_.rx_frames;
  return true;
}

FollowerSinks make_sim_follower(const FollowerContext& context) {
  FollowerSinks sinks;
  sinks.push_back(std::make_unique<SimFollowerSink>(sim_follower_config_for(context.config), context.now_ns,
                                                    context.name));
  return sinks;
}

}  // namespace airec::host::bridge
