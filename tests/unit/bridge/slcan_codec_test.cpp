// The slcan codec: lines for every kind of frame, round trips of every FD length, the streaming decoder over
// chunks split at every position, and each rejection with resynchronisation at the next '\r'.
#include "bridge/slcan_codec.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace airec::host::bridge {
namespace {

hal::CanFrame frame(std::uint32_t id, bool extended, bool fd, bool brs, std::uint8_t len,
                    std::uint8_t seed = 0x11) {
  hal::CanFrame f;
  f.id = id;
  f.extended = extended;
  f.fd = fd;
  f.bit_rate_switch = brs;
  f.length_bytes = len;
  for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(seed + i * 0x11);
  return f;
}

std::string encode(const hal::CanFrame& f) {
  std::array<char, kSlcanMaxLineBytes> buf{};
  return std::string(buf.data(), encode_slcan_frame(f, buf));
}

std::vector<SlcanEvent> decode(std::string_view bytes, SlcanDecoder& d) {
  std::vector<SlcanEvent> events;
  for (char c : bytes) {
    SlcanEvent e;
    if (d.push(static_cast<std::uint8_t>(c), e)) events.push_back(e);
  }
  return events;
}

std::vector<SlcanEvent> decode(std::string_view bytes) {
  SlcanDecoder d;
  return decode(bytes, d);
}

bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.fd != b.fd || a.bit_rate_switch != b.bit_rate_switch ||
      a.length_bytes != b.length_bytes)
    return false;
  for (std::size_t i = 0; i < a.length_bytes; ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}

TEST(SlcanCodec, EncodesLawicelAndCanable2Lines) {
  EXPECT_EQ(encode(frame(0x123, false, false, false, 2)), "t12321122\r");
  EXPECT_EQ(encode(frame(0x0, false, false, false, 0)), "t0000\r");
  EXPECT_EQ(encode(frame(0x1ABCDEF0, true, false, false, 1)), "T1ABCDEF0111\r");
  EXPECT_EQ(encode(frame(0x7FF, false, true, false, 12, 0)),
            "d7FF9"
            "00112233445566778899AABB\r");
  EXPECT_EQ(encode(frame(0x7FF, false, true, true, 1)), "b7FF111\r");
  EXPECT_EQ(encode(frame(0x42, true, true, true, 0)), "B000000420\r");
  EXPECT_EQ(encode(frame(0x42, true, true, false, 0)), "D000000420\r");
  // Refused: what CAN cannot carry, and a buffer too small.
  EXPECT_EQ(encode(frame(0x800, false, false, false, 0)), "");
  EXPECT_EQ(encode(frame(0x20000000, true, false, false, 0)), "");
  EXPECT_EQ(encode(frame(0x1, false, false, false, 9)), "");
  EXPECT_EQ(encode(frame(0x1, false, true, false, 13)), "");
  EXPECT_EQ(encode(frame(0x1, false, false, true, 1)), "");
  std::array<char, 5> tiny{};
  EXPECT_EQ(encode_slcan_frame(frame(0x1, false, false, false, 1), tiny), 0u);
}

TEST(SlcanCodec, DlcTable) {
  const std::uint8_t lengths[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    EXPECT_EQ(slcan_dlc_to_length(dlc), lengths[dlc]);
    EXPECT_EQ(slcan_length_to_dlc(lengths[dlc]), dlc);
  }
  EXPECT_EQ(slcan_length_to_dlc(9), -1);
  EXPECT_EQ(slcan_length_to_dlc(63), -1);
}

TEST(SlcanCodec, RoundTripsEveryLengthIdKindAndBrs) {
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    for (bool extended : {false, true}) {
      for (int mode = 0; mode < 3; ++mode) {  // classic, FD, FD + BRS
        const bool fd = mode > 0;
        if (!fd && dlc > 8) continue;
        const hal::CanFrame in = frame(extended ? 0x1FFFFFFF : 0x7FF, extended, fd, mode == 2,
                                       slcan_dlc_to_length(dlc), static_cast<std::uint8_t>(dlc * 3));
        const std::string line = encode(in);
        ASSERT_FALSE(line.empty());
        const auto events = decode(line);
        ASSERT_EQ(events.size(), 1u) << line;
        EXPECT_EQ(events[0].kind, SlcanEventKind::kFrame) << line << to_string(events[0].error);
        EXPECT_TRUE(same_frame(events[0].frame, in)) << line;
        EXPECT_FALSE(events[0].has_timestamp);
      }
    }
  }
}

TEST(SlcanDecoder, FramesSplitAtEveryPositionDecodeTheSame) {
  const std::string stream =
      "t12321122\r\r\aT1ABCDEF0111EA5F\rb7FF9"
      "00112233445566778899AABB\rF24\rz\rV1013\r";
  for (std::size_t split = 0; split <= stream.size(); ++split) {
    SlcanDecoder d;
    auto events = decode(std::string_view(stream).substr(0, split), d);
    const auto rest = decode(std::string_view(stream).substr(split), d);
    events.insert(events.end(), rest.begin(), rest.end());
    ASSERT_EQ(events.size(), 8u) << split;
    EXPECT_EQ(events[0].kind, SlcanEventKind::kFrame);
    EXPECT_EQ(events[0].frame.id, 0x123u);
    EXPECT_EQ(events[1].kind, SlcanEventKind::kAck);
    EXPECT_EQ(events[2].kind, SlcanEventKind::kNack);
    EXPECT_EQ(events[3].kind, SlcanEventKind::kFrame);
    EXPECT_TRUE(events[3].has_timestamp);
    EXPECT_EQ(events[3].timestamp_ms, 0xEA5F);  // 59999 ms, the counter's top
    EXPECT_EQ(events[4].kind, SlcanEventKind::kFrame);
    EXPECT_TRUE(events[4].frame.fd && events[4].frame.bit_rate_switch);
    EXPECT_EQ(events[4].frame.length_bytes, 12);
    EXPECT_EQ(events[5].kind, SlcanEventKind::kStatus);
    EXPECT_EQ(events[5].status_flags, kSlcanStatusErrorPassive | kSlcanStatusErrorWarning);
    EXPECT_EQ(events[6].kind, SlcanEventKind::kTxQueued);
    EXPECT_EQ(events[7].kind, SlcanEventKind::kInfo);
  }
}

TEST(SlcanDecoder, RemoteFramesAreReportedWithTheirDlc) {
  const auto events = decode("r1233\rR1FFFFFFF0\r");
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, SlcanEventKind::kRemoteFrame);
  EXPECT_EQ(events[0].frame.id, 0x123u);
  EXPECT_EQ(events[0].frame.length_bytes, 3);
  EXPECT_EQ(events[1].kind, SlcanEventKind::kRemoteFrame);
  EXPECT_TRUE(events[1].frame.extended);
}

TEST(SlcanDecoder, RejectsBadLinesAndResynchronises) {
  struct Case {
    const char* line;
    SlcanLineError error;
  };
  const Case cases[] = {
      {"t12G0", SlcanLineError::kBadHex},
      {"t1231G2", SlcanLineError::kBadHex},
      {"t12311", SlcanLineError::kWrongLength},
      {"t123", SlcanLineError::kWrongLength},
      {"t1232112233", SlcanLineError::kWrongLength},
      {"t1239", SlcanLineError::kBadDlc},
      {"t8000", SlcanLineError::kIdOutOfRange},
      {"T200000000", SlcanLineError::kIdOutOfRange},
      {"x123", SlcanLineError::kUnknownCommand},
      {"F2", SlcanLineError::kWrongLength},
      {"FZZ", SlcanLineError::kBadHex},
      {"t12311122GG", SlcanLineError::kBadHex},
      {"d1239001122", SlcanLineError::kWrongLength},
  };
  for (const auto& c : cases) {
    const auto events = decode(std::string(c.line) + "\rt00111A\r");
    ASSERT_EQ(events.size(), 2u) << c.line;
    EXPECT_EQ(events[0].kind, SlcanEventKind::kBadLine) << c.line;
    EXPECT_EQ(events[0].error, c.error) << c.line << ": " << to_string(events[0].error);
    EXPECT_EQ(events[1].kind, SlcanEventKind::kFrame) << c.line;  // the next line decodes
    EXPECT_EQ(events[1].frame.data[0], 0x1A);
  }
}

TEST(SlcanDecoder, OverlongLineIsReportedOnceThenSkippedToTheNextCr) {
  std::string garbage(1000, 'A');
  const auto events = decode(garbage + "\rt0010\r");
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].error, SlcanLineError::kOverlongLine);
  EXPECT_EQ(events[1].kind, SlcanEventKind::kFrame);
  // "\r\n" endings: the '\n' is ignored; a BELL drops a partial line.
  const auto crlf = decode("t0010\r\nt12\at0010\r");
  ASSERT_EQ(crlf.size(), 3u);
  EXPECT_EQ(crlf[0].kind, SlcanEventKind::kFrame);
  EXPECT_EQ(crlf[1].kind, SlcanEventKind::kNack);
  EXPECT_EQ(crlf[2].kind, SlcanEventKind::kFrame);
}

}  // namespace
}  // namespace airec::host::bridge
