#include "airec/link/leader_link.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace airec::link {
namespace {

LeaderState sample_state() {
  LeaderState s;
  s.sequence = 0xBEEF;
  s.leader_time_us = 123456789;
  s.shc_enabled = true;
  s.gravity_feedforward = true;
  s.app_state = LeaderAppState::kRunning;
  s.fault_flags = kFaultJointReadingRejected;
  for (int j = 0; j < kLinkJoints; ++j) {
    s.position_rad[static_cast<std::size_t>(j)] = -1.5f + 0.37f * static_cast<float>(j);
    s.velocity_rad_s[static_cast<std::size_t>(j)] = 0.5f - 0.11f * static_cast<float>(j);
    s.current_lsb[static_cast<std::size_t>(j)] = static_cast<std::int16_t>(-40 + 10 * j);
  }
  s.position_rad[4] = std::nanf("");  // servo 5 gave no reading
  return s;
}

TEST(LeaderLink, StateRoundTripsWithinTheWireResolution) {
  const LeaderState in = sample_state();
  hal::CanFrame f;
  ASSERT_EQ(encode(Arm::kRight, in, f), LinkStatus::kOk);
  EXPECT_EQ(f.id, 0x140u);
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.length_bytes, 64);
  EXPECT_TRUE(hal::is_valid_length(true, f.length_bytes));
  LeaderState out;
  ASSERT_EQ(decode(Arm::kRight, f, out), LinkStatus::kOk);
  EXPECT_EQ(out.sequence, in.sequence);
  EXPECT_EQ(out.leader_time_us, in.leader_time_us);
  EXPECT_TRUE(out.shc_enabled);
  EXPECT_FALSE(out.shc_transitioning);
  EXPECT_TRUE(out.gravity_feedforward);
  EXPECT_EQ(out.app_state, LeaderAppState::kRunning);
  EXPECT_EQ(out.fault_flags, kFaultJointReadingRejected);
  for (std::size_t j = 0; j < kLinkJoints; ++j) {
    if (j == 4) {
      EXPECT_TRUE(std::isnan(out.position_rad[j]));
    } else {
      EXPECT_NEAR(out.position_rad[j], in.position_rad[j], 0.5e-4f);
    }
    EXPECT_NEAR(out.velocity_rad_s[j], in.velocity_rad_s[j], 0.5e-3f);
    EXPECT_EQ(out.current_lsb[j], in.current_lsb[j]);
  }
}

TEST(LeaderLink, DecodersSayWhatIsWrong) {
  hal::CanFrame f;
  ASSERT_EQ(encode(Arm::kLeft, sample_state(), f), LinkStatus::kOk);
  LeaderState s;
  EXPECT_EQ(decode(Arm::kRight, f, s), LinkStatus::kWrongId);  // the other arm's state
  hal::CanFrame g = f;
  g.fd = false;
  EXPECT_EQ(decode(Arm::kLeft, g, s), LinkStatus::kWrongFormat);
  g = f;
  g.length_bytes = 48;
  EXPECT_EQ(decode(Arm::kLeft, g, s), LinkStatus::kWrongLength);
  g = f;
  g.data[0] = 2;
  EXPECT_EQ(decode(Arm::kLeft, g, s), LinkStatus::kBadVersion);
  g = f;
  g.data[1] = 0xF0;  // app state 15
  EXPECT_EQ(decode(Arm::kLeft, g, s), LinkStatus::kBadValue);
  g = f;
  g.extended = true;
  EXPECT_EQ(decode(Arm::kLeft, g, s), LinkStatus::kWrongFormat);
}

TEST(LeaderLink, EncoderRefusesValuesThatDoNotFit) {
  LeaderState s = sample_state();
  s.position_rad[0] = 4.0f;  // beyond +-3.2767 rad
  hal::CanFrame f;
  EXPECT_EQ(encode(Arm::kLeft, s, f), LinkStatus::kOutOfRange);
  s = sample_state();
  s.velocity_rad_s[2] = INFINITY;
  EXPECT_EQ(encode(Arm::kLeft, s, f), LinkStatus::kOutOfRange);
}

// The named ranges are the encoders': their ends encode, one LSB beyond is refused.
TEST(LeaderLink, TheNamedWireRangesAreWhatTheEncodersTake) {
  EXPECT_NEAR(kMaxPosition_rad, 3.2767f, 1e-6f);
  EXPECT_NEAR(kMaxVelocity_rad_s, 32.767f, 1e-5f);
  EXPECT_NEAR(kMaxLimit_Nm, 6.5535f, 1e-6f);
  hal::CanFrame f;
  for (const float sign : {1.0f, -1.0f}) {
    LeaderState s = sample_state();
    s.position_rad[0] = sign * kMaxPosition_rad;
    s.velocity_rad_s[0] = sign * kMaxVelocity_rad_s;
    EXPECT_EQ(encode(Arm::kLeft, s, f), LinkStatus::kOk);
    s.position_rad[0] = sign * (kMaxPosition_rad + kPositionPerLsb_rad);
    EXPECT_EQ(encode(Arm::kLeft, s, f), LinkStatus::kOutOfRange);
    s = sample_state();
    s.velocity_rad_s[0] = sign * (kMaxVelocity_rad_s + kVelocityPerLsb_rad_s);
    EXPECT_EQ(encode(Arm::kLeft, s, f), LinkStatus::kOutOfRange);
  }
  LimitsUpdate m;
  m.limit_Nm.fill(kMaxLimit_Nm);
  ASSERT_EQ(encode(Arm::kLeft, m, f), LinkStatus::kOk);
  LimitsUpdate back;
  ASSERT_EQ(decode(Arm::kLeft, f, back), LinkStatus::kOk);
  EXPECT_NEAR(back.limit_Nm[7], kMaxLimit_Nm, 1e-6f);
  m.limit_Nm[7] = kMaxLimit_Nm + kLimitPerLsb_Nm;
  EXPECT_EQ(encode(Arm::kLeft, m, f), LinkStatus::kOutOfRange);
}

// The encoder's rounding (no roundf since 2026-12-17, for the leader's instruction budget) against the rule
// it replaced, written out here: lsb = std::round(value / per_lsb), refused unless -32768 < lsb <= 32767.
// Every LSB's half-way point and its float neighbours, the LSB itself, and the ends of the range, for the
// positions (1e-4 rad) and the velocities (1e-3 rad/s); the raw int16 on the wire must be what the old rule
// gave, or the frame refused exactly where it refused.
TEST(LeaderLink, StateEncodeRoundsExactlyAsStdRound) {
  auto reference = [](float value, float per_lsb, std::int16_t& raw) {
    const float lsb = std::round(value / per_lsb);
    if (!(lsb > -32768.0f && lsb <= 32767.0f)) return false;
    raw = static_cast<std::int16_t>(lsb);
    return true;
  };
  int checked = 0, refused = 0;
  auto check = [&](float position, float velocity) {
    LeaderState s = sample_state();
    s.position_rad[3] = position;
    s.velocity_rad_s[6] = velocity;
    std::int16_t want_p = 0, want_v = 0;
    const bool fits = reference(position, kPositionPerLsb_rad, want_p) &&
                      reference(velocity, kVelocityPerLsb_rad_s, want_v);
    hal::CanFrame f;
    const LinkStatus st = encode(Arm::kLeft, s, f);
    if (!fits) {
      ++refused;
      return st == LinkStatus::kOutOfRange;
    }
    ++checked;
    const auto raw = [&](int at) {
      return static_cast<std::int16_t>(f.data[static_cast<std::size_t>(at)] |
                                       (f.data[static_cast<std::size_t>(at + 1)] << 8));
    };
    return st == LinkStatus::kOk && raw(10 + 2 * 3) == want_p && raw(28 + 2 * 6) == want_v;
  };
  for (int k = -32770; k <= 32770; ++k) {
    for (const float per_lsb : {kPositionPerLsb_rad, kVelocityPerLsb_rad_s}) {
      const float half = (static_cast<float>(k) + 0.5f) * per_lsb;
      const float on = static_cast<float>(k) * per_lsb;
      for (const float v : {half, std::nextafter(half, 1e9f), std::nextafter(half, -1e9f), on,
                            std::nextafter(on, 1e9f), std::nextafter(on, -1e9f)}) {
        const bool is_position = per_lsb == kPositionPerLsb_rad;
        ASSERT_TRUE(check(is_position ? v : 0.25f, is_position ? 0.5f : v)) << per_lsb << " " << v;
      }
    }
  }
  for (const float v : {3.27675f, -3.27675f, 3.2767f, -3.2768f, -3.27675f, 0.0f, -0.0f, 0.00005f, -0.00005f})
    ASSERT_TRUE(check(v, 0.0f)) << v;
  // Both kinds ran: values within the wire's range, and refusals beyond it.
  EXPECT_GT(checked, 700'000);
  EXPECT_GT(refused, 20);
}

// The state encode writes the whole frame (it no longer clears it first): a frame full of other bytes and a
// fresh one encode to the same header and 64 data bytes.
TEST(LeaderLink, StateEncodeOverwritesEveryByteOfAUsedFrame) {
  const LeaderState in = sample_state();
  hal::CanFrame fresh, used;
  used.id = 0x7FF;
  used.extended = true;
  used.fd = false;
  used.bit_rate_switch = false;
  used.length_bytes = 3;
  used.data.fill(0xA5);
  ASSERT_EQ(encode(Arm::kLeft, in, fresh), LinkStatus::kOk);
  ASSERT_EQ(encode(Arm::kLeft, in, used), LinkStatus::kOk);
  EXPECT_EQ(used.id, fresh.id);
  EXPECT_EQ(used.extended, fresh.extended);
  EXPECT_EQ(used.fd, fresh.fd);
  EXPECT_EQ(used.bit_rate_switch, fresh.bit_rate_switch);
  EXPECT_EQ(used.length_bytes, fresh.length_bytes);
  EXPECT_EQ(used.data, fresh.data);
  LeaderState out;
  EXPECT_EQ(decode(Arm::kLeft, used, out), LinkStatus::kOk);
}

// update_heartbeat on a frame encode() made for another heartbeat of the same arm (the host link's kept
// frame) leaves exactly what encode() writes for the new one: header and all 64 data bytes.
TEST(LeaderLink, HeartbeatUpdatedInPlaceEqualsItsEncode) {
  std::mt19937 rng(20261221);
  const auto random_heartbeat = [&rng] {
    return Heartbeat{static_cast<LeaderAppState>(rng() % 5u), static_cast<std::uint16_t>(rng()),
                     static_cast<std::uint32_t>(rng())};
  };
  for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
    hal::CanFrame kept;
    ASSERT_EQ(encode(arm, Heartbeat{}, kept), LinkStatus::kOk);
    for (int i = 0; i < 10'000; ++i) {
      const Heartbeat h =
          i == 0 ? Heartbeat{LeaderAppState::kSafeState, 0xFFFF, 0xFFFF'FFFFu} : random_heartbeat();
      update_heartbeat(h, kept);
      hal::CanFrame want;
      want.data.fill(0xA5);
      ASSERT_EQ(encode(arm, h, want), LinkStatus::kOk);
      ASSERT_EQ(kept.id, want.id);
      ASSERT_EQ(kept.extended, want.extended);
      ASSERT_EQ(kept.fd, want.fd);
      ASSERT_EQ(kept.bit_rate_switch, want.bit_rate_switch);
      ASSERT_EQ(kept.length_bytes, want.length_bytes);
      ASSERT_EQ(kept.data, want.data) << "heartbeat " << i;
      Heartbeat out;
      ASSERT_EQ(decode(arm, kept, out), LinkStatus::kOk);
      ASSERT_EQ(out.sequence, h.sequence);
      ASSERT_EQ(out.uptime_ms, h.uptime_ms);
    }
  }
}

TEST(LeaderLink, CommandsRoundTripAndRejectReservedBits) {
  hal::CanFrame f;
  ShcCommand c{true, 0, 0x00FF}, c2;
  ASSERT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kLeft, f, c2), LinkStatus::kOk);
  EXPECT_TRUE(c2.enable);
  EXPECT_EQ(c2.gravity_feedforward, 0);
  EXPECT_EQ(c2.joint_enable_mask, 0x00FF);
  f.data[3] = 1;
  EXPECT_EQ(decode(Arm::kLeft, f, c2), LinkStatus::kBadValue);
  EXPECT_EQ(encode(Arm::kLeft, ShcCommand{true, 7, 0}, f), LinkStatus::kOutOfRange);

  LimitsUpdate l, l2;
  for (std::size_t j = 0; j < 8; ++j) l.limit_Nm[j] = 0.205f + 0.01f * static_cast<float>(j);
  ASSERT_EQ(encode(Arm::kRight, l, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kRight, f, l2), LinkStatus::kOk);
  for (std::size_t j = 0; j < 8; ++j) EXPECT_NEAR(l2.limit_Nm[j], l.limit_Nm[j], 0.5e-4f);
  l.limit_Nm[3] = -0.1f;
  EXPECT_EQ(encode(Arm::kRight, l, f), LinkStatus::kOutOfRange);

  NeutralUpdate n, n2;
  for (std::size_t j = 0; j < 8; ++j) n.neutral_rad[j] = -0.5f + 0.1f * static_cast<float>(j);
  ASSERT_EQ(encode(Arm::kLeft, n, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kLeft, f, n2), LinkStatus::kOk);
  EXPECT_NEAR(n2.neutral_rad[7], 0.2f, 1e-4f);
  f.data[4] = 0x00;
  f.data[5] = 0x80;  // "not available" is not a neutral posture
  EXPECT_EQ(decode(Arm::kLeft, f, n2), LinkStatus::kBadValue);
}

TEST(LeaderLink, EstopIsHighestPriorityAndGuarded) {
  hal::CanFrame f;
  ASSERT_EQ(encode(Estop{true, 9}, f), LinkStatus::kOk);
  EXPECT_EQ(f.id, kEstopId);
  EXPECT_LT(f.id, frame_id(Arm::kLeft, Message::kLeaderState));  // wins arbitration
  Estop e;
  ASSERT_EQ(decode(f, e), LinkStatus::kOk);
  EXPECT_TRUE(e.latch);
  f.data[0] = 0;  // a stray frame on id 1 neither latches nor resets
  EXPECT_EQ(decode(f, e), LinkStatus::kBadValue);
}

TEST(LeaderLink, TimeSyncAndHeartbeatAndFault) {
  hal::CanFrame f;
  TimeSyncReply r{111, 222}, r2;
  ASSERT_EQ(encode(Arm::kLeft, r, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kLeft, f, r2), LinkStatus::kOk);
  EXPECT_EQ(r2.host_time_us, 111u);
  EXPECT_EQ(r2.leader_time_us, 222u);
  Heartbeat h{LeaderAppState::kSafeState, 5, 1000}, h2;
  ASSERT_EQ(encode(Arm::kRight, h, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kRight, f, h2), LinkStatus::kOk);
  EXPECT_EQ(h2.app_state, LeaderAppState::kSafeState);
  FaultReport fr{kFaultServoVanished, 1u << 7, 42}, fr2;
  ASSERT_EQ(encode(Arm::kLeft, fr, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kLeft, f, fr2), LinkStatus::kOk);
  EXPECT_EQ(fr2.joint_mask, 1u << 7);
  f.data[3] = 0xFF;  // joints beyond the ninth
  EXPECT_EQ(decode(Arm::kLeft, f, fr2), LinkStatus::kBadValue);
}

// In the safe state the Fault frame's bytes 2-3 carry the boot report instead of a joint mask.
TEST(LeaderLink, FaultFrameCarriesTheBootReportInTheSafeState) {
  hal::CanFrame f;
  FaultReport r;
  r.fault_flags = kFaultCalibrationInvalid;
  r.leader_time_us = 7;
  r.boot_fault = 1;
  r.boot_detail = 9;  // e.g. BlobStatus::kNeutralOutsideLimits
  r.boot_joint = 3;
  ASSERT_EQ(encode(Arm::kLeft, r, f), LinkStatus::kOk);
  EXPECT_EQ(f.length_bytes, 8);
  EXPECT_EQ(f.data[2], 0x41);  // fault 1, joint 3 + 1
  EXPECT_EQ(f.data[3], 9);
  FaultReport d;
  ASSERT_EQ(decode(Arm::kLeft, f, d), LinkStatus::kOk);
  EXPECT_EQ(d.boot_fault, 1);
  EXPECT_EQ(d.boot_detail, 9);
  EXPECT_EQ(d.boot_joint, 3);
  EXPECT_EQ(d.joint_mask, 0);
  EXPECT_EQ(d.leader_time_us, 7u);
  r.boot_joint = -1;
  r.boot_fault = 2;
  ASSERT_EQ(encode(Arm::kLeft, r, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kLeft, f, d), LinkStatus::kOk);
  EXPECT_EQ(d.boot_joint, -1);
  EXPECT_EQ(d.boot_fault, 2);
  // Refused: a joint mask together with the boot report, a joint or fault that does not fit its nibble.
  r.joint_mask = 1;
  EXPECT_EQ(encode(Arm::kLeft, r, f), LinkStatus::kBadValue);
  r.joint_mask = 0;
  r.boot_joint = 15;
  EXPECT_EQ(encode(Arm::kLeft, r, f), LinkStatus::kBadValue);
  r.boot_joint = 0;
  r.boot_fault = 16;
  EXPECT_EQ(encode(Arm::kLeft, r, f), LinkStatus::kBadValue);
  // Without the flag the same bytes are a joint mask, and bits above the ninth joint are refused as before.
  FaultReport plain{kFaultBusRead, 0x1FF, 1};
  ASSERT_EQ(encode(Arm::kLeft, plain, f), LinkStatus::kOk);
  ASSERT_EQ(decode(Arm::kLeft, f, d), LinkStatus::kOk);
  EXPECT_EQ(d.joint_mask, 0x1FF);
  EXPECT_EQ(d.boot_joint, -1);
  plain.joint_mask = 0x200;
  EXPECT_EQ(encode(Arm::kLeft, plain, f), LinkStatus::kBadValue);
}

TEST(LeaderLink, ClassicFallbackCarriesPositionsInThreeFrames) {
  LeaderState s = sample_state();
  std::array<hal::CanFrame, 3> frames;
  ASSERT_EQ(encode_classic(Arm::kLeft, s, frames), LinkStatus::kOk);
  ClassicStateAssembler a(Arm::kLeft);
  for (const auto& f : frames) {
    EXPECT_FALSE(f.fd);
    EXPECT_EQ(f.length_bytes, 8);
    EXPECT_FALSE(a.complete());
    ASSERT_EQ(a.feed(f), LinkStatus::kOk);
  }
  EXPECT_TRUE(a.complete());
  EXPECT_EQ(a.sequence_low(), 0xEF);
  EXPECT_NEAR(a.position_rad()[8], s.position_rad[8], 0.5e-4f);
  EXPECT_TRUE(std::isnan(a.position_rad()[4]));
  // A lost frame: the next tick's A restarts the assembly instead of mixing ticks.
  s.sequence = 0xBEF0;
  ASSERT_EQ(encode_classic(Arm::kLeft, s, frames), LinkStatus::kOk);
  ASSERT_EQ(a.feed(frames[0]), LinkStatus::kOk);
  ASSERT_EQ(a.feed(frames[2]), LinkStatus::kOk);
  EXPECT_FALSE(a.complete());
  EXPECT_EQ(a.feed(frames[1]), LinkStatus::kOk);
  EXPECT_TRUE(a.complete());
}

}  // namespace
}  // namespace airec::link
