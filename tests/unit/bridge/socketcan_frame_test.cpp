// The pure parts of the SocketCAN backend: hal::CanFrame <-> struct can_frame / canfd_frame and filters.
#include <gtest/gtest.h>

#include <cstring>

#include "bridge/socketcan_channel.hpp"

namespace airec::host::bridge {
namespace {

hal::CanFrame frame(std::uint32_t id, bool fd, std::uint8_t length_bytes) {
  hal::CanFrame f;
  f.id = id;
  f.fd = fd;
  f.length_bytes = length_bytes;
  for (std::size_t i = 0; i < f.data.size(); ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

// Fills a struct with a pattern so that a field the encoder forgot to write shows up.
template <typename T>
T garbage() {
  T t;
  std::memset(&t, 0xCC, sizeof(t));
  return t;
}

TEST(SocketCanFrame, ClassicFrameEncodesAsCanMtuWithZeroedReservedBytes) {
  const hal::CanFrame in = frame(0x123, false, 5);
  canfd_frame out = garbage<canfd_frame>();
  ASSERT_EQ(encode_socketcan_frame(in, out), CAN_MTU);
  EXPECT_EQ(out.can_id, 0x123u);
  EXPECT_EQ(out.len, 5);
  EXPECT_EQ(out.flags, 0);
  EXPECT_EQ(out.__res0, 0);
  EXPECT_EQ(out.__res1, 0);  // can_frame's len8_dlc: must be 0 or the kernel sees a DLC 9..15 frame
  for (int i = 0; i < 5; ++i) EXPECT_EQ(out.data[i], 0xA0 + i);
  for (int i = 5; i < 8; ++i) EXPECT_EQ(out.data[i], 0);  // never leaks stale bytes

  can_frame classic = garbage<can_frame>();
  ASSERT_TRUE(encode_socketcan_frame(in, classic));
  EXPECT_EQ(classic.can_id, 0x123u);
  EXPECT_EQ(classic.len, 5);
  EXPECT_EQ(classic.len8_dlc, 0);
  EXPECT_EQ(std::memcmp(classic.data, in.data.data(), 5), 0);
}

TEST(SocketCanFrame, EveryFdLengthRoundTrips) {
  for (std::uint8_t length : {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64}) {
    SCOPED_TRACE(int{length});
    hal::CanFrame in = frame(0x100, true, length);
    in.bit_rate_switch = true;
    canfd_frame wire = garbage<canfd_frame>();
    ASSERT_EQ(encode_socketcan_frame(in, wire), CANFD_MTU);
    EXPECT_EQ(wire.len, length);
    EXPECT_EQ(wire.flags, CANFD_BRS);
    hal::CanFrame back;
    ASSERT_TRUE(decode_socketcan_frame(wire, CANFD_MTU, back));
    EXPECT_TRUE(back.fd);
    EXPECT_TRUE(back.bit_rate_switch);
    EXPECT_EQ(back.length_bytes, length);
    EXPECT_EQ(back.id, 0x100u);
    EXPECT_EQ(std::memcmp(back.data.data(), in.data.data(), length), 0);
    for (std::size_t i = length; i < back.data.size(); ++i) EXPECT_EQ(back.data[i], 0) << i;
  }
}

TEST(SocketCanFrame, FdLengthsCanFdCannotCarryAreRefused) {
  for (int length = 0; length <= 255; ++length) {
    const auto len = static_cast<std::uint8_t>(length);
    canfd_frame wire{};
    const std::size_t size = encode_socketcan_frame(frame(0x10, true, len), wire);
    EXPECT_EQ(size != 0, hal::is_valid_length(true, len)) << length;
    // The decoder refuses the same lengths coming from the wire.
    canfd_frame in{};
    in.can_id = 0x10;
    in.len = len;
    hal::CanFrame out;
    EXPECT_EQ(decode_socketcan_frame(in, CANFD_MTU, out), hal::is_valid_length(true, len)) << length;
  }
}

TEST(SocketCanFrame, ClassicFramesLongerThan8BytesAreRefused) {
  canfd_frame wire{};
  EXPECT_EQ(encode_socketcan_frame(frame(0x10, false, 9), wire), 0u);
  EXPECT_EQ(encode_socketcan_frame(frame(0x10, false, 64), wire), 0u);
  can_frame classic{};
  EXPECT_FALSE(encode_socketcan_frame(frame(0x10, false, 12), classic));
  canfd_frame in{};
  in.can_id = 0x10;
  in.len = 12;  // a 12-byte payload read as a CAN_MTU (classic) frame
  hal::CanFrame out;
  EXPECT_FALSE(decode_socketcan_frame(in, CAN_MTU, out));
}

TEST(SocketCanFrame, FdFrameIsRefusedByTheClassicEncoder) {
  can_frame classic{};
  EXPECT_FALSE(encode_socketcan_frame(frame(0x10, true, 8), classic));
}

TEST(SocketCanFrame, BitRateSwitchOnAClassicFrameIsRefused) {
  hal::CanFrame in = frame(0x10, false, 8);
  in.bit_rate_switch = true;
  canfd_frame wire{};
  EXPECT_EQ(encode_socketcan_frame(in, wire), 0u);
}

TEST(SocketCanFrame, FdWithoutBitRateSwitchHasNoFlags) {
  canfd_frame wire = garbage<canfd_frame>();
  ASSERT_EQ(encode_socketcan_frame(frame(0x140, true, 64), wire), CANFD_MTU);
  EXPECT_EQ(wire.flags, 0);
  hal::CanFrame back;
  ASSERT_TRUE(decode_socketcan_frame(wire, CANFD_MTU, back));
  EXPECT_FALSE(back.bit_rate_switch);
}

TEST(SocketCanFrame, IdRangesDependOnTheFormat) {
  canfd_frame wire{};
  EXPECT_EQ(encode_socketcan_frame(frame(0x7FF, false, 1), wire), CAN_MTU);
  EXPECT_EQ(wire.can_id, 0x7FFu);
  EXPECT_EQ(encode_socketcan_frame(frame(0x800, false, 1), wire), 0u);  // 12 bits in a standard id

  hal::CanFrame extended = frame(0x1FFFFFFF, true, 8);
  extended.extended = true;
  ASSERT_EQ(encode_socketcan_frame(extended, wire), CANFD_MTU);
  EXPECT_EQ(wire.can_id, 0x1FFFFFFFu | CAN_EFF_FLAG);
  hal::CanFrame back;
  ASSERT_TRUE(decode_socketcan_frame(wire, CANFD_MTU, back));
  EXPECT_TRUE(back.extended);
  EXPECT_EQ(back.id, 0x1FFFFFFFu);

  extended.id = 0x20000000;  // 30 bits
  EXPECT_EQ(encode_socketcan_frame(extended, wire), 0u);
}

TEST(SocketCanFrame, ExtendedClassicRoundTripsThroughCanFrame) {
  hal::CanFrame in = frame(0x18DA00F1, false, 8);
  in.extended = true;
  can_frame classic{};
  ASSERT_TRUE(encode_socketcan_frame(in, classic));
  EXPECT_EQ(classic.can_id, 0x18DA00F1u | CAN_EFF_FLAG);
  hal::CanFrame back;
  ASSERT_TRUE(decode_socketcan_frame(classic, back));
  EXPECT_TRUE(back.extended);
  EXPECT_FALSE(back.fd);
  EXPECT_EQ(back.id, 0x18DA00F1u);
  EXPECT_EQ(back.length_bytes, 8);
  EXPECT_EQ(std::memcmp(back.data.data(), in.data.data(), 8), 0);
}

TEST(SocketCanFrame, StandardIdIgnoresBitsAboveElevenWhenDecoding) {
  canfd_frame in{};
  in.can_id =
      0x923;  // bit 11 set without CAN_EFF_FLAG: not a valid standard id, the kernel never delivers it
  in.len = 0;
  hal::CanFrame out;
  ASSERT_TRUE(decode_socketcan_frame(in, CAN_MTU, out));
  EXPECT_FALSE(out.extended);
  EXPECT_EQ(out.id, 0x123u);
}

TEST(SocketCanFrame, RemoteAndErrorFramesAreNotDecoded) {
  canfd_frame in{};
  in.can_id = 0x123 | CAN_RTR_FLAG;
  hal::CanFrame out;
  EXPECT_FALSE(decode_socketcan_frame(in, CAN_MTU, out));
  in.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  in.len = CAN_ERR_DLC;
  EXPECT_FALSE(decode_socketcan_frame(in, CAN_MTU, out));
}

TEST(SocketCanFrame, ReadsOfAnyOtherSizeAreRefused) {
  canfd_frame in{};
  in.can_id = 0x1;
  in.len = 1;
  hal::CanFrame out;
  for (std::size_t size : {std::size_t{0}, std::size_t{8}, CAN_MTU - 1, CAN_MTU + 1, CANFD_MTU - 1}) {
    EXPECT_FALSE(decode_socketcan_frame(in, size, out)) << size;
  }
}

TEST(SocketCanFilter, FormatMustMatchAndRemoteFramesNeverPass) {
  const can_filter standard = to_can_filter({0x100, 0x7C0, false});
  EXPECT_EQ(standard.can_id, 0x100u);
  EXPECT_EQ(standard.can_mask, 0x7C0u | CAN_EFF_FLAG | CAN_RTR_FLAG);
  const can_filter extended = to_can_filter({0x18DA00F1, 0x1FFFFF00, true});
  EXPECT_EQ(extended.can_id, 0x18DA00F1u | CAN_EFF_FLAG);
  EXPECT_EQ(extended.can_mask, 0x1FFFFF00u | CAN_EFF_FLAG | CAN_RTR_FLAG);
  // Id bits beyond the format are dropped rather than making the filter match nothing.
  const can_filter oversized = to_can_filter({0xFFFF, 0xFFFF, false});
  EXPECT_EQ(oversized.can_id, 0x7FFu);
  EXPECT_EQ(oversized.can_mask, 0x7FFu | CAN_EFF_FLAG | CAN_RTR_FLAG);
}

// SO_TIMESTAMPNS stamps are CLOCK_REALTIME; the bridge's control clock is CLOCK_MONOTONIC (D1). The stamp is
// moved onto it by the pair of clocks read at receive, and replaced by the receive time itself when the
// wall clock stepped while the frame waited.
TEST(SocketCanTimestamp, KernelStampIsConvertedToTheMonotonicClockAndAStepFallsBackToTheReceiveTime) {
  constexpr std::uint64_t kWall = 1'800'000'000'000'000'000ull;  // 2027
  constexpr std::uint64_t kMono = 5'000'000'000'000ull;          // 5000 s of uptime
  constexpr std::uint64_t kMaxAge = 2'000'000'000;
  // A frame stamped 3 ms before the receive: 3 ms before on the monotonic clock too.
  EXPECT_EQ(realtime_stamp_to_monotonic(kWall - 3'000'000, kWall, kMono, kMaxAge), kMono - 3'000'000);
  // The wall clock stepped back 60 s after the stamp: the stamp is "in the future" -> the receive time.
  EXPECT_EQ(realtime_stamp_to_monotonic(kWall + 60'000'000'000 - 3'000'000, kWall, kMono, kMaxAge), kMono);
  // Stepped forward 60 s: 60 s old -> the receive time (not 60 s in the past).
  EXPECT_EQ(realtime_stamp_to_monotonic(kWall - 60'000'000'000 - 3'000'000, kWall, kMono, kMaxAge), kMono);
  // No stamp (the control message was missing): the receive time.
  EXPECT_EQ(realtime_stamp_to_monotonic(0, kWall, kMono, kMaxAge), kMono);
  // Never before the monotonic clock's zero.
  EXPECT_EQ(realtime_stamp_to_monotonic(kWall - 1'000'000'000, kWall, 500'000'000, kMaxAge), 500'000'000u);
  // The real clocks: a stamp taken now converts to (about) now.
  const std::uint64_t wall = wall_now_ns(), mono = monotonic_now_ns();
  const std::uint64_t converted =
      realtime_stamp_to_monotonic(wall, wall_now_ns(), monotonic_now_ns(), kMaxAge);
  EXPECT_GE(converted + 1'000'000, mono);
  EXPECT_LE(converted, monotonic_now_ns());
}

}  // namespace
}  // namespace airec::host::bridge
