// Status decoding: the e-manual's status packets (emanual.robotis.com/docs/en/dxl/protocol2/, section named
// in each test), every kind of malformed packet, unstuffing, and the combined Fast Sync / Fast Bulk Read
// reply.
#include "airec/dxl/packet.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "airec/dxl/control_table.hpp"
#include "airec/dxl/crc.hpp"
#include "airec/dxl/endian.hpp"

namespace airec::dxl {
namespace {

using Bytes = std::vector<std::uint8_t>;

// "Read (0x02)" status: ID 1, Present Position 166.
const Bytes kReadStatus{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55,
                        0x00, 0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0};
// "Ping (0x01)" Example 1 status: model 1030, firmware 38.
const Bytes kPingStatus{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x55, 0x00, 0x06, 0x04, 0x26, 0x65, 0x5D};
// "Write (0x03)" status: no parameters.
const Bytes kWriteStatus{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x55, 0x00, 0xA1, 0x0C};
// "Fast Sync Read (0x8A)" reply: IDs 3, 7, 4, Present Position 166, 2079, 1023.
const Bytes kFastSyncReadReply{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x19, 0x00, 0x55, 0x00, 0x03, 0xA6,
                               0x00, 0x00, 0x00, 0x84, 0x08, 0x00, 0x07, 0x1F, 0x08, 0x00, 0x00,
                               0x16, 0xCA, 0x00, 0x04, 0xFF, 0x03, 0x00, 0x00, 0xD1, 0x9E};
// "Fast Bulk Read (0x9A)" reply: ID 3 position 166, ID 7 PWM 421, ID 4 temperature 31.
const Bytes kFastBulkReadReply{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x14, 0x00, 0x55, 0x00,
                               0x03, 0xA6, 0x00, 0x00, 0x00, 0x67, 0xA4, 0x00, 0x07,
                               0xA5, 0x01, 0x24, 0x74, 0x00, 0x04, 0x1F, 0xD9, 0xC1};

void fix_crc(Bytes& packet) {
  const std::uint16_t crc = crc16(std::span<const std::uint8_t>(packet).first(packet.size() - 2));
  packet[packet.size() - 2] = static_cast<std::uint8_t>(crc & 0xFF);
  packet[packet.size() - 1] = static_cast<std::uint8_t>(crc >> 8);
}

class DxlDecode : public ::testing::Test {
 protected:
  Result decode(const Bytes& packet) { return decode_status(packet, params_, status_); }

  std::array<std::uint8_t, kMaxPacketBytes> params_{};
  StatusPacket status_;
};

TEST_F(DxlDecode, EmanualReadStatus) {
  ASSERT_EQ(decode(kReadStatus), Result::kOk);
  EXPECT_EQ(status_.id, 1);
  EXPECT_EQ(status_.error, 0);
  std::int32_t position = 0;
  ASSERT_TRUE(
      xm::read_signed_field(status_.params, xm::kPresentPosition.address, xm::kPresentPosition, position));
  EXPECT_EQ(position, 166);
}

TEST_F(DxlDecode, EmanualPingStatus) {
  ASSERT_EQ(decode(kPingStatus), Result::kOk);
  ASSERT_EQ(status_.params.size(), 3u);
  EXPECT_EQ(load_u16_le(status_.params.first<2>()), 1030);  // XM430-W210
  EXPECT_EQ(status_.params[2], 38);
}

TEST_F(DxlDecode, EmanualWriteStatusHasNoParams) {
  ASSERT_EQ(decode(kWriteStatus), Result::kOk);
  EXPECT_TRUE(status_.params.empty());
}

TEST_F(DxlDecode, EmanualBulkReadStatuses) {
  // "Bulk Read (0x92)": ID 1 input voltage 119 (11.9 V), ID 2 temperature 36.
  const Bytes voltage{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x06, 0x00, 0x55, 0x00, 0x77, 0x00, 0xC3, 0x69};
  ASSERT_EQ(decode(voltage), Result::kOk);
  std::uint32_t raw = 0;
  ASSERT_TRUE(xm::read_field(status_.params, 144, xm::kPresentInputVoltage, raw));
  EXPECT_EQ(raw, 119u);
  const Bytes temperature{0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x05, 0x00, 0x55, 0x00, 0x24, 0x8B, 0xA9};
  ASSERT_EQ(decode(temperature), Result::kOk);
  EXPECT_EQ(status_.id, 2);
  ASSERT_TRUE(xm::read_field(status_.params, 146, xm::kPresentTemperature, raw));
  EXPECT_EQ(raw, 36u);
}

TEST_F(DxlDecode, ErrorByteCarriesAlertAndErrorNumber) {
  std::array<std::uint8_t, 32> out{};
  const EncodeResult encoded = encode_status(9, kHardwareAlertBit | 0x07, {}, out);
  ASSERT_TRUE(encoded.ok());
  ASSERT_EQ(decode(Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(encoded.size_bytes))),
            Result::kOk);
  EXPECT_TRUE(hardware_alert(status_.error));
  EXPECT_EQ(error_number(status_.error), ErrorNumber::kAccess);
}

TEST_F(DxlDecode, UnstuffsParametersIncludingAfterAnFfErrorByte) {
  // ERR = FF (alert + 0x7F) and params FF FD ...: the pattern starts in ERR, so the stuffed FD follows the
  // first parameter pair. Also a pattern at the very end of the parameters.
  const Bytes params{0xFF, 0xFD, 0x01, 0xFF, 0xFF, 0xFD};
  std::array<std::uint8_t, 64> out{};
  const EncodeResult encoded = encode_status(4, 0xFF, params, out);
  ASSERT_TRUE(encoded.ok());
  EXPECT_EQ(encoded.size_bytes, 7u + 1 + 1 + params.size() + 2 + 2);  // two stuffed FD
  ASSERT_EQ(decode(Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(encoded.size_bytes))),
            Result::kOk);
  EXPECT_EQ(status_.error, 0xFF);
  EXPECT_EQ(Bytes(status_.params.begin(), status_.params.end()), params);
}

TEST_F(DxlDecode, BadHeaderAtEachOfItsBytes) {
  for (std::size_t i = 0; i < kHeaderBytes; ++i) {
    Bytes packet = kReadStatus;
    packet[i] ^= 0x01;
    EXPECT_EQ(decode(packet), Result::kBadHeader) << i;
  }
  EXPECT_EQ(decode(Bytes{0x00}), Result::kBadHeader);
}

TEST_F(DxlDecode, BadIds) {
  for (const std::uint8_t id : {std::uint8_t{0xFD}, std::uint8_t{0xFF}}) {
    Bytes packet = kReadStatus;
    packet[kIdIndex] = id;
    fix_crc(packet);
    EXPECT_EQ(decode(packet), Result::kBadId);
  }
}

TEST_F(DxlDecode, LengthFieldTooShort) {
  // LEN 2: shorter than INST + CRC.
  Bytes tiny{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x02, 0x00, 0x55, 0x00};
  fix_crc(tiny);
  EXPECT_EQ(decode(tiny), Result::kLengthTooShort);
  // LEN 3: a frame, but a status needs the ERR byte.
  Bytes no_error{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x55, 0x00, 0x00};
  fix_crc(no_error);
  EXPECT_EQ(decode(no_error), Result::kLengthTooShort);
}

TEST_F(DxlDecode, LengthFieldTooLong) {
  Bytes packet = kReadStatus;
  packet[kLengthLowIndex] = 0xFF;
  packet[kLengthHighIndex] = 0xFF;
  EXPECT_EQ(decode(packet), Result::kLengthTooLong);
  packet[kLengthLowIndex] = static_cast<std::uint8_t>((kMaxLengthField + 1) & 0xFF);
  packet[kLengthHighIndex] = static_cast<std::uint8_t>((kMaxLengthField + 1) >> 8);
  EXPECT_EQ(decode(packet), Result::kLengthTooLong);
}

TEST_F(DxlDecode, LengthFieldDisagreesWithBytesGiven) {
  Bytes longer_than_given = kReadStatus;
  longer_than_given[kLengthLowIndex] += 1;
  EXPECT_EQ(decode(longer_than_given), Result::kTruncated);
  Bytes trailing = kReadStatus;
  trailing.push_back(0x00);
  EXPECT_EQ(decode(trailing), Result::kLengthMismatch);
}

TEST_F(DxlDecode, TruncatedAtEveryLength) {
  for (std::size_t size = 0; size < kReadStatus.size(); ++size) {
    const Bytes prefix(kReadStatus.begin(), kReadStatus.begin() + static_cast<std::ptrdiff_t>(size));
    EXPECT_EQ(decode(prefix), Result::kTruncated) << size;
  }
}

TEST_F(DxlDecode, CrcMismatch) {
  Bytes packet = kReadStatus;
  packet.back() ^= 0x01;
  EXPECT_EQ(decode(packet), Result::kCrcMismatch);
}

// For a packet a Receiver already CRC-checked the CRC is not computed again; every other check still holds.
TEST_F(DxlDecode, AlreadyVerifiedSkipsOnlyTheCrc) {
  Bytes packet = kReadStatus;
  packet.back() ^= 0x01;
  EXPECT_EQ(decode_status(packet, params_, status_, CrcCheck::kAlreadyVerified), Result::kOk);
  Bytes bad_header = kReadStatus;
  bad_header[0] = 0x00;
  EXPECT_EQ(decode_status(bad_header, params_, status_, CrcCheck::kAlreadyVerified), Result::kBadHeader);
  const Bytes truncated(kReadStatus.begin(), kReadStatus.end() - 1);
  EXPECT_EQ(decode_status(truncated, params_, status_, CrcCheck::kAlreadyVerified), Result::kTruncated);
}

TEST_F(DxlDecode, EverySingleBitFlipIsRejected) {
  for (std::size_t byte = 0; byte < kReadStatus.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      Bytes packet = kReadStatus;
      packet[byte] = static_cast<std::uint8_t>(packet[byte] ^ (1u << bit));
      EXPECT_NE(decode(packet), Result::kOk) << byte << ":" << bit;
    }
  }
}

TEST_F(DxlDecode, InstructionIsNotStatusAndViceVersa) {
  const Bytes ping{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E};
  EXPECT_EQ(decode(ping), Result::kNotStatus);
  InstructionPacket instruction;
  EXPECT_EQ(decode_instruction(kReadStatus, params_, instruction), Result::kNotInstruction);
  ASSERT_EQ(decode_instruction(ping, params_, instruction), Result::kOk);
  EXPECT_EQ(instruction.instruction, static_cast<std::uint8_t>(Instruction::kPing));
  EXPECT_TRUE(instruction.params.empty());
  Bytes unknown = ping;
  unknown[kInstructionIndex] = 0x07;
  fix_crc(unknown);
  EXPECT_EQ(decode_instruction(unknown, params_, instruction), Result::kNotInstruction);
}

TEST_F(DxlDecode, ParamsBufferTooSmall) {
  std::array<std::uint8_t, 3> small{};
  EXPECT_EQ(decode_status(kReadStatus, small, status_), Result::kBufferTooSmall);
  std::array<std::uint8_t, 4> exact{};
  EXPECT_EQ(decode_status(kReadStatus, exact, status_), Result::kOk);
}

TEST_F(DxlDecode, StatusFromBroadcastIdIsPassedThroughUnstuffed) {
  ASSERT_EQ(decode(kFastSyncReadReply), Result::kOk);
  EXPECT_EQ(status_.id, kBroadcastId);
  EXPECT_EQ(status_.error, 0);
  EXPECT_EQ(status_.params.size(), kFastSyncReadReply.size() - 9 - 2);
}

// ---- Fast Sync Read / Fast Bulk Read combined reply ----

TEST(DxlFastReply, EmanualFastSyncReadReply) {
  const std::array<std::uint8_t, 3> ids{3, 7, 4};
  std::array<FastReadEntry, 3> entries{};
  ASSERT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, ids, 4, entries), Result::kOk);
  const std::array<std::int32_t, 3> expected_position{166, 2079, 1023};
  for (std::size_t i = 0; i < entries.size(); ++i) {
    EXPECT_EQ(entries[i].id, ids[i]);
    EXPECT_EQ(entries[i].error, 0);
    EXPECT_TRUE(entries[i].segment_crc_ok) << i;
    std::int32_t position = 0;
    ASSERT_TRUE(xm::read_signed_field(entries[i].data, 132, xm::kPresentPosition, position));
    EXPECT_EQ(position, expected_position[i]);
  }
}

TEST(DxlFastReply, EmanualFastBulkReadReply) {
  const std::array<BulkReadEntry, 3> request{BulkReadEntry{3, 132, 4}, BulkReadEntry{7, 124, 2},
                                             BulkReadEntry{4, 146, 1}};
  std::array<FastReadEntry, 3> entries{};
  ASSERT_EQ(decode_fast_bulk_read_reply(kFastBulkReadReply, request, entries), Result::kOk);
  std::uint32_t value = 0;
  ASSERT_TRUE(xm::read_field(entries[0].data, 132, xm::kPresentPosition, value));
  EXPECT_EQ(value, 166u);
  ASSERT_TRUE(xm::read_field(entries[1].data, 124, xm::kPresentPwm, value));
  EXPECT_EQ(value, 421u);
  ASSERT_TRUE(xm::read_field(entries[2].data, 146, xm::kPresentTemperature, value));
  EXPECT_EQ(value, 31u);
  for (const FastReadEntry& entry : entries) EXPECT_TRUE(entry.segment_crc_ok);
}

TEST(DxlFastReply, PerServoErrorBytes) {
  const std::array<std::uint8_t, 2> a{0x01, 0x02};
  const std::array<std::uint8_t, 2> b{0x03, 0x04};
  const std::array<FastReadSegment, 2> segments{FastReadSegment{1, 0x00, a}, FastReadSegment{2, 0x80, b}};
  std::array<std::uint8_t, 64> out{};
  const EncodeResult encoded = encode_fast_read_reply(segments, out);
  ASSERT_TRUE(encoded.ok());
  const std::array<std::uint8_t, 2> ids{1, 2};
  std::array<FastReadEntry, 2> entries{};
  ASSERT_EQ(decode_fast_sync_read_reply(std::span(out).first(encoded.size_bytes), ids, 2, entries),
            Result::kOk);
  EXPECT_EQ(entries[0].error, 0x00);
  EXPECT_TRUE(hardware_alert(entries[1].error));
  EXPECT_EQ(entries[1].data[1], 0x04);
}

TEST(DxlFastReply, WrongDataLengthOrServoCount) {
  const std::array<std::uint8_t, 3> ids{3, 7, 4};
  std::array<FastReadEntry, 4> entries{};
  EXPECT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, ids, 2, entries), Result::kReplyLayout);
  const std::array<std::uint8_t, 2> two{3, 7};
  EXPECT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, two, 4, entries), Result::kReplyLayout);
  const std::array<std::uint8_t, 4> four{3, 7, 4, 5};
  EXPECT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, four, 4, entries), Result::kReplyLayout);
  EXPECT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, ids, 0, entries), Result::kBadArgument);
  EXPECT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, {}, 4, entries), Result::kBadArgument);
}

TEST(DxlFastReply, ServosInAnotherOrderThanAsked) {
  const std::array<std::uint8_t, 3> ids{3, 4, 7};
  std::array<FastReadEntry, 3> entries{};
  EXPECT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, ids, 4, entries), Result::kUnexpectedId);
}

TEST(DxlFastReply, OrdinaryStatusFromAServoIsNotAFastReply) {
  // A servo without Fast Sync Read answers from its own ID (e.g. with an instruction error).
  const std::array<std::uint8_t, 1> ids{1};
  std::array<FastReadEntry, 1> entries{};
  EXPECT_EQ(decode_fast_sync_read_reply(kReadStatus, ids, 4, entries), Result::kUnexpectedId);
}

TEST(DxlFastReply, EntriesBufferTooSmall) {
  const std::array<std::uint8_t, 3> ids{3, 7, 4};
  std::array<FastReadEntry, 2> entries{};
  EXPECT_EQ(decode_fast_sync_read_reply(kFastSyncReadReply, ids, 4, entries), Result::kBufferTooSmall);
}

TEST(DxlFastReply, CorruptReplyIsRejectedByThePacketCrc) {
  const std::array<std::uint8_t, 3> ids{3, 7, 4};
  std::array<FastReadEntry, 3> entries{};
  Bytes packet = kFastSyncReadReply;
  packet[11] ^= 0x40;
  EXPECT_EQ(decode_fast_sync_read_reply(packet, ids, 4, entries), Result::kCrcMismatch);
  for (std::size_t size = 0; size < packet.size(); ++size) {
    const Bytes prefix(kFastSyncReadReply.begin(),
                       kFastSyncReadReply.begin() + static_cast<std::ptrdiff_t>(size));
    EXPECT_EQ(decode_fast_sync_read_reply(prefix, ids, 4, entries), Result::kTruncated) << size;
  }
}

TEST(DxlFastReply, WrongServoCrcWithGoodPacketCrcIsFlaggedNotFatal) {
  Bytes packet = kFastSyncReadReply;
  packet[14] ^= 0x01;  // ID 3's CRC
  fix_crc(packet);
  const std::array<std::uint8_t, 3> ids{3, 7, 4};
  std::array<FastReadEntry, 3> entries{};
  ASSERT_EQ(decode_fast_sync_read_reply(packet, ids, 4, entries), Result::kOk);
  EXPECT_FALSE(entries[0].segment_crc_ok);
  EXPECT_TRUE(entries[2].segment_crc_ok);
}

TEST(DxlFastReply, DataLookingLikeAHeaderIsNotUnstuffed) {
  const std::array<std::uint8_t, 4> data{0xFF, 0xFF, 0xFD, 0xFD};
  const std::array<FastReadSegment, 2> segments{FastReadSegment{1, 0, data}, FastReadSegment{2, 0, data}};
  std::array<std::uint8_t, 64> out{};
  const EncodeResult encoded = encode_fast_read_reply(segments, out);
  ASSERT_TRUE(encoded.ok());
  const std::array<std::uint8_t, 2> ids{1, 2};
  std::array<FastReadEntry, 2> entries{};
  ASSERT_EQ(decode_fast_sync_read_reply(std::span(out).first(encoded.size_bytes), ids, 4, entries),
            Result::kOk);
  for (const FastReadEntry& entry : entries) {
    EXPECT_EQ(Bytes(entry.data.begin(), entry.data.end()), Bytes(data.begin(), data.end()));
  }
}

// ---- Little-endian helpers and control-table items ----

TEST(DxlEndian, LoadsStoresAndBounds) {
  std::array<std::uint8_t, 4> bytes{};
  store_u32_le(bytes, 0x12345678u);
  EXPECT_EQ(bytes, (std::array<std::uint8_t, 4>{0x78, 0x56, 0x34, 0x12}));
  EXPECT_EQ(load_u32_le(bytes), 0x12345678u);
  store_u16_le(std::span(bytes).first<2>(), 0xBEEF);
  EXPECT_EQ(load_u16_le(std::span<const std::uint8_t>(bytes).first<2>()), 0xBEEF);

  std::uint32_t value = 7;
  EXPECT_FALSE(read_le(bytes, 3, 2, value));  // would read past the end
  EXPECT_FALSE(read_le(bytes, 5, 1, value));
  EXPECT_FALSE(read_le(bytes, 0, 3, value));  // no 3-byte items
  EXPECT_EQ(value, 7u);
  EXPECT_TRUE(read_le(bytes, 3, 1, value));
  EXPECT_EQ(value, 0x12u);
  EXPECT_FALSE(write_le(bytes, 2, 4, 0));
  EXPECT_TRUE(write_le(bytes, 2, 2, 0xABCD));
  EXPECT_EQ(bytes[2], 0xCD);
}

TEST(DxlEndian, SignExtension) {
  EXPECT_EQ(sign_extend(0xFFFF, 2), -1);
  EXPECT_EQ(sign_extend(0x8000, 2), -32768);
  EXPECT_EQ(sign_extend(0x7FFF, 2), 32767);
  EXPECT_EQ(sign_extend(0x80, 1), -128);
  EXPECT_EQ(sign_extend(0xFFFFFFFFu, 4), -1);
  EXPECT_EQ(sign_extend(0x80000000u, 4), std::numeric_limits<std::int32_t>::min());
  EXPECT_EQ(sign_extend(0x12345, 2), 0x2345);  // bits above the width are ignored
  EXPECT_EQ(sign_extend(0xFF, 0), 0);
}

TEST(DxlControlTable, FeedbackBlockItems) {
  // A 10-byte read from Present Current (126): current -5 (2.69 mA units), velocity -1, position 4096.
  EXPECT_EQ(xm::kPresentFeedbackBlock.address, 126);
  EXPECT_EQ(xm::kPresentFeedbackBlock.size_bytes, 10);
  std::array<std::uint8_t, 10> block{};
  ASSERT_TRUE(write_le(block, 0, 2, 0xFFFB));
  ASSERT_TRUE(write_le(block, 2, 4, 0xFFFFFFFFu));
  ASSERT_TRUE(write_le(block, 6, 4, 4096));
  std::int32_t current = 0;
  std::int32_t velocity = 0;
  std::int32_t position = 0;
  ASSERT_TRUE(xm::read_signed_field(block, 126, xm::kPresentCurrent, current));
  ASSERT_TRUE(xm::read_signed_field(block, 126, xm::kPresentVelocity, velocity));
  ASSERT_TRUE(xm::read_signed_field(block, 126, xm::kPresentPosition, position));
  EXPECT_EQ(current, -5);
  EXPECT_EQ(velocity, -1);
  EXPECT_EQ(position, xm::kPulsesPerRevolution);
  std::uint32_t raw = 0;
  EXPECT_FALSE(xm::read_field(block, 126, xm::kPresentInputVoltage, raw));  // not in the block
  EXPECT_FALSE(xm::read_field(block, 128, xm::kPresentCurrent, raw));       // before the block
}

TEST(DxlControlTable, AddressesFromHardwareFacts) {
  EXPECT_EQ(xm::kModelNumber.address, 0);
  EXPECT_EQ(xm::kOperatingMode.address, 11);
  EXPECT_EQ(xm::kCurrentLimit.address, 38);
  EXPECT_EQ(xm::kTorqueEnable.address, 64);
  EXPECT_EQ(xm::kHardwareErrorStatus.address, 70);
  EXPECT_EQ(xm::kBusWatchdog.address, 98);
  EXPECT_EQ(xm::kGoalCurrent.address, 102);
  EXPECT_EQ(xm::kGoalPosition.address, 116);
  EXPECT_EQ(xm::kPresentPosition.address, 132);
  EXPECT_EQ(xm::kPresentTemperature.address, 146);
  EXPECT_EQ(xm::kModelXm430W350, 1020);
  EXPECT_EQ(xm::kModelXm540W150, 1130);
  EXPECT_EQ(static_cast<int>(xm::OperatingMode::kCurrentBasedPosition), 5);
  EXPECT_EQ(static_cast<int>(xm::BaudRate::k4M), 6);
}

}  // namespace
}  // namespace airec::dxl
