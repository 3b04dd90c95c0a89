// The candump log: lines as candump writes them, rejections with their column, the reader's file:line errors,
// and the writer's ring (nothing lost while it has room, drops counted when it has none).
#include "bridge/candump_log.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace airec::host::bridge {
namespace {

std::string format(const CandumpRecord& r, std::size_t width = 0) {
  std::array<char, kCandumpMaxLineBytes> buf{};
  const std::size_t n = format_candump_line(r, buf, width);
  return std::string(buf.data(), n);
}

CandumpRecord record(std::uint64_t time_ns, std::string_view name, hal::CanFrame f,
                     CandumpFrameKind kind = CandumpFrameKind::kData) {
  CandumpRecord r;
  r.time_ns = time_ns;
  r.kind = kind;
  r.frame = f;
  EXPECT_TRUE(r.set_interface_name(name));
  return r;
}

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

bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.fd != b.fd || a.bit_rate_switch != b.bit_rate_switch ||
      a.length_bytes != b.length_bytes)
    return false;
  for (std::size_t i = 0; i < a.length_bytes; ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}

std::string temp_path(const char* stem) {
  return std::string(::testing::TempDir()) + stem + "_" + std::to_string(::getpid()) + ".log";
}

TEST(CandumpLine, FormatsAsCandumpDoes) {
  EXPECT_EQ(format(record(1436509052'249713000ull, "can0", frame(0x123, false, false, false, 4))),
            "(1436509052.249713) can0 123#11223344\n");
  EXPECT_EQ(format(record(5'000001999ull, "can1", frame(0x12345678, true, false, false, 0))),
            "(0000000005.000001) can1 12345678#\n");  // seconds padded to 10 digits; ns truncated to µs
  EXPECT_EQ(format(record(1, "can0", frame(0x7FF, false, true, true, 12, 0xA0))),
            "(0000000000.000000) can0 7FF##1A0B1C2D3E4F5061728394A5B\n");
  CandumpRecord esi = record(0, "can0", frame(0x001, false, true, false, 1, 0xFF));
  esi.error_state_indicator = true;
  EXPECT_EQ(format(esi), "(0000000000.000000) can0 001##2FF\n");
  EXPECT_EQ(format(record(0, "can0", frame(0x123, false, false, false, 0), CandumpFrameKind::kRemote)),
            "(0000000000.000000) can0 123#R\n");
  EXPECT_EQ(format(record(0, "can0", frame(0x1ABCDEF0, true, false, false, 3), CandumpFrameKind::kRemote)),
            "(0000000000.000000) can0 1ABCDEF0#R3\n");
  hal::CanFrame err = frame(0x004, false, false, false, 8, 0);
  EXPECT_EQ(format(record(0, "can0", err, CandumpFrameKind::kError)),
            "(0000000000.000000) can0 20000004#0011223344556677\n");
  // candump right-aligns names to the longest one ("%*s").
  EXPECT_EQ(format(record(0, "can0", frame(0x1, false, false, false, 0)), 6),
            "(0000000000.000000)   can0 001#\n");
}

TEST(CandumpLine, RefusesWhatCanCannotCarry) {
  EXPECT_EQ(format(record(0, "can0", frame(0x800, false, false, false, 0))), "");
  EXPECT_EQ(format(record(0, "can0", frame(0x20000000, true, false, false, 0))), "");
  EXPECT_EQ(format(record(0, "can0", frame(0x1, false, false, false, 9))), "");
  EXPECT_EQ(format(record(0, "can0", frame(0x1, false, true, false, 13))), "");
  EXPECT_EQ(format(record(0, "can0", frame(0x1, false, false, true, 1))), "");  // BRS without FD
  std::array<char, 20> tiny{};
  EXPECT_EQ(format_candump_line(record(0, "can0", frame(0x1, false, false, false, 8)), tiny), 0u);
  CandumpRecord r;
  EXPECT_FALSE(r.set_interface_name("a name"));
  EXPECT_FALSE(r.set_interface_name("sixteen_chars_xx"));
  EXPECT_FALSE(r.set_interface_name(""));
}

TEST(CandumpLine, RoundTripsEveryFdLengthExtendedAndBrs) {
  for (std::uint8_t len : {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64}) {
    for (bool extended : {false, true}) {
      for (bool brs : {false, true}) {
        for (bool esi : {false, true}) {
          CandumpRecord in = record(1'700'000'000'123'456'000ull + len, "vcan12",
                                    frame(extended ? 0x1FFFFFFF : 0x7FF, extended, true, brs, len));
          in.time_ns -= in.time_ns % 1000;  // the file keeps µs
          in.error_state_indicator = esi;
          const std::string line = format(in);
          ASSERT_FALSE(line.empty());
          CandumpRecord out;
          ASSERT_TRUE(parse_candump_line(line, out)) << line;
          EXPECT_TRUE(same_frame(in.frame, out.frame)) << line;
          EXPECT_EQ(out.time_ns, in.time_ns);
          EXPECT_EQ(out.interface_name(), "vcan12");
          EXPECT_EQ(out.error_state_indicator, esi);
          EXPECT_EQ(out.kind, CandumpFrameKind::kData);
        }
      }
    }
  }
}

TEST(CandumpLine, ParsesWhatCandumpAndLibcAccept) {
  CandumpRecord r;
  ASSERT_TRUE(parse_candump_line("(1436509052.249713) can0 123#11.22.33.44\n", r));
  EXPECT_EQ(r.frame.length_bytes, 4);
  EXPECT_EQ(r.frame.data[3], 0x44);
  EXPECT_EQ(r.time_ns, 1436509052'249713000ull);
  ASSERT_TRUE(parse_candump_line("(1.5)   slcan0 0000ABCD#deadbeef R\r\n", r));  // -x suffix, lower case
  EXPECT_TRUE(r.frame.extended);
  EXPECT_EQ(r.frame.id, 0xABCDu);
  EXPECT_EQ(r.time_ns, 1'500'000'000ull);
  EXPECT_EQ(r.interface_name(), "slcan0");
  ASSERT_TRUE(parse_candump_line("(0.000001) can0 123#R8", r));
  EXPECT_EQ(r.kind, CandumpFrameKind::kRemote);
  EXPECT_EQ(r.frame.length_bytes, 8);
  ASSERT_TRUE(parse_candump_line("(0.000001) can0 20000080#0000000000000000", r));
  EXPECT_EQ(r.kind, CandumpFrameKind::kError);
  EXPECT_EQ(r.frame.id, 0x80u);                                  // CAN_ERR_BUSERROR
  ASSERT_TRUE(parse_candump_line("(0.000001) can0 123##5", r));  // FDF bit (4) of newer kernels ignored
  EXPECT_TRUE(r.frame.fd && r.frame.bit_rate_switch && r.frame.length_bytes == 0);
}

struct Rejection {
  const char* line;
  std::size_t column;
  const char* message_part;
};

TEST(CandumpLine, RejectsBadLinesNamingWhatAndWhere) {
  const Rejection cases[] = {
      {"1436509052.249713) can0 123#11", 1, "'('"},
      {"(1436509052 ) can0 123#11", 12, "'.'"},
      {"(1436509052.) can0 123#11", 13, "fractional"},
      {"(99999999999999999999.0) can0 123#", 12, "out of range"},
      {"(1.0)can0 123#11", 6, "space after the timestamp"},
      {"(1.0) can0", 11, "frame after the interface"},
      {"(1.0) interface_too_long 123#", 7, "longer than 15"},
      {"(1.0) can0 12#11", 12, "3 (standard) or 8"},
      {"(1.0) can0 123456789#11", 12, "3 (standard) or 8"},
      {"(1.0) can0 1G3#11", 13, "bad hex digit in the CAN id"},
      {"(1.0) can0 123", 15, "'#'"},
      {"(1.0) can0 800#11", 12, "above 7FF"},
      {"(1.0) can0 40000000#11", 12, "above 1FFFFFFF"},
      {"(1.0) can0 60000000#11", 12, "bits other than"},
      {"(1.0) can0 123#1", 16, "odd number"},
      {"(1.0) can0 123#1x", 17, "bad hex digit in the data"},
      {"(1.0) can0 123#112233445566778899", 32, "more than 8"},
      {"(1.0) can0 123##", 17, "flags nibble"},
      {"(1.0) can0 123##0112233445566778899", 18, "0..8, 12, 16"},
      {"(1.0) can0 123#R9", 17, "DLC must be 0 to 8"},
      {"(1.0) can0 20000004##0", 21, "cannot be CAN FD"},
      {"(1.0) can0 123#11 extra", 19, "unexpected characters"},
      {"(1.0) can0 123#1122334455667788_9", 32, "DLC above 8"},
  };
  for (const auto& c : cases) {
    CandumpRecord r;
    const CandumpParseResult res = parse_candump_line(c.line, r);
    EXPECT_FALSE(res.ok) << c.line;
    EXPECT_EQ(res.column, c.column) << c.line << " -> " << res.message;
    EXPECT_NE(std::string(res.message).find(c.message_part), std::string::npos)
        << c.line << " -> " << res.message;
  }
}

TEST(CandumpLogReader, NamesFileLineAndColumnOfABadLine) {
  const std::string path = temp_path("candump_bad");
  {
    std::ofstream out(path);
    out << "(1.000000) can0 123#11\n\n(2.000000) can0 123#1Z\n";
  }
  CandumpLogReader reader(path);
  CandumpRecord r;
  ASSERT_TRUE(reader.next(r));
  try {
    reader.next(r);
    FAIL() << "no error for line 3";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3:22: bad hex digit in the data"), std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
  EXPECT_THROW(CandumpLogReader("/nonexistent/dir/x.log"), std::runtime_error);
}

TEST(CandumpLogWriter, LogsHundredThousandFramesAndReadsThemBackEqual) {
  const std::string path = temp_path("candump_100k");
  constexpr int kFrames = 100'000;
  constexpr std::uint8_t kLengths[] = {0, 3, 8, 12, 64};
  auto make = [&](int i) {
    const bool fd = i % 3 == 0;
    return frame(static_cast<std::uint32_t>(i % 2 ? i & 0x1FFFFFFF : i & 0x7FF), i % 2 == 1, fd,
                 fd && i % 5 == 0, fd ? kLengths[i % 5] : static_cast<std::uint8_t>(i % 9),
                 static_cast<std::uint8_t>(i));
  };
  {
    CandumpLogWriter writer(path, {"can0", "can1"}, 1 << 17);
    for (int i = 0; i < kFrames; ++i)
      ASSERT_TRUE(
          writer.log(1'700'000'000'000'000'000ull + static_cast<std::uint64_t>(i) * 1000, i % 2, make(i)));
    writer.close();
    EXPECT_EQ(writer.dropped(), 0u);
    EXPECT_EQ(writer.written(), static_cast<std::uint64_t>(kFrames));
    EXPECT_EQ(writer.write_failures(), 0u);
  }
  CandumpLogReader reader(path);
  CandumpRecord r;
  int i = 0;
  for (; reader.next(r); ++i) {
    ASSERT_LT(i, kFrames);
    ASSERT_TRUE(same_frame(r.frame, make(i))) << "line " << reader.line_number();
    ASSERT_EQ(r.time_ns, 1'700'000'000'000'000'000ull + static_cast<std::uint64_t>(i) * 1000);
    ASSERT_EQ(r.interface_name(), i % 2 ? "can1" : "can0");
  }
  EXPECT_EQ(i, kFrames);
  std::remove(path.c_str());
}

TEST(CandumpLogWriter, CountsWhatAFullRingDropsAndNeverBlocks) {
  const std::string path = temp_path("candump_full");
  CandumpLogWriter writer(path, {"can0"}, 4);
  std::uint64_t accepted = 0;
  constexpr int kAttempts = 200'000;  // far faster than a 1 ms polling writer can drain 4 slots
  for (int i = 0; i < kAttempts; ++i) accepted += writer.log(0, 0, frame(1, false, false, false, 1)) ? 1 : 0;
  EXPECT_FALSE(writer.log(0, 1, frame(1, false, false, false, 1)));  // no interface 1
  EXPECT_FALSE(writer.log(0, -1, frame(1, false, false, false, 1)));
  writer.close();
  EXPECT_GT(writer.dropped(), 0u);
  EXPECT_EQ(accepted + writer.dropped(), static_cast<std::uint64_t>(kAttempts) + 2);
  EXPECT_EQ(writer.written(), accepted);
  EXPECT_FALSE(writer.log(0, 0, frame(1, false, false, false, 1)));  // closed
  std::remove(path.c_str());
}

TEST(CandumpLogWriter, CountsFramesCanCannotCarryAndKeepsTheRest) {
  const std::string path = temp_path("candump_invalid");
  CandumpLogWriter writer(path, {"can0"}, 16);
  EXPECT_TRUE(writer.log(1000, 0, frame(0x800, false, false, false, 1)));  // an 11-bit id cannot be 0x800
  EXPECT_TRUE(writer.log(2000, 0, frame(0x7FF, false, false, false, 1)));
  writer.close();
  EXPECT_EQ(writer.write_failures(), 1u);
  EXPECT_EQ(writer.written(), 1u);
  EXPECT_NE(writer.write_error().find("id 0x800"), std::string::npos) << writer.write_error();
  CandumpLogReader reader(path);
  CandumpRecord r;
  ASSERT_TRUE(reader.next(r));
  EXPECT_EQ(r.frame.id, 0x7FFu);
  EXPECT_FALSE(reader.next(r));
  std::remove(path.c_str());
}

TEST(CandumpLogWriter, RefusesUnusableNamesAndPaths) {
  EXPECT_THROW(CandumpLogWriter("/nonexistent/dir/x.log", {"can0"}), std::runtime_error);
  EXPECT_THROW(CandumpLogWriter(temp_path("candump_names"), {"can 0"}), std::runtime_error);
  EXPECT_THROW(CandumpLogWriter(temp_path("candump_names"), {}), std::runtime_error);
}

TEST(CandumpLogPaths, TimestampGoesBeforeTheExtension) {
  const std::time_t t = 1797486012;  // 2026-12-17 05:40:12 UTC
  EXPECT_EQ(timestamped_log_path("/var/log/airec/session.log", t),
            "/var/log/airec/session-20261217T054012Z.log");
  EXPECT_EQ(timestamped_log_path("session.log", t, 2), "session-20261217T054012Z-2.log");
  EXPECT_EQ(timestamped_log_path("/var/log/a.b/session", t), "/var/log/a.b/session-20261217T054012Z");
  EXPECT_EQ(timestamped_log_path("/tmp/.log", t), "/tmp/.log-20261217T054012Z");
}

std::string contents(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A service with a fixed --log path, restarted: every session keeps its file, the earlier ones untouched.
TEST(CandumpLogPaths, ASessionLogNeverOverwritesAnEarlierOne) {
  const std::string path = temp_path("candump_session") + ".log";
  const std::time_t t = 1797486012;
  std::vector<std::string> chosen(3);
  for (int session = 0; session < 3; ++session) {
    auto writer = create_session_log(path, {"can0"}, t, chosen[static_cast<std::size_t>(session)]);
    ASSERT_TRUE(writer->log(1000u * static_cast<std::uint64_t>(session + 1), 0,
                            frame(0x100, false, false, false, 1)));
    writer->close();
  }
  EXPECT_EQ(chosen[0], path);
  EXPECT_EQ(chosen[1], timestamped_log_path(path, t));
  EXPECT_EQ(chosen[2], timestamped_log_path(path, t, 2));  // the same second: counted on
  for (int session = 0; session < 3; ++session) {
    CandumpLogReader reader(chosen[static_cast<std::size_t>(session)]);
    CandumpRecord r;
    ASSERT_TRUE(reader.next(r));
    EXPECT_EQ(r.time_ns, 1000u * static_cast<std::uint64_t>(session + 1)) << "session " << session;
    EXPECT_FALSE(reader.next(r));
  }
  // The writer itself: kCreateNew refuses an existing file and leaves it as it was; kReplace truncates.
  const std::string before = contents(path);
  EXPECT_THROW(CandumpLogWriter(path, {"can0"}, 16, LogFileMode::kCreateNew), CandumpLogExists);
  EXPECT_EQ(contents(path), before);
  CandumpLogWriter(path, {"can0"}, 16, LogFileMode::kReplace).close();
  EXPECT_EQ(contents(path), "");
  for (const auto& p : chosen) std::remove(p.c_str());
}

}  // namespace
}  // namespace airec::host::bridge
