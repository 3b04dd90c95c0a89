#include "airec/link/follower_link.hpp"

#include <cmath>
#include <cstring>

#include "airec/link/wire_fields.hpp"

namespace airec::link {
namespace {

using hal::CanFrame;
using namespace wire;

constexpr std::uint8_t kCommandLength = 48;
constexpr std::uint8_t kStateLength = 24;
constexpr std::uint8_t kControlLength = 4;
constexpr std::uint8_t kControlMagic = 0xB7;
constexpr std::uint8_t kMaxCommandState = static_cast<std::uint8_t>(FollowerCommandState::kEstop);

bool valid_channel_count(int n) {
  return n >= 1 && n <= kFollowerChannels;
}

// Bits above the channel count must be clear: a set one would name a channel that does not exist.
bool mask_fits(std::uint16_t mask, int channels) {
  return (mask >> channels) == 0;
}

}  // namespace

// FollowerCommand, FD 48 bytes: 0 version | 1 bits 0-3 state, bits 4-7 channel count | 2-3 sequence |
// 4-7 leader time us | 8-25 9 x int16 targets (1e-4 rad) | 26-43 9 x uint16 current limits (1 mA) |
// 44-45 clipped mask | 46-47 reserved (0). Channels beyond the count are 0 on the wire.
LinkStatus encode(Arm arm, const FollowerCommand& c, CanFrame& f) {
  start(f, follower_frame_id(arm, FollowerMessage::kCommand), true, kCommandLength);
  if (!valid_channel_count(c.channel_count) || static_cast<std::uint8_t>(c.state) > kMaxCommandState ||
      !mask_fits(c.clipped_mask, c.channel_count))
    return LinkStatus::kBadValue;
  f.data[0] = kProtocolVersion;
  f.data[1] = static_cast<std::uint8_t>(static_cast<unsigned>(c.state) |
                                        (static_cast<unsigned>(c.channel_count) << 4));
  put_u16(f, 2, c.sequence);
  put_u32(f, 4, c.leader_time_us);
  for (int i = 0; i < c.channel_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    std::int16_t q = 0;
    if (!to_i16(c.target_rad[k], kFollowerPositionPerLsb_rad, q)) return LinkStatus::kOutOfRange;
    const double ma = std::round(c.current_limit_A[k] / kFollowerCurrentPerLsb_A);
    if (!(ma >= 0.0 && ma <= kU16MaxLsb)) return LinkStatus::kOutOfRange;
    put_u16(f, 8 + 2 * i, static_cast<std::uint16_t>(q));
    put_u16(f, 26 + 2 * i, static_cast<std::uint16_t>(ma));
  }
  put_u16(f, 44, c.clipped_mask);
  return LinkStatus::kOk;
}

LinkStatus decode(Arm arm, const CanFrame& f, FollowerCommand& c) {
  const LinkStatus s = check(f, follower_frame_id(arm, FollowerMessage::kCommand), true, kCommandLength);
  if (s != LinkStatus::kOk) return s;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  FollowerCommand out;
  const std::uint8_t state = f.data[1] & 0x0F;
  out.channel_count = f.data[1] >> 4;
  out.clipped_mask = get_u16(f, 44);
  if (state > kMaxCommandState || !valid_channel_count(out.channel_count) ||
      !mask_fits(out.clipped_mask, out.channel_count) || f.data[46] != 0 || f.data[47] != 0)
    return LinkStatus::kBadValue;
  out.state = static_cast<FollowerCommandState>(state);
  out.sequence = get_u16(f, 2);
  out.leader_time_us = get_u32(f, 4);
  for (int i = 0; i < kFollowerChannels; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const std::int16_t q = get_i16(f, 8 + 2 * i);
    const std::uint16_t ma = get_u16(f, 26 + 2 * i);
    if (i >= out.channel_count) {
      if (q != 0 || ma != 0) return LinkStatus::kBadValue;
      continue;
    }
    if (q == INT16_MIN) return LinkStatus::kBadValue;  // a target is never "not available"
    out.target_rad[k] = q * kFollowerPositionPerLsb_rad;
    out.current_limit_A[k] = ma * kFollowerCurrentPerLsb_A;
  }
  c = out;
  return LinkStatus::kOk;
}

// FollowerState, FD 24 bytes: 0 version | 1 bit 0 torque on, bit 1 fault, bits 4-7 channel count |
// 2-3 sequence | 4-21 9 x int16 positions (1e-4 rad; 0x8000 not available) | 22-23 reserved (0).
LinkStatus encode(Arm arm, const FollowerState& s, CanFrame& f) {
  start(f, follower_frame_id(arm, FollowerMessage::kState), true, kStateLength);
  if (!valid_channel_count(s.channel_count)) return LinkStatus::kBadValue;
  f.data[0] = kProtocolVersion;
  f.data[1] = static_cast<std::uint8_t>((s.torque_on ? 1u : 0u) | (s.fault ? 2u : 0u) |
                                        (static_cast<unsigned>(s.channel_count) << 4));
  put_u16(f, 2, s.sequence);
  for (int i = 0; i < s.channel_count; ++i) {
    std::int16_t q = kNotAvailable;
    const double v = s.position_rad[static_cast<std::size_t>(i)];
    if (!std::isnan(v) && !to_i16(v, kFollowerPositionPerLsb_rad, q)) return LinkStatus::kOutOfRange;
    put_u16(f, 4 + 2 * i, static_cast<std::uint16_t>(q));
  }
  return LinkStatus::kOk;
}

LinkStatus decode(Arm arm, const CanFrame& f, FollowerState& s) {
  const LinkStatus c = check(f, follower_frame_id(arm, FollowerMessage::kState), true, kStateLength);
  if (c != LinkStatus::kOk) return c;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  FollowerState out;
  out.torque_on = f.data[1] & 1u;
  out.fault = f.data[1] & 2u;
  out.channel_count = f.data[1] >> 4;
  if ((f.data[1] & 0x0C) != 0 || !valid_channel_count(out.channel_count) || f.data[22] != 0 ||
      f.data[23] != 0)
    return LinkStatus::kBadValue;
  out.sequence = get_u16(f, 2);
  for (int i = 0; i < kFollowerChannels; ++i) {
    const std::int16_t q = get_i16(f, 4 + 2 * i);
    if (i >= out.channel_count) {
      if (q != 0) return LinkStatus::kBadValue;
      continue;
    }
    out.position_rad[static_cast<std::size_t>(i)] =
        q == kNotAvailable ? std::nan("") : q * kFollowerPositionPerLsb_rad;
  }
  s = out;
  return LinkStatus::kOk;
}

// BridgeControl, classic 4 bytes: 0 magic 0xB7 | 1 command (1 engage, 2 disengage, 3 SHC on, 4 SHC off) |
// 2 arm mask (bits 0-1) | 3 reserved (0). The magic guards against a stray frame on a high-priority id
// engaging an arm.
LinkStatus encode(const BridgeControl& c, CanFrame& f) {
  start(f, kBridgeControlId, false, kControlLength);
  const auto cmd = static_cast<std::uint8_t>(c.command);
  if (cmd < 1 || cmd > 4 || c.arm_mask == 0 || (c.arm_mask & ~0b11u)) return LinkStatus::kBadValue;
  f.data[0] = kControlMagic;
  f.data[1] = cmd;
  f.data[2] = c.arm_mask;
  return LinkStatus::kOk;
}

LinkStatus decode(const CanFrame& f, BridgeControl& c) {
  const LinkStatus s = check(f, kBridgeControlId, false, kControlLength);
  if (s != LinkStatus::kOk) return s;
  if (f.data[0] != kControlMagic || f.data[1] < 1 || f.data[1] > 4 || f.data[2] == 0 ||
      (f.data[2] & ~0b11u) || f.data[3] != 0)
    return LinkStatus::kBadValue;
  c.command = static_cast<BridgeControlCommand>(f.data[1]);
  c.arm_mask = f.data[2];
  return LinkStatus::kOk;
}

// RawTargetRecord (log only), FD 48 bytes: 0 version | 1 bits 0-3 state, 4-7 channel count | 2-3 sequence |
// 4-39 9 x float32 raw targets (NaN: none) | 40-41 clipped mask | 42-47 reserved (0).
LinkStatus encode(Arm arm, const RawTargetRecord& r, CanFrame& f) {
  start(f, follower_frame_id(arm, FollowerMessage::kRawTargets), true, kCommandLength);
  if (!valid_channel_count(r.channel_count) || static_cast<std::uint8_t>(r.state) > kMaxCommandState ||
      !mask_fits(r.clipped_mask, r.channel_count))
    return LinkStatus::kBadValue;
  f.data[0] = kProtocolVersion;
  f.data[1] = static_cast<std::uint8_t>(static_cast<unsigned>(r.state) |
                                        (static_cast<unsigned>(r.channel_count) << 4));
  put_u16(f, 2, r.sequence);
  for (int i = 0; i < kFollowerChannels; ++i) {
    std::uint32_t bits = 0;
    if (i < r.channel_count) std::memcpy(&bits, &r.raw_rad[static_cast<std::size_t>(i)], sizeof bits);
    put_u32(f, 4 + 4 * i, bits);
  }
  put_u16(f, 40, r.clipped_mask);
  return LinkStatus::kOk;
}

LinkStatus decode(Arm arm, const CanFrame& f, RawTargetRecord& r) {
  const LinkStatus s = check(f, follower_frame_id(arm, FollowerMessage::kRawTargets), true, kCommandLength);
  if (s != LinkStatus::kOk) return s;
  if (f.data[0] != kProtocolVersion) return LinkStatus::kBadVersion;
  RawTargetRecord out;
  const std::uint8_t state = f.data[1] & 0x0F;
  out.channel_count = f.data[1] >> 4;
  out.clipped_mask = get_u16(f, 40);
  if (state > kMaxCommandState || !valid_channel_count(out.channel_count) ||
      !mask_fits(out.clipped_mask, out.channel_count))
    return LinkStatus::kBadValue;
  for (int i = 42; i < kCommandLength; ++i)
    if (f.data[static_cast<std::size_t>(i)] != 0) return LinkStatus::kBadValue;
  out.state = static_cast<FollowerCommandState>(state);
  out.sequence = get_u16(f, 2);
  for (int i = 0; i < out.channel_count; ++i) {
    const std::uint32_t bits = get_u32(f, 4 + 4 * i);
    std::memcpy(&out.raw_rad[static_cast<std::size_t>(i)], &bits, sizeof bits);
  }
  r = out;
  return LinkStatus::kOk;
}

}  // namespace airec::link
