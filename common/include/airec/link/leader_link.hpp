// The leader <-> host link: the CAN frames the leader controller and the host bridge exchange
// (docs/protocol.md). One definition for both ends: the firmware encodes LeaderState and decodes commands;
// the bridge does the reverse. CAN FD first (one 64-byte frame carries one arm's state per tick); a
// classic-CAN fallback carries the positions in three 8-byte frames at a third of the rate. Versioned; every
// decoder checks id, kind, length, version and ranges and says what was wrong. No heap, no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "airec/hal/can_frame.hpp"

namespace airec::link {

inline constexpr std::uint8_t kProtocolVersion = 1;
inline constexpr int kLinkJoints = 9;  // joint1..joint8 and the gripper trigger

enum class Arm : std::uint8_t { kLeft = 0, kRight = 1 };

// 11-bit identifiers. Lower is higher priority on the bus: the e-stop wins arbitration against everything.
inline constexpr std::uint32_t kEstopId = 0x001;
inline constexpr std::uint32_t kArmBaseId[2] = {0x100, 0x140};
enum class Message : std::uint8_t {
  kLeaderState = 0x00,      // leader -> host, FD 64 B, every tick
  kHeartbeat = 0x01,        // leader -> host, 8 B, 10 Hz
  kFault = 0x02,            // leader -> host, 8 B, on each new fault
  kTimeSyncReply = 0x03,    // leader -> host, 8 B
  kShcCommand = 0x08,       // host -> leader, 8 B
  kLimitsUpdate = 0x09,     // host -> leader, FD 20 B
  kNeutralUpdate = 0x0A,    // host -> leader, FD 20 B
  kTimeSyncRequest = 0x0B,  // host -> leader, 8 B
  kClassicStateA = 0x10,    // leader -> host, 8 B: positions of joints 1-3 (classic-CAN fallback)
  kClassicStateB = 0x11,    //   joints 4-6
  kClassicStateC = 0x12,    //   joints 7-8 and the gripper
};
constexpr std::uint32_t frame_id(Arm arm, Message m) {
  return kArmBaseId[static_cast<int>(arm)] + static_cast<std::uint32_t>(m);
}

// Scaling on the wire (int16): position 1e-4 rad (+-3.27 rad), velocity 1e-3 rad/s (+-32.7 rad/s), current in
// Dynamixel Goal Current LSB (2.69 mA). 0x8000 (-32768) marks a value that is not available (servo gave no
// reading); values beyond the range are refused by the encoder rather than wrapped.
inline constexpr float kPositionPerLsb_rad = 1e-4f;
inline constexpr float kVelocityPerLsb_rad_s = 1e-3f;
inline constexpr std::int16_t kNotAvailable = INT16_MIN;

// The fields' widths, in LSB: a signed field carries +-32767 (-32768 is kNotAvailable, or refused where a
// value is always present), an unsigned one 0..65535. Every wire range below is one of these times its LSB,
// so the encoders, the bridge's validation and its configuration refuse at the same value.
inline constexpr std::int32_t kI16MaxLsb = INT16_MAX;
inline constexpr std::int32_t kU16MaxLsb = UINT16_MAX;

// The LeaderState's ranges (+-3.2767 rad, +-32.767 rad/s) and the LimitsUpdate's (0..6.5535 N.m).
inline constexpr float kLimitPerLsb_Nm = 1e-4f;
inline constexpr float kMaxPosition_rad = static_cast<float>(kI16MaxLsb) * kPositionPerLsb_rad;
inline constexpr float kMaxVelocity_rad_s = static_cast<float>(kI16MaxLsb) * kVelocityPerLsb_rad_s;
inline constexpr float kMaxLimit_Nm = static_cast<float>(kU16MaxLsb) * kLimitPerLsb_Nm;

// What the leader sends at most (firmware: the host link's clamps, the trigger's bounds): inside the wire's
// range with a margin, so that a reading the leader accepted always encodes, float rounding included.
inline constexpr float kLeaderSentMaxPosition_rad = 3.2f;
inline constexpr float kLeaderSentMaxVelocity_rad_s = 32.0f;
static_assert(kLeaderSentMaxPosition_rad < kMaxPosition_rad &&
                  kLeaderSentMaxVelocity_rad_s < kMaxVelocity_rad_s,
              "the leader's bounds are inside the LeaderState's range");

enum class LeaderAppState : std::uint8_t {
  kUnconfigured = 0,
  kWaitingForReadings,
  kRunning,
  kFaultStop,
  kSafeState
};

struct LeaderState {
  std::uint16_t sequence = 0;
  std::uint32_t leader_time_us = 0;  // the leader's clock; wraps after 71 minutes
  bool shc_enabled = false;
  bool shc_transitioning = false;
  bool gravity_feedforward = false;
  bool servo_native = false;
  LeaderAppState app_state = LeaderAppState::kUnconfigured;
  std::uint16_t fault_flags = 0;                  // LeaderFault bits
  std::array<float, kLinkJoints> position_rad{};  // NaN: not available
  std::array<float, kLinkJoints> velocity_rad_s{};
  std::array<std::int16_t, kLinkJoints> current_lsb{};  // kNotAvailable: not available
};

// Fault bits (LeaderState::fault_flags, Fault frames).
enum LeaderFault : std::uint16_t {
  kFaultNone = 0,
  kFaultCalibrationInvalid = 1u << 0,
  kFaultJointReadingRejected = 1u << 1,
  kFaultBusRead = 1u << 2,
  kFaultServoVanished = 1u << 3,
  kFaultServoHardwareAlert = 1u << 4,
  kFaultLoopOverrun = 1u << 5,
  kFaultEstopLatched = 1u << 6,
  kFaultStop = 1u << 7,
  kFaultCommandRejected = 1u << 8,  // a host command was refused (invalid, or not allowed now)
};

struct Heartbeat {
  LeaderAppState app_state = LeaderAppState::kUnconfigured;
  std::uint16_t sequence = 0;
  std::uint32_t uptime_ms = 0;
};

// Bytes 2-3 say which joints, or, when kFaultCalibrationInvalid is set (the leader is in its safe state and
// reads no joint, so there is no mask to give), why the boot refused: the boot report below. The encoder
// refuses a joint mask together with that flag; the decoder fills one or the other (docs/protocol.md).
struct FaultReport {
  std::uint16_t fault_flags = 0;
  std::uint16_t joint_mask = 0;  // bits 0-8; 0 when kFaultCalibrationInvalid is set
  std::uint32_t leader_time_us = 0;
  // Only with kFaultCalibrationInvalid: the firmware's BootFault (1 blob rejected, 2 refused by the core; 0
  // none given), its detail (the core::BlobStatus or core::Status value) and the joint at fault (-1: none).
  std::uint8_t boot_fault = 0;   // 0..15
  std::uint8_t boot_detail = 0;  // 0..255
  std::int8_t boot_joint = -1;   // -1..14
};

// E-stop: latch = true stops every arm; latch = false is the explicit reset request, honoured only by a
// leader that is otherwise healthy (the bridge must also reset its own latch).
struct Estop {
  bool latch = true;
  std::uint16_t sequence = 0;
};

struct ShcCommand {
  bool enable = false;
  std::uint8_t gravity_feedforward = 0xFF;   // 0 off, 1 on, 0xFF unchanged
  std::uint16_t joint_enable_mask = 0xFFFF;  // bit i: joint i's SHC enabled
};

struct LimitsUpdate {
  std::array<float, 8> limit_Nm{};  // per joint L, kLimitPerLsb_Nm on the wire (u16: 0..kMaxLimit_Nm)
};

struct NeutralUpdate {
  std::array<float, 8> neutral_rad{};
};

struct TimeSyncRequest {
  std::uint32_t host_time_us = 0;
  std::uint32_t sequence = 0;
};
struct TimeSyncReply {
  std::uint32_t host_time_us = 0;  // echoed
  std::uint32_t leader_time_us = 0;
};

enum class LinkStatus : std::uint8_t {
  kOk = 0,
  kWrongId,      // not this message's identifier (or not this arm's)
  kWrongFormat,  // FD where classic is expected or the reverse, or an extended id
  kWrongLength,
  kBadVersion,
  kBadValue,    // a field outside its range (non-finite, reserved bits set, a limit < 0, ...)
  kOutOfRange,  // encoder: a value that does not fit the wire's scaling
};
const char* to_string(LinkStatus s);

LinkStatus encode(Arm arm, const LeaderState& state, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, LeaderState& state);
LinkStatus encode(Arm arm, const Heartbeat& hb, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, Heartbeat& hb);
// A Heartbeat frame updated in place: `frame` must hold what encode(arm, h0, frame) wrote for some heartbeat
// h0 and this arm (the leader's host link keeps such a frame); it then holds exactly what
// encode(arm, hb, frame) writes, without clearing the frame's 64 bytes again (~35 instructions of the
// heartbeat's tick on the M4, the tick bench's max; 2026-12-21).
void update_heartbeat(const Heartbeat& hb, hal::CanFrame& frame);
LinkStatus encode(Arm arm, const FaultReport& fault, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, FaultReport& fault);
LinkStatus encode(const Estop& estop, hal::CanFrame& frame);
LinkStatus decode(const hal::CanFrame& frame, Estop& estop);
LinkStatus encode(Arm arm, const ShcCommand& cmd, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, ShcCommand& cmd);
LinkStatus encode(Arm arm, const LimitsUpdate& cmd, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, LimitsUpdate& cmd);
LinkStatus encode(Arm arm, const NeutralUpdate& cmd, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, NeutralUpdate& cmd);
LinkStatus encode(Arm arm, const TimeSyncRequest& m, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, TimeSyncRequest& m);
LinkStatus encode(Arm arm, const TimeSyncReply& m, hal::CanFrame& frame);
LinkStatus decode(Arm arm, const hal::CanFrame& frame, TimeSyncReply& m);

// Classic-CAN fallback: the positions of one state in three 8-byte frames (A: joints 1-3, B: 4-6, C: 7-9),
// each with the low byte of the state's sequence so the host can tell the three of one tick apart.
LinkStatus encode_classic(Arm arm, const LeaderState& state, std::array<hal::CanFrame, 3>& frames);
// Assembles the three frames of one tick: feed each frame as it comes; complete() once A, B and C of the same
// sequence byte arrived.
class ClassicStateAssembler {
 public:
  explicit ClassicStateAssembler(Arm arm) : arm_(arm) {}
  LinkStatus feed(const hal::CanFrame& frame);
  bool complete() const { return have_ == 0b111; }
  std::uint8_t sequence_low() const { return sequence_; }
  const std::array<float, kLinkJoints>& position_rad() const { return position_rad_; }

 private:
  Arm arm_;
  std::uint8_t have_ = 0;
  std::uint8_t sequence_ = 0;
  std::array<float, kLinkJoints> position_rad_{};
};

}  // namespace airec::link
