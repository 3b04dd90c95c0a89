#include "airec/link/follower_link.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace airec::link {
namespace {

FollowerCommand sample_command() {
  FollowerCommand c;
  c.state = FollowerCommandState::kEngaged;
  c.sequence = 0xA55A;
  c.leader_time_us = 987654321;
  c.channel_count = 9;
  for (int i = 0; i < 9; ++i) {
    c.target_rad[static_cast<std::size_t>(i)] = -2.9 + 0.7 * i;
    c.current_limit_A[static_cast<std::size_t>(i)] = 0.5 + 0.25 * i;
  }
  c.clipped_mask = 0b100000101;
  return c;
}

TEST(FollowerLink, CommandRoundTripsWithinTheWireResolution) {
  const FollowerCommand in = sample_command();
  hal::CanFrame f;
  ASSERT_EQ(encode(Arm::kRight, in, f), LinkStatus::kOk);
  EXPECT_EQ(f.id, 0x220u);
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(f.length_bytes, 48);
  EXPECT_TRUE(hal::is_valid_length(true, f.length_bytes));
  FollowerCommand out;
  ASSERT_EQ(decode(Arm::kRight, f, out), LinkStatus::kOk);
  EXPECT_EQ(out.state, in.state);
  EXPECT_EQ(out.sequence, in.sequence);
  EXPECT_EQ(out.leader_time_us, in.leader_time_us);
  EXPECT_EQ(out.channel_count, 9);
  EXPECT_EQ(out.clipped_mask, in.clipped_mask);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_NEAR(out.target_rad[i], in.target_rad[i], 0.5e-4) << i;
    EXPECT_NEAR(out.current_limit_A[i], in.current_limit_A[i], 0.5e-3) << i;
  }
  EXPECT_EQ(decode(Arm::kLeft, f, out), LinkStatus::kWrongId);
}

TEST(FollowerLink, CommandEncoderRefusesWhatDoesNotFitInsteadOfWrapping) {
  FollowerCommand c = sample_command();
  hal::CanFrame f;
  c.target_rad[3] = 3.3;  // beyond +-3.2767 rad
  EXPECT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kOutOfRange);
  c = sample_command();
  c.target_rad[0] = std::nan("");
  EXPECT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kOutOfRange);
  c = sample_command();
  c.current_limit_A[2] = -0.1;
  EXPECT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kOutOfRange);
  c = sample_command();
  c.channel_count = 10;
  EXPECT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kBadValue);
  c = sample_command();
  c.channel_count = 4;  // the clipped mask names channels 5 and 8
  EXPECT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kBadValue);
}

// The named ranges are the encoder's: their ends encode and decode back, one LSB beyond is refused.
TEST(FollowerLink, TheNamedWireRangesAreWhatTheCommandEncoderTakes) {
  EXPECT_NEAR(kFollowerMaxPosition_rad, 3.2767, 1e-12);
  EXPECT_NEAR(kFollowerMaxCurrent_A, 65.535, 1e-12);
  hal::CanFrame f;
  FollowerCommand out;
  for (const double sign : {1.0, -1.0}) {
    FollowerCommand c = sample_command();
    c.target_rad[0] = sign * kFollowerMaxPosition_rad;
    c.current_limit_A[0] = kFollowerMaxCurrent_A;
    ASSERT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kOk);
    ASSERT_EQ(decode(Arm::kLeft, f, out), LinkStatus::kOk);
    EXPECT_NEAR(out.target_rad[0], sign * kFollowerMaxPosition_rad, 1e-12);
    EXPECT_NEAR(out.current_limit_A[0], kFollowerMaxCurrent_A, 1e-12);
    c.target_rad[0] = sign * (kFollowerMaxPosition_rad + kFollowerPositionPerLsb_rad);
    EXPECT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kOutOfRange);
  }
  FollowerCommand c = sample_command();
  c.current_limit_A[0] = kFollowerMaxCurrent_A + kFollowerCurrentPerLsb_A;
  EXPECT_EQ(encode(Arm::kLeft, c, f), LinkStatus::kOutOfRange);
}

TEST(FollowerLink, CommandDecoderRefusesMalformedFrames) {
  FollowerCommand c = sample_command();
  c.channel_count = 5;
  c.clipped_mask = 0b101;
  hal::CanFrame good;
  ASSERT_EQ(encode(Arm::kLeft, c, good), LinkStatus::kOk);
  FollowerCommand out;
  auto mutated = [&](auto change) {
    hal::CanFrame f = good;
    change(f);
    return decode(Arm::kLeft, f, out);
  };
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.data[0] = 2; }), LinkStatus::kBadVersion);
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.fd = false; }), LinkStatus::kWrongFormat);
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.extended = true; }), LinkStatus::kWrongFormat);
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.length_bytes = 64; }), LinkStatus::kWrongLength);
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.data[1] = 0x55; }), LinkStatus::kBadValue);       // state 5
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.data[1] = 0x02; }), LinkStatus::kBadValue);       // 0 channels
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.data[8 + 2 * 6] = 1; }), LinkStatus::kBadValue);  // beyond count
  EXPECT_EQ(mutated([](hal::CanFrame& f) { f.data[47] = 1; }), LinkStatus::kBadValue);
  EXPECT_EQ(mutated([](hal::CanFrame& f) {
              f.data[8] = 0x00;
              f.data[9] = 0x80;
            }),
            LinkStatus::kBadValue);  // "not available" is no target
  EXPECT_EQ(decode(Arm::kLeft, good, out), LinkStatus::kOk);
}

TEST(FollowerLink, StateRoundTripsAndKeepsMissingReadingsMissing) {
  FollowerState in;
  in.sequence = 7;
  in.torque_on = true;
  in.channel_count = 9;
  for (int i = 0; i < 9; ++i) in.position_rad[static_cast<std::size_t>(i)] = 0.1 * i - 0.4;
  in.position_rad[2] = std::nan("");
  hal::CanFrame f;
  ASSERT_EQ(encode(Arm::kLeft, in, f), LinkStatus::kOk);
  EXPECT_EQ(f.id, 0x201u);
  EXPECT_EQ(f.length_bytes, 24);
  FollowerState out;
  ASSERT_EQ(decode(Arm::kLeft, f, out), LinkStatus::kOk);
  EXPECT_TRUE(out.torque_on);
  EXPECT_FALSE(out.fault);
  EXPECT_EQ(out.sequence, 7);
  EXPECT_TRUE(std::isnan(out.position_rad[2]));
  EXPECT_NEAR(out.position_rad[8], 0.4, 1e-4);
  f.data[1] |= 0x04;  // reserved flag bit
  EXPECT_EQ(decode(Arm::kLeft, f, out), LinkStatus::kBadValue);
}

TEST(FollowerLink, BridgeControlIsGuardedByItsMagic) {
  hal::CanFrame f;
  ASSERT_EQ(encode(BridgeControl{BridgeControlCommand::kEngage, 0b10}, f), LinkStatus::kOk);
  EXPECT_EQ(f.id, kBridgeControlId);
  EXPECT_FALSE(f.fd);
  EXPECT_LT(f.id, kArmBaseId[0]);  // wins arbitration against every state frame, after the e-stop
  EXPECT_GT(f.id, kEstopId);
  BridgeControl c;
  ASSERT_EQ(decode(f, c), LinkStatus::kOk);
  EXPECT_EQ(c.command, BridgeControlCommand::kEngage);
  EXPECT_EQ(c.arm_mask, 0b10);
  hal::CanFrame bad = f;
  bad.data[0] = 0;
  EXPECT_EQ(decode(bad, c), LinkStatus::kBadValue);
  bad = f;
  bad.data[2] = 0b100;
  EXPECT_EQ(decode(bad, c), LinkStatus::kBadValue);
  EXPECT_EQ(encode(BridgeControl{BridgeControlCommand::kEngage, 0}, f), LinkStatus::kBadValue);
  // SHC on / off (3, 4) are commands too; 5 is not.
  for (const auto cmd : {BridgeControlCommand::kShcOn, BridgeControlCommand::kShcOff}) {
    ASSERT_EQ(encode(BridgeControl{cmd, 0b11}, f), LinkStatus::kOk);
    ASSERT_EQ(decode(f, c), LinkStatus::kOk);
    EXPECT_EQ(c.command, cmd);
  }
  EXPECT_EQ(f.data[1], 4);
  f.data[1] = 5;
  EXPECT_EQ(decode(f, c), LinkStatus::kBadValue);
  EXPECT_EQ(encode(BridgeControl{static_cast<BridgeControlCommand>(5), 0b11}, f), LinkStatus::kBadValue);
}

TEST(FollowerLink, RawTargetRecordKeepsExactFloatsIncludingNaN) {
  RawTargetRecord in;
  in.state = FollowerCommandState::kEngaging;
  in.sequence = 42;
  in.channel_count = 9;
  for (int i = 0; i < 9; ++i) in.raw_rad[static_cast<std::size_t>(i)] = 12.5f * static_cast<float>(i) - 50.f;
  in.raw_rad[1] = std::nanf("");
  in.clipped_mask = 0x1FF;
  hal::CanFrame f;
  ASSERT_EQ(encode(Arm::kRight, in, f), LinkStatus::kOk);
  EXPECT_EQ(f.id, 0x230u);
  RawTargetRecord out;
  ASSERT_EQ(decode(Arm::kRight, f, out), LinkStatus::kOk);
  EXPECT_EQ(out.raw_rad[8], in.raw_rad[8]);  // far outside any limit: the log keeps it as it was
  EXPECT_TRUE(std::isnan(out.raw_rad[1]));
  EXPECT_EQ(out.clipped_mask, 0x1FF);
  FollowerCommand not_a_command;
  EXPECT_EQ(decode(Arm::kRight, f, not_a_command), LinkStatus::kWrongId);
}

}  // namespace
}  // namespace airec::link
