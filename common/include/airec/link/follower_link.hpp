// The bridge <-> follower link and the bridge's own control frame (docs/protocol.md, "Follower bus").
// The follower bus is a separate CAN FD bus from the leaders'. Per arm and tick the bridge sends one
// FollowerCommand (targets and current limits per channel: joints, then the gripper); the follower's
// controller answers with FollowerState (its measured pose), which the bridge needs before it may engage
// (the bumpless ramp starts from the follower's own pose). BridgeControl (engage/disengage) may come from
// any node on the leader bus (a pedal, `cansend`) or from the bridge's own keyboard and signals; it is logged
// like any received frame so a replay sees it too. Same conventions as leader_link: versioned, every decoder
// checks id, format, length, version and ranges; no heap, no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "airec/hal/can_frame.hpp"
#include "airec/link/leader_link.hpp"

namespace airec::link {

inline constexpr int kFollowerChannels = 9;  // up to 8 joints and the gripper

inline constexpr std::uint32_t kBridgeControlId = 0x002;  // leader bus; just after the e-stop in priority
inline constexpr std::uint32_t kFollowerBaseId[2] = {0x200, 0x220};
enum class FollowerMessage : std::uint8_t {
  kCommand = 0x00,     // bridge -> follower, FD 48 B, every tick
  kState = 0x01,       // follower -> bridge, FD 24 B, every tick (at least 10 Hz while disengaged)
  kRawTargets = 0x10,  // in the bridge's log only, never on a bus: RawTargetRecord, FD 48 B
};
constexpr std::uint32_t follower_frame_id(Arm arm, FollowerMessage m) {
  return kFollowerBaseId[static_cast<int>(arm)] + static_cast<std::uint32_t>(m);
}

// Wire scaling: targets 1e-4 rad in int16 like the leader's positions; current limits 1 mA in uint16.
inline constexpr double kFollowerPositionPerLsb_rad = 1e-4;
inline constexpr double kFollowerCurrentPerLsb_A = 1e-3;
// The FollowerCommand's ranges: targets within +-3.2767 rad, current limits within [0, 65.535] A.
inline constexpr double kFollowerMaxPosition_rad = kI16MaxLsb * kFollowerPositionPerLsb_rad;
inline constexpr double kFollowerMaxCurrent_A = kU16MaxLsb * kFollowerCurrentPerLsb_A;

// The bridge's state for this arm as the follower sees it (a follower may refuse to move unless engaged).
enum class FollowerCommandState : std::uint8_t {
  kDisengaged = 0,
  kEngaging = 1,
  kEngaged = 2,
  kStaleHold = 3,
  kEstop = 4
};

struct FollowerCommand {
  FollowerCommandState state = FollowerCommandState::kDisengaged;
  std::uint16_t sequence = 0;        // +1 per command sent for this arm
  std::uint32_t leader_time_us = 0;  // leader timestamp of the state this command follows (0: none)
  int channel_count = 0;             // 1..9: joints then the gripper
  std::array<double, kFollowerChannels> target_rad{};
  std::array<double, kFollowerChannels> current_limit_A{};
  std::uint16_t clipped_mask = 0;  // bit i: the safety stage changed channel i's target this tick
};

struct FollowerState {
  std::uint16_t sequence = 0;
  bool torque_on = false;
  bool fault = false;
  int channel_count = 0;
  std::array<double, kFollowerChannels> position_rad{};
};

// kShcOn / kShcOff: the bridge sends a ShcCommand (SHC on / off) to each leader of the mask (docs/bridge.md,
// "SHC"), so a pedal or the operator's key switches SHC for a recording session as the bridge does.
enum class BridgeControlCommand : std::uint8_t { kEngage = 1, kDisengage = 2, kShcOn = 3, kShcOff = 4 };
struct BridgeControl {
  BridgeControlCommand command = BridgeControlCommand::kDisengage;
  std::uint8_t arm_mask = 0b11;  // bit 0 left, bit 1 right
};

// What the safety stage was given, for the log only (never sent on a bus): the raw targets as float32
// (NaN when no valid leader state arrived that tick) next to the command that was sent.
struct RawTargetRecord {
  FollowerCommandState state = FollowerCommandState::kDisengaged;
  std::uint16_t sequence = 0;  // the FollowerCommand's
  int channel_count = 0;
  std::array<float, kFollowerChannels> raw_rad{};
  std::uint16_t clipped_mask = 0;
};

LinkStatus encode(Arm arm, const FollowerCommand& cmd, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, FollowerCommand& cmd);
LinkStatus encode(Arm arm, const FollowerState& state, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, FollowerState& state);
LinkStatus encode(const BridgeControl& control, hal::CanFrame& frame);
LinkStatus decode(const hal::CanFrame& frame, BridgeControl& control);
LinkStatus encode(Arm arm, const RawTargetRecord& record, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, RawTargetRecord& record);

}  // namespace airec::link
