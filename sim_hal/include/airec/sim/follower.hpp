// The simulated follower controller (`[follower] kind = "sim"` in the bridge): what a follower arm's own
// controller does with the bridge's commands, in-process. It takes typed FollowerCommands (the bridge hands
// them over as they are, nothing is decoded) and answers FollowerState frames, as a CAN follower controller
// would, moving each channel toward its target like a position-controlled servo (rate-limited at
// servo_speed_rad_s, reaching the target within a tick when it is close). It starts at start_pose_rad, so a
// bridge run shows the bumpless engage from wherever the follower was. An e-stop freezes it (torque kept,
// target = pose). Time comes from the caller (now_ns), so a test can drive it with a virtual clock.
//
// Its FollowerState is truthful: an increasing sequence, torque_on as the simulated servos have it, fault
// when one was injected. A test can make it limp (torque off: it no longer follows and reports so), faulted
// (it holds and reports the fault) or silent (it stops reporting), to drive the bridge's follower health
// checks with the real pipeline. Nothing here allocates.
#pragma once

#include <array>
#include <cstdint>

#include "airec/hal/can_frame.hpp"
#include "airec/link/follower_link.hpp"

namespace airec::sim {

struct SimFollowerConfig {
  std::array<bool, 2> arm_enabled{};
  std::array<int, 2> channel_count{};  // per arm: joints, then the gripper
  std::array<std::array<double, link::kFollowerChannels>, 2> start_pose_rad{};
  double servo_speed_rad_s = 4.0;
  std::uint64_t state_period_ns = 1'000'000;  // one FollowerState per arm per period
};

class SimFollower {
 public:
  SimFollower(const SimFollowerConfig& config, std::uint64_t now_ns);

  // A command for one arm. Only the states a follower controller follows (engaging, engaged, stale hold)
  // move it; disengaged and e-stop hold, and so do a faulted or limp arm. A disabled arm, or a command
  // whose channel count is not the arm's, is not for this follower: ignored.
  void command(link::Arm arm, const link::FollowerCommand& command, std::uint64_t now_ns);
  // The e-stop frame the bridge forwards to the follower bus: latch freezes every arm where it is.
  void estop(bool latch, std::uint64_t now_ns);
  // The next FollowerState due at now_ns (each arm every state_period_ns, in turn), as its frame; false if
  // none is due.
  bool next_state(std::uint64_t now_ns, hal::CanFrame& state_frame);

  const SimFollowerConfig& config() const { return config_; }
  const std::array<double, link::kFollowerChannels>& pose(link::Arm arm) const { return arm_(arm).pose_rad; }
  std::uint64_t commands_taken(link::Arm arm) const { return arm_(arm).commands; }
  void set_torque_on(link::Arm arm, bool on) { arm_(arm).torque_on = on; }
  void set_fault(link::Arm arm, bool fault) { arm_(arm).fault = fault; }
  void set_silent(link::Arm arm, bool silent) { arm_(arm).silent = silent; }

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
  ArmSim& arm_(link::Arm arm) { return arms_[static_cast<std::size_t>(arm)]; }
  const ArmSim& arm_(link::Arm arm) const { return arms_[static_cast<std::size_t>(arm)]; }
  void integrate(ArmSim& a, int channels, std::uint64_t now_ns) const;

  SimFollowerConfig config_;
  std::array<ArmSim, 2> arms_{};
  bool frozen_ = false;
  int next_arm_ = 0;
};

}  // namespace airec::sim
