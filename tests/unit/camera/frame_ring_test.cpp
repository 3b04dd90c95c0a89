// The nearest-frame matcher and the camera frame ring (host/src/camera/frame_ring): nearest in time, ties,
// empty, all too far; the ring's oldest-first reuse, stale copies refused, concurrent writer and reader.
#include "camera/frame_ring.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace airec::host::camera {
namespace {

constexpr std::int64_t kMs = 1'000'000;

std::vector<FrameStamp> stamps_at(std::initializer_list<std::int64_t> times_ms) {
  std::vector<FrameStamp> s;
  std::uint32_t seq = 10;
  for (std::int64_t t : times_ms) s.push_back(FrameStamp{t * kMs, seq++, true});
  return s;
}

TEST(FrameMatcher, EmptyOrNoValidFrame) {
  EXPECT_EQ(match_nearest_frame({}, 100 * kMs, 20 * kMs).status, MatchStatus::kNoFrame);
  std::vector<FrameStamp> invalid = stamps_at({100, 101});
  for (auto& s : invalid) s.valid = false;
  EXPECT_EQ(match_nearest_frame(invalid, 100 * kMs, 20 * kMs).status, MatchStatus::kNoFrame);
}

TEST(FrameMatcher, NearestInTimeWhateverTheSlotOrder) {
  // Slots out of time order, as a ring's are after it wraps.
  const std::vector<FrameStamp> s = stamps_at({66, 99, 0, 33});
  FrameMatch m = match_nearest_frame(s, 40 * kMs, 16 * kMs);
  EXPECT_EQ(m.status, MatchStatus::kMatched);
  EXPECT_EQ(m.index, 3u);
  EXPECT_EQ(m.sequence, 13u);
  EXPECT_EQ(m.offset_ns, -7 * kMs);
  EXPECT_EQ(m.timestamp_ns, 33 * kMs);
  m = match_nearest_frame(s, 60 * kMs, 16 * kMs);
  EXPECT_EQ(m.index, 0u);
  EXPECT_EQ(m.offset_ns, 6 * kMs);  // a frame after the sample: positive
  m = match_nearest_frame(s, 200 * kMs, 200 * kMs);
  EXPECT_EQ(m.index, 1u);  // the newest, for a sample after every frame
  // An invalid slot is skipped even when it would be nearest.
  std::vector<FrameStamp> with_hole = s;
  with_hole[3].valid = false;
  m = match_nearest_frame(with_hole, 34 * kMs, 40 * kMs);
  EXPECT_EQ(m.timestamp_ns, 66 * kMs);  // 0 ms is 34 away, 66 is 32 away: 66 wins
  EXPECT_EQ(m.index, 0u);
}

TEST(FrameMatcher, TieGoesToTheEarlierFrame) {
  for (const auto& s : {stamps_at({40, 80}), stamps_at({80, 40})}) {
    const FrameMatch m = match_nearest_frame(s, 60 * kMs, 20 * kMs);
    EXPECT_EQ(m.status, MatchStatus::kMatched);  // exactly at the bound is still matched
    EXPECT_EQ(m.timestamp_ns, 40 * kMs);
    EXPECT_EQ(m.offset_ns, -20 * kMs);
  }
}

TEST(FrameMatcher, AllTooFarNamesTheNearestAnyway) {
  const std::vector<FrameStamp> old = stamps_at({0, 10, 20});
  FrameMatch m = match_nearest_frame(old, 100 * kMs, 15 * kMs);
  EXPECT_EQ(m.status, MatchStatus::kTooFar);
  EXPECT_EQ(m.timestamp_ns, 20 * kMs);
  EXPECT_EQ(m.offset_ns, -80 * kMs);
  // Frames only from the future are too far as well.
  m = match_nearest_frame(old, -50 * kMs, 15 * kMs);
  EXPECT_EQ(m.status, MatchStatus::kTooFar);
  EXPECT_EQ(m.offset_ns, 50 * kMs);
  // One nanosecond past the bound.
  m = match_nearest_frame(old, 20 * kMs + 15 * kMs + 1, 15 * kMs);
  EXPECT_EQ(m.status, MatchStatus::kTooFar);
}

void write_frame(FrameRing& ring, std::int64_t t_ns, std::uint32_t seq) {
  const std::span<std::uint8_t> img = ring.begin_write();
  ASSERT_FALSE(img.empty());
  std::fill(img.begin(), img.end(), static_cast<std::uint8_t>(seq));
  ring.end_write(t_ns, seq);
}

TEST(FrameRing, KeepsTheLatestFramesAndCopiesTheNearest) {
  FrameRing ring(4, 8, 6);
  ASSERT_EQ(ring.frame_bytes(), 8u * 6u * 3u);
  std::vector<std::uint8_t> out(ring.frame_bytes(), 0);
  EXPECT_EQ(ring.copy_nearest(0, kMs, out).status, MatchStatus::kNoFrame);
  EXPECT_EQ(ring.copy_latest(out).status, MatchStatus::kNoFrame);
  for (std::uint32_t seq = 1; seq <= 6; ++seq) write_frame(ring, seq * 33 * kMs, seq);
  // Four slots: frames 3..6 remain, 1 and 2 were the oldest and were reused.
  std::vector<FrameStamp> st(ring.slot_count());
  ring.stamps(st);
  std::vector<std::uint32_t> seqs;
  for (const auto& s : st) seqs.push_back(s.sequence);
  std::sort(seqs.begin(), seqs.end());
  EXPECT_EQ(seqs, (std::vector<std::uint32_t>{3, 4, 5, 6}));

  FrameMatch m = ring.copy_nearest(4 * 33 * kMs + 2 * kMs, 16 * kMs, out);
  EXPECT_EQ(m.status, MatchStatus::kMatched);
  EXPECT_EQ(m.sequence, 4u);
  EXPECT_EQ(m.offset_ns, -2 * kMs);
  EXPECT_TRUE(std::all_of(out.begin(), out.end(), [](std::uint8_t b) { return b == 4; }));
  // A sample from before the ring's oldest frame: too far, and nothing is copied.
  std::fill(out.begin(), out.end(), 0);
  EXPECT_EQ(ring.copy_nearest(33 * kMs, 16 * kMs, out).status, MatchStatus::kTooFar);
  EXPECT_TRUE(std::all_of(out.begin(), out.end(), [](std::uint8_t b) { return b == 0; }));
  m = ring.copy_latest(out);
  EXPECT_EQ(m.sequence, 6u);
  EXPECT_TRUE(std::all_of(out.begin(), out.end(), [](std::uint8_t b) { return b == 6; }));
}

TEST(FrameRing, StaleCopyRefusedAndTooFewSlotsRaised) {
  FrameRing ring(1, 2, 2);
  EXPECT_EQ(ring.slot_count(), 3u);
  write_frame(ring, 1, 1);
  std::vector<FrameStamp> st(ring.slot_count());
  ring.stamps(st);
  const auto slot = static_cast<std::size_t>(
      std::find_if(st.begin(), st.end(), [](const FrameStamp& s) { return s.valid; }) - st.begin());
  for (std::uint32_t seq = 2; seq <= 4; ++seq) write_frame(ring, seq, seq);  // frame 1's slot reused by 4
  std::vector<std::uint8_t> out(ring.frame_bytes());
  EXPECT_FALSE(ring.copy_frame(slot, 1, out));
  EXPECT_TRUE(ring.copy_frame(slot, 4, out));
  std::vector<std::uint8_t> small(ring.frame_bytes() - 1);
  EXPECT_FALSE(ring.copy_frame(slot, 4, small));
}

// A writer at full speed against a reader: every copy the reader gets is one whole frame (all bytes equal its
// sequence), never a mix of two, and the writer always finds a slot.
TEST(FrameRing, ConcurrentReaderNeverSeesATornFrame) {
  FrameRing ring(3, 64, 48);
  std::atomic<bool> done{false};
  std::atomic<long> copies{0};
  std::atomic<int> writer_blocked{0};
  // The writer goes on until the reader has made enough copies (on a loaded machine the reader may not run
  // for a while), or a bound.
  std::thread writer([&] {
    for (std::uint32_t seq = 1; seq <= 5'000'000 && (copies.load() < 2000 || seq <= 20000); ++seq) {
      const std::span<std::uint8_t> img = ring.begin_write();
      if (img.empty()) {
        writer_blocked.fetch_add(1);
        continue;
      }
      std::fill(img.begin(), img.end(), static_cast<std::uint8_t>(seq));
      ring.end_write(static_cast<std::int64_t>(seq) * kMs, seq);
    }
    done = true;
  });
  std::vector<std::uint8_t> out(ring.frame_bytes());
  long torn = 0;
  while (!done) {
    const FrameMatch m = ring.copy_latest(out);
    if (m.status != MatchStatus::kMatched) continue;
    copies.fetch_add(1);
    const auto expected = static_cast<std::uint8_t>(m.sequence);
    if (!std::all_of(out.begin(), out.end(), [&](std::uint8_t b) { return b == expected; })) ++torn;
  }
  writer.join();
  EXPECT_GE(copies.load(), 2000);
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(writer_blocked.load(), 0);
}

}  // namespace
}  // namespace airec::host::camera
