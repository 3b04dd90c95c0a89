// The session record a live log starts with (what a replay needs besides the inputs): its frame, and the
// recorder that writes it first, at the first frame's time, as a line every candump reader takes.
#include "bridge/bridge_replay.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <string>

namespace airec::host::bridge {
namespace {

TEST(SessionRecord, RoundTripsAndIsNothingElse) {
  for (const bool engage : {false, true}) {
    const SessionRecord in{engage, 0x0123456789ABCDEFull};
    const RecordedFrame r{42, kLogRaw, encode_session_record(in)};
    SessionRecord out;
    ASSERT_TRUE(decode_session_record(r, out));
    EXPECT_EQ(out.engage_on_start, engage);
    EXPECT_EQ(out.config_identity, in.config_identity);
    EXPECT_FALSE(is_pipeline_input(r));  // run_replay takes it out before comparing outputs
  }
  const hal::CanFrame f = encode_session_record({true, 7});
  SessionRecord out;
  EXPECT_FALSE(decode_session_record(RecordedFrame{0, kLogLeader, f}, out));  // on a bus: not ours
  hal::CanFrame other_format = f;
  other_format.data[4] = 2;
  EXPECT_FALSE(decode_session_record(RecordedFrame{0, kLogRaw, other_format}, out));
  hal::CanFrame other_magic = f;
  other_magic.data[0] = 'X';
  EXPECT_FALSE(decode_session_record(RecordedFrame{0, kLogRaw, other_magic}, out));
}

TEST(SessionRecord, ConfigIdentityFollowsEveryByte) {
  const std::string a = "period_s = 0.001\n";
  std::string b = a;
  b[12] = '2';
  EXPECT_EQ(config_identity(a), config_identity(std::string(a)));
  EXPECT_NE(config_identity(a), config_identity(b));
  EXPECT_NE(config_identity(a), config_identity(a + " "));
}

TEST(SessionRecord, TheRecorderWritesItFirstAtTheFirstFramesTime) {
  const std::string path = "/tmp/airec_session_record_" + std::to_string(::getpid()) + ".log";
  {
    CandumpLogWriter writer(path, {"can0", "simfollower", "raw"});
    CandumpRecorder recorder(writer, SessionRecord{true, 99});
    hal::CanFrame f;
    f.id = 0x100;
    f.length_bytes = 1;
    recorder.record(5'000'000'000, kLogLeader, f);
    recorder.record(6'000'000'000, kLogLeader, f);
    writer.close();
  }
  CandumpLogReader reader(path);
  CandumpRecord r;
  ASSERT_TRUE(reader.next(r));
  EXPECT_EQ(r.interface_name(), "raw");
  EXPECT_EQ(r.time_ns, 5'000'000'000u);
  SessionRecord s;
  ASSERT_TRUE(decode_session_record(RecordedFrame{r.time_ns, kLogRaw, r.frame}, s));
  EXPECT_TRUE(s.engage_on_start);
  EXPECT_EQ(s.config_identity, 99u);
  int frames = 0;
  while (reader.next(r)) {
    EXPECT_EQ(r.interface_name(), "can0");
    ++frames;
  }
  EXPECT_EQ(frames, 2);  // once only
  std::remove(path.c_str());
}

}  // namespace
}  // namespace airec::host::bridge
