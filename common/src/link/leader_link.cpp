#include "airec/link/leader_link.hpp"

#include <cmath>
#include <cstring>

#include "airec/core/actuator.hpp"
#include "airec/link/leader_state_parts.hpp"
#include "airec/link/wire_fields.hpp"

namespace airec::link {
namespace {

using hal::CanFrame;

using namespace wire;

// A scaled value into int16, refusing what does not fit; NaN means "not available". Rounds half away from
// zero, bit-identical to std::round(value / per_lsb) (tests/unit/link: every half-LSB and its neighbours),
// without newlib's roundf call: ~16 instructions on the Cortex-M4F, and the LeaderState encode made 18 of
// them per tick (docs/firmware.md, "Instructions per tick").
bool scale(float value, float per_lsb, std::int16_t& out) {
  const float x = value / per_lsb;
  // round(x) in (-32768, 32767] exactly when |x| < 32767.5 (round(-32767.5) is -32768, refused as before);
  // 32767.5 is kI16MaxLsb + 0.5, exact in float.
  // NaN and +-inf fail it too, so the common case costs one test. That bound is below 2^23, the rounding's
  // precondition.
  if (!(std::fabs(x) < static_cast<float>(kI16MaxLsb) + 0.5f)) {
    if (!std::isnan(value)) return false;
    out = kNotAvailable;
    return true;
  }
  out = static_cast<std::int16_t>(core::detail::round_half_away_from_zero_to_int_below_2p23(x));
  return true;
}
float unscale(std::int16_t raw, float per_lsb) {
  return raw == kNotAvailable ? std::nanf("") : static_cast<float>(raw) * per_lsb;
}

constexpr std::uint8_t kMaxAppState = static_cast<std::uint8_t>(LeaderAppState::kSafeState);
constexpr int kStateLength = 64;
constexpr int kLimitsLength = 20;

}  // namespace

const char* to_string(LinkStatus s) {
  switch (s) {
    case LinkStatus::kOk:
      return "ok";
    case LinkStatus::kWrongId:
      return "not this message's CAN id";
    case LinkStatus::kWrongFormat:
      return "wrong frame format (FD/classic or extended id)";
    case LinkStatus::kWrongLength:
      return "wrong data length";
    case LinkStatus::kBadVersion:
      return "unsupported protocol version";
    case LinkStatus::kBadValue:
      return "field out of range";
    case LinkStatus::kOutOfRange:
      return "value does not fit the wire format";
  }
  return "unknown";
}

// LeaderState, 64 bytes: 0 version | 1 flags (bit 0 SHC on, 1 transitioning, 2 feed-forward, 3 servo-native,
// 4-7 app state) | 2-3 sequence | 4-7 leader time us | 8-9 fault flags | 10-27 positions | 28-45 velocities |
// 46-63 currents, 9 x int16 each.
namespace leader_state_parts {

void encode_header(Arm arm, const LeaderState& s, CanFrame& f) {
  // Every one of the 64 data bytes is written by the header and the nine slots, so the frame's header is set
  // without start()'s clearing of the data (the encode runs every tick on the leader, within its
  // instruction budget).
  f.id = frame_id(arm, Message::kLeaderState);
  f.extended = false;
  f.fd = true;
  f.bit_rate_switch = true;
  f.length_bytes = kStateLength;
  static_assert(kStateLength == hal::kCanFdMaxBytes && kCurrentsAt + 2 * kLinkJoints == kStateLength &&
                    kVelocitiesAt == kPositionsAt + 2 * kLinkJoints &&
                    kCurrentsAt == kVelocitiesAt + 2 * kLinkJoints && kPositionsAt == 10,
                "the header and the slots cover the whole frame");
  f.data[0] = kProtocolVersion;
  f.data[1] = static_cast<std::uint8_t>((s.shc_enabled ? 1u : 0u) | (s.shc_transitioning ? 2u : 0u) |
                                        (s.gravity_feedforward ? 4u : 0u) | (s.servo_native ? 8u : 0u) |
                                        (static_cast<unsigned>(s.app_state) << 4));
  put_u16(f, 2, s.sequence);
  put_u32(f, 4, s.leader_time_us);
  put_u16(f, 8, s.fault_flags);
}

bool put(CanFrame& f, int j, float position_rad, float velocity_rad_s, std::int16_t current_lsb) {
  std::int16_t p = 0, v = 0;
  if (!scale(position_rad, kPositionPerLsb_rad, p) || !scale(velocity_rad_s, kVelocityPerLsb_rad_s, v))
    return false;
  put_u16(f, kPositionsAt + 2 * j, static_cast<std::uint16_t>(p));
  put_u16(f, kVelocitiesAt + 2 * j, static_cast<std::uint16_t>(v));
  put_u16(f, kCurrentsAt + 2 * j, static_cast<std::uint16_t>(current_lsb));
  return true;
}

}  // namespace leader_state_parts

LinkStatus encode(Arm arm, const LeaderState& s, CanFrame& f) {
  leader_state_parts::encode_header(arm, s, f);
  for (int j = 0; j < kLinkJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (!leader_state_parts::put(f, j, s.position_rad[k], s.velocity_rad_s[k], s.current_lsb[k]))
      return LinkStatus::kOutOfRange;
  }
  return LinkStatus::kOk;
}

LinkStatus decode(Arm arm, const CanFrame& f, LeaderState& s) {
  const LinkStatus c = check(f, frame_id(arm, Message::kLeaderState), true, kStateLength);
  if (c != LinkStatus::kOk) return c;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  const std::uint8_t app = static_cast<std::uint8_t>(f.data[1] >> 4);
  if (app > kMaxAppState) return LinkStatus::kBadValue;
  LeaderState out;
  out.shc_enabled = f.data[1] & 1u;
  out.shc_transitioning = f.data[1] & 2u;
  out.gravity_feedforward = f.data[1] & 4u;
  out.servo_native = f.data[1] & 8u;
  out.app_state = static_cast<LeaderAppState>(app);
  out.sequence = get_u16(f, 2);
  out.leader_time_us = get_u32(f, 4);
  out.fault_flags = get_u16(f, 8);
  for (int j = 0; j < kLinkJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    out.position_rad[k] = unscale(get_i16(f, 10 + 2 * j), kPositionPerLsb_rad);
    out.velocity_rad_s[k] = unscale(get_i16(f, 28 + 2 * j), kVelocityPerLsb_rad_s);
    out.current_lsb[k] = get_i16(f, 46 + 2 * j);
  }
  s = out;
  return LinkStatus::kOk;
}

// Heartbeat, 8 bytes: 0 version | 1 app state | 2-3 sequence | 4-7 uptime ms.
LinkStatus encode(Arm arm, const Heartbeat& h, CanFrame& f) {
  start(f, frame_id(arm, Message::kHeartbeat), false, 8);
  f.data[0] = kProtocolVersion;
  update_heartbeat(h, f);
  return LinkStatus::kOk;
}
void update_heartbeat(const Heartbeat& h, CanFrame& f) {
  // Every byte encode() writes but the header's and the version, which are the same for every heartbeat.
  f.data[1] = static_cast<std::uint8_t>(h.app_state);
  put_u16(f, 2, h.sequence);
  put_u32(f, 4, h.uptime_ms);
}
LinkStatus decode(Arm arm, const CanFrame& f, Heartbeat& h) {
  const LinkStatus c = check(f, frame_id(arm, Message::kHeartbeat), false, 8);
  if (c != LinkStatus::kOk) return c;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  if (f.data[1] > kMaxAppState) return LinkStatus::kBadValue;
  h.app_state = static_cast<LeaderAppState>(f.data[1]);
  h.sequence = get_u16(f, 2);
  h.uptime_ms = get_u32(f, 4);
  return LinkStatus::kOk;
}

// Fault, 8 bytes: 0-1 fault flags | 2-3 joint mask | 4-7 leader time us.
// Fault, 8 bytes: 0-1 fault flags | 2-3 joint mask (bits 0-8), or with kFaultCalibrationInvalid the boot
// report: bits 0-3 boot fault, bits 4-7 joint at fault + 1 (0: none), bits 8-15 detail | 4-7 leader time.
LinkStatus encode(Arm arm, const FaultReport& r, CanFrame& f) {
  const bool boot_report = (r.fault_flags & kFaultCalibrationInvalid) != 0;
  std::uint16_t field = r.joint_mask;
  if (boot_report) {
    if (r.joint_mask != 0 || r.boot_fault > 0xF || r.boot_joint < -1 || r.boot_joint > 14)
      return LinkStatus::kBadValue;
    field = static_cast<std::uint16_t>(r.boot_fault | ((r.boot_joint + 1) << 4) | (r.boot_detail << 8));
  } else if ((r.joint_mask >> kLinkJoints) != 0) {
    return LinkStatus::kBadValue;
  }
  start(f, frame_id(arm, Message::kFault), false, 8);
  put_u16(f, 0, r.fault_flags);
  put_u16(f, 2, field);
  put_u32(f, 4, r.leader_time_us);
  return LinkStatus::kOk;
}
LinkStatus decode(Arm arm, const CanFrame& f, FaultReport& r) {
  const LinkStatus c = check(f, frame_id(arm, Message::kFault), false, 8);
  if (c != LinkStatus::kOk) return c;
  FaultReport out;
  out.fault_flags = get_u16(f, 0);
  const std::uint16_t field = get_u16(f, 2);
  if ((out.fault_flags & kFaultCalibrationInvalid) != 0) {
    out.boot_fault = static_cast<std::uint8_t>(field & 0xFu);
    out.boot_joint = static_cast<std::int8_t>(((field >> 4) & 0xFu) - 1);
    out.boot_detail = static_cast<std::uint8_t>(field >> 8);
  } else {
    out.joint_mask = field;
    if (out.joint_mask >> kLinkJoints) return LinkStatus::kBadValue;
  }
  out.leader_time_us = get_u32(f, 4);
  r = out;
  return LinkStatus::kOk;
}

// E-stop, 4 bytes: 0 magic 0xE5 | 1 latch (1) or reset (0) | 2-3 sequence. The magic guards against a stray
// frame on id 1 latching (or worse, resetting) the stop.
constexpr std::uint8_t kEstopMagic = 0xE5;
LinkStatus encode(const Estop& e, CanFrame& f) {
  start(f, kEstopId, false, 4);
  f.data[0] = kEstopMagic;
  f.data[1] = e.latch ? 1 : 0;
  put_u16(f, 2, e.sequence);
  return LinkStatus::kOk;
}
LinkStatus decode(const CanFrame& f, Estop& e) {
  const LinkStatus c = check(f, kEstopId, false, 4);
  if (c != LinkStatus::kOk) return c;
  if (f.data[0] != kEstopMagic || f.data[1] > 1) return LinkStatus::kBadValue;
  e.latch = f.data[1] == 1;
  e.sequence = get_u16(f, 2);
  return LinkStatus::kOk;
}

// SHC command, 8 bytes: 0 version | 1 enable (0/1) | 2 feed-forward (0, 1, 0xFF unchanged) | 3 reserved 0 |
// 4-5 joint enable mask | 6-7 reserved 0.
LinkStatus encode(Arm arm, const ShcCommand& m, CanFrame& f) {
  if (m.gravity_feedforward > 1 && m.gravity_feedforward != 0xFF) return LinkStatus::kOutOfRange;
  start(f, frame_id(arm, Message::kShcCommand), false, 8);
  f.data[0] = kProtocolVersion;
  f.data[1] = m.enable ? 1 : 0;
  f.data[2] = m.gravity_feedforward;
  put_u16(f, 4, m.joint_enable_mask);
  return LinkStatus::kOk;
}
LinkStatus decode(Arm arm, const CanFrame& f, ShcCommand& m) {
  const LinkStatus c = check(f, frame_id(arm, Message::kShcCommand), false, 8);
  if (c != LinkStatus::kOk) return c;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  if (f.data[1] > 1 || (f.data[2] > 1 && f.data[2] != 0xFF) || f.data[3] != 0 || get_u16(f, 6) != 0)
    return LinkStatus::kBadValue;
  m.enable = f.data[1] == 1;
  m.gravity_feedforward = f.data[2];
  m.joint_enable_mask = get_u16(f, 4);
  return LinkStatus::kOk;
}

// Limits and neutral updates, FD 20 bytes: 0 version | 1-3 reserved 0 | 4-19 eight uint16 (L, 1e-4 N.m) or
// int16 (qn, 1e-4 rad). The leader still validates them against its model before use.
LinkStatus encode(Arm arm, const LimitsUpdate& m, CanFrame& f) {
  start(f, frame_id(arm, Message::kLimitsUpdate), true, kLimitsLength);
  f.data[0] = kProtocolVersion;
  for (int j = 0; j < 8; ++j) {
    const float lsb = std::round(m.limit_Nm[static_cast<std::size_t>(j)] / kLimitPerLsb_Nm);
    if (!(lsb >= 0.0f && lsb <= static_cast<float>(kU16MaxLsb))) return LinkStatus::kOutOfRange;
    put_u16(f, 4 + 2 * j, static_cast<std::uint16_t>(lsb));
  }
  return LinkStatus::kOk;
}
LinkStatus decode(Arm arm, const CanFrame& f, LimitsUpdate& m) {
  const LinkStatus c = check(f, frame_id(arm, Message::kLimitsUpdate), true, kLimitsLength);
  if (c != LinkStatus::kOk) return c;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  if (f.data[1] | f.data[2] | f.data[3]) return LinkStatus::kBadValue;
  for (int j = 0; j < 8; ++j)
    m.limit_Nm[static_cast<std::size_t>(j)] = static_cast<float>(get_u16(f, 4 + 2 * j)) * kLimitPerLsb_Nm;
  return LinkStatus::kOk;
}
LinkStatus encode(Arm arm, const NeutralUpdate& m, CanFrame& f) {
  start(f, frame_id(arm, Message::kNeutralUpdate), true, kLimitsLength);
  f.data[0] = kProtocolVersion;
  for (int j = 0; j < 8; ++j) {
    std::int16_t q = 0;
    const float value = m.neutral_rad[static_cast<std::size_t>(j)];
    if (std::isnan(value) || !scale(value, kPositionPerLsb_rad, q)) return LinkStatus::kOutOfRange;
    put_u16(f, 4 + 2 * j, static_cast<std::uint16_t>(q));
  }
  return LinkStatus::kOk;
}
LinkStatus decode(Arm arm, const CanFrame& f, NeutralUpdate& m) {
  const LinkStatus c = check(f, frame_id(arm, Message::kNeutralUpdate), true, kLimitsLength);
  if (c != LinkStatus::kOk) return c;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  if (f.data[1] | f.data[2] | f.data[3]) return LinkStatus::kBadValue;
  for (int j = 0; j < 8; ++j) {
    const std::int16_t raw = get_i16(f, 4 + 2 * j);
    if (raw == kNotAvailable) return LinkStatus::kBadValue;  // a neutral posture has no "unknown" joint
    m.neutral_rad[static_cast<std::size_t>(j)] = static_cast<float>(raw) * kPositionPerLsb_rad;
  }
  return LinkStatus::kOk;
}

// Time sync, 8 bytes each way: request (host time us, sequence), reply (host time echoed, leader time us).
LinkStatus encode(Arm arm, const TimeSyncRequest& m, CanFrame& f) {
  start(f, frame_id(arm, Message::kTimeSyncRequest), false, 8);
  put_u32(f, 0, m.host_time_us);
  put_u32(f, 4, m.sequence);
  return LinkStatus::kOk;
}
LinkStatus decode(Arm arm, const CanFrame& f, TimeSyncRequest& m) {
  const LinkStatus c = check(f, frame_id(arm, Message::kTimeSyncRequest), false, 8);
  if (c != LinkStatus::kOk) return c;
  m.host_time_us = get_u32(f, 0);
  m.sequence = get_u32(f, 4);
  return LinkStatus::kOk;
}
LinkStatus encode(Arm arm, const TimeSyncReply& m, CanFrame& f) {
  start(f, frame_id(arm, Message::kTimeSyncReply), false, 8);
  put_u32(f, 0, m.host_time_us);
  put_u32(f, 4, m.leader_time_us);
  return LinkStatus::kOk;
}
LinkStatus decode(Arm arm, const CanFrame& f, TimeSyncReply& m) {
  const LinkStatus c = check(f, frame_id(arm, Message::kTimeSyncReply), false, 8);
  if (c != LinkStatus::kOk) return c;
  m.host_time_us = get_u32(f, 0);
  m.leader_time_us = get_u32(f, 4);
  return LinkStatus::kOk;
}

// Classic fallback, 8 bytes each: 0 sequence low byte | 1 version | 2-7 three int16 positions.
LinkStatus encode_classic(Arm arm, const LeaderState& s, std::array<CanFrame, 3>& frames) {
  const Message parts[3] = {Message::kClassicStateA, Message::kClassicStateB, Message::kClassicStateC};
  for (int p = 0; p < 3; ++p) {
    CanFrame& f = frames[static_cast<std::size_t>(p)];
    start(f, frame_id(arm, parts[p]), false, 8);
    f.data[0] = static_cast<std::uint8_t>(s.sequence & 0xFF);
    f.data[1] = kProtocolVersion;
    for (int k = 0; k < 3; ++k) {
      std::int16_t q = 0;
      if (!scale(s.position_rad[static_cast<std::size_t>(3 * p + k)], kPositionPerLsb_rad, q))
        return LinkStatus::kOutOfRange;
      put_u16(f, 2 + 2 * k, static_cast<std::uint16_t>(q));
    }
  }
  return LinkStatus::kOk;
}

LinkStatus ClassicStateAssembler::feed(const CanFrame& f) {
  int part = -1;
  for (int p = 0; p < 3; ++p)
    if (f.id == frame_id(arm_, static_cast<Message>(static_cast<int>(Message::kClassicStateA) + p))) part = p;
  if (part < 0) return LinkStatus::kWrongId;
  if (f.extended || f.fd) return LinkStatus::kWrongFormat;
  if (f.length_bytes != 8) return LinkStatus::kWrongLength;
  if (f.data[1] != kProtocolVersion) return LinkStatus::kBadVersion;
  if (have_ == 0b111 || f.data[0] != sequence_) {
    have_ = 0;  // a new tick (or the rest of the old one was lost)
    sequence_ = f.data[0];
  }
  for (int k = 0; k < 3; ++k)
    position_rad_[static_cast<std::size_t>(3 * part + k)] =
        unscale(get_i16(f, 2 + 2 * k), kPositionPerLsb_rad);
  have_ = static_cast<std::uint8_t>(have_ | (1u << part));
  return LinkStatus::kOk;
}

}  // namespace airec::link
