// The simulated follower as the bridge's follower (`[follower] kind = "sim"`): sim_hal's SimFollower (the
// follower controller, airec/sim/follower.hpp) behind a FollowerSink. This is the host-side glue only: the
// configuration's arms, channels and start pose, the clock, and the counters of the report.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "airec/sim/follower.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/follower_sink.hpp"

namespace airec::host::bridge {

using SimFollowerConfig = sim::SimFollowerConfig;

// The simulated follower of a bridge configuration: its enabled arms and channels, starting at rest in the
// middle of each channel's range (away from the leader's pose, so a session shows the bumpless engage).
SimFollowerConfig sim_follower_config_for(const BridgeConfig& config);

class SimFollowerSink final : public FollowerSink {
 public:
  // now_ns: the clock the follower moves by and stamps its states with (the bridge's, or a test's).
  SimFollowerSink(const SimFollowerConfig& config, std::function<std::uint64_t()> now_ns,
                  std::string name = "sim-follower");

  const std::string& name() const override { return name_; }
  bool send(const FollowerOutput& output, const hal::CanFrame& frame) override;
  bool receive(ReceivedCanFrame& out) override;
  CanBusState bus_state() const override { return CanBusState::kErrorActive; }
  CanChannelCounters counters() const override { return counters_; }

  sim::SimFollower& follower() { return follower_; }
  const std::array<double, link::kFollowerChannels>& pose(link::Arm arm) const { return follower_.pose(arm); }
  std::uint64_t commands_taken(link::Arm arm) const { return follower_.commands_taken(arm); }
  void set_torque_on(link::Arm arm, bool on) { follower_.set_torque_on(arm, on); }
  void set_fault(link::Arm arm, bool fault) { follower_.set_fault(arm, fault); }
  void set_silent(link::Arm arm, bool silent) { follower_.set_silent(arm, silent); }

 private:
  std::function<std::uint64_t()> now_ns_;
  std::string name_;
  sim::SimFollower follower_;
  CanChannelCounters counters_{};
};

}  // namespace airec::host::bridge
