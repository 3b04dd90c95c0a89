// What the bridge's pipeline hands a follower, and how the follower's state comes back (docs/bridge.md,
// "Follower backends").
//
// Per arm and step the pipeline produces one FollowerOutput: the safe FollowerCommand (state, sequence,
// targets and current limits per channel: joints, then the gripper) together with the actuator targets it
// maps to (core::JointMap's actuator table: actuator = sign * joint + offset, tandem actuators included),
// and, separately, the encoded frame (what a CAN follower sends and the log records). An e-stop (and its
// reset) reaches the follower as an output of its own. The typed values are the frame's, at the wire's
// resolution (1e-4 rad, 1 mA), so every backend follows exactly what a CAN follower controller receives;
// no sink decodes what the pipeline encoded.
//
// What comes back is FollowerState frames (the logged and replayed record, whatever the backend), through
// receive(), with their receive time; plus a name, a bus state and counters for the report.
//
// A FollowerSink is the bridge's coarse run-time seam to its follower backends: the CAN bus
// (CanFollowerSink), Dynamixel servos (DynamixelFollower), the simulated follower (SimFollowerSink). The
// registry (follower_registry.hpp) makes them from the configuration. The real-time loop calls send() and
// receive() only; neither may block or allocate.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "airec/core/types.hpp"
#include "airec/hal/can_frame.hpp"
#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"
#include "bridge/can_channel.hpp"

namespace airec::host::bridge {

enum class FollowerOutputKind : std::uint8_t {
  kNone,     // not a follower output (leader bus, log only)
  kCommand,  // a FollowerCommand for `arm`
  kEstop,    // the e-stop latch or its reset, for every arm
};

struct FollowerOutput {
  FollowerOutputKind kind = FollowerOutputKind::kNone;
  link::Arm arm = link::Arm::kLeft;  // kCommand
  link::FollowerCommand command{};   // kCommand: the safe command, at the wire's resolution
  // kCommand: the command's targets per actuator of the arm's mapping (rad), in the mapping's order.
  int actuator_count = 0;
  std::array<double, core::kMaxActuators> actuator_target_rad{};
  link::Estop estop{};  // kEstop
};

class FollowerSink {
 public:
  FollowerSink() = default;
  FollowerSink(const FollowerSink&) = delete;
  FollowerSink& operator=(const FollowerSink&) = delete;
  virtual ~FollowerSink() = default;

  virtual const std::string& name() const = 0;  // as logs and the report show it
  // One output; `frame` is its encoding. An output that is not for this follower (another arm's command)
  // is accepted and ignored. False when it was for this follower and not taken (counted in tx_dropped).
  virtual bool send(const FollowerOutput& output, const hal::CanFrame& frame) = 0;
  // The follower's next FollowerState frame (and, on a shared CAN bus, whatever else arrived), false when
  // nothing is waiting. Never blocks.
  virtual bool receive(ReceivedCanFrame& out) = 0;
  // Readable when receive() may return a frame, or -1: the loop then polls.
  virtual int readable_fd() const { return -1; }
  virtual CanBusState bus_state() const = 0;
  virtual CanChannelCounters counters() const = 0;
};

}  // namespace airec::host::bridge
