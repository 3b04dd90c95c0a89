// The simulated follower (`[follower] kind = "sim"`): a follower controller in-process, seen by the bridge
// as its follower bus. It takes FollowerCommand frames and answers FollowerState frames, moving each
// channel toward its target like a position-controlled servo (rate-limited at servo_speed_rad_s, reaching
// the target within a tick when it is close). It starts at start_pose_rad, so a bridge run shows the
// bumpless engage from wherever the follower was. An e-stop frame freezes it (torque kept, target = pose).
// Time comes from the caller (now_ns), so a test can drive it with a virtual clock.
//
// Its FollowerState is truthful (D3): an increasing sequence, torque_on as the simulated servos have it,
// fault when one was injected. A test can make it limp (torque off: it no longer follows and reports so),
// faulted (it holds and reports the fault) or silent (it stops reporting), to drive the bridge's follower
// health checks with the real pipeline.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "airec/link/follower_link.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/can_channel.hpp"

namespace airec::host::bridge {

struct SimFollowerConfig {
  std::array<bool, 2> arm_enabled{};
  std::array<int, 2> channel_count{};
  std::array<std::array<double, link::kFollowerChannels>, 2> start_pose_rad{};
  double servo_speed_rad_s = 4.0;
  std::uint64_t state_period_ns = 1'000'000;
};

// The simulated follower of a bridge configuration: its enabled arms and channels, starting at rest in the
// middle of each channel's range (away from the leader's pose, so a session shows the bumpless engage).
SimFollowerConfig sim_follower_config_for(const BridgeConfig& config);

class SimFollowerChannel {
 public:
  SimFollowerChannel(const SimFollowerChannel&) = delete;
  SimFollowerChannel& operator=(const SimFollowerChannel&) = delete;
  SimFollowerChannel(const SimFollowerConfig& config, std::function<std::uint64_t()> now_ns,
                     std::string name = "sim-follower");

  const std::string& name() const { return name_; }
  bool send(const hal::CanFrame& frame);
  bool receive(ReceivedCanFrame& out);
  CanBusState bus_state() const { return CanBusState::kErrorActive; }
  const CanChannelCounters& counters() const { return counters_; }

  const std::array<double, link::kFollowerChannels>& pose(link::Arm arm) const {
    return arms_[static_cast<std::size_t>(arm)].pose_rad;
  }
  std::uint64_t commands_taken(link::Arm arm) const { return arms_[static_cast<std::size_t>(arm)].commands; }
  void set_torque_on(link::Arm arm, bool on) { arms_[static_cast<std::size_t>(arm)].torque_on = on; }
  void set_fault(link::Arm arm, bool fault) { arms_[static_cast<std::size_t>(arm)].fault = fault; }
  void set_silent(link::Arm arm, bool silent) { arms_[static_cast<std::size_t>(arm)].silent = silent; }

 private:
  struct ArmSim {
    std::array<double, link::kFollowerChannels> pose_rad{};
    std::array<double, link::kFollowerChannels> target_rad{};
    std::uint64_t commands = 0;
    std::uint16_t state_sequence = 0;
    std::uint64_t next_state_ns = 0;
    std::uint64_t last_update_ns = 0;
    bool torque_on = true;
    bool fault = false;
    bool silent = false;
  };
  void integrate(ArmSim& a, int channels, std::uint64_t now_ns) const;

  SimFollowerConfig config_;
  std::function<std::uint64_t()> now_ns_;
  std::string name_;
  std::array<ArmSim, 2> arms_{};
  bool frozen_ = false;
  int next_arm_ = 0;
  CanChannelCounters counters_{};
};

static_assert(hal::CanPort<SimFollowerChannel>);

}  // namespace airec::host::bridge
