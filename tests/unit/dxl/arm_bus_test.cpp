#include "airec/dxl/arm_bus.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace airec::dxl {
namespace {

// A bus whose replies are scripted: receive() hands out the queued bytes, at most the requested amount.
struct ScriptedBus {
  std::vector<std::vector<std::uint8_t>> sent;
  std::vector<std::uint8_t> reply;
  std::size_t at = 0;
  bool send(std::span<const std::uint8_t> tx) {
    sent.emplace_back(tx.begin(), tx.end());
    return true;
  }
  std::size_t receive(std::span<std::uint8_t> rx, std::uint64_t) {
    std::size_t n = 0;
    while (n < rx.size() && at < reply.size()) rx[n++] = reply[at++];
    return n;
  }
  std::uint32_t baud_rate() const { return 4'000'000; }
};
struct StepClock {
  std::uint64_t t = 0;
  std::uint64_t now_ns() { return t += 1000; }
};

std::array<std::uint8_t, 10> feedback_bytes(std::int16_t current, std::int32_t velocity,
                                            std::int32_t position) {
  std::array<std::uint8_t, 10> d{};
  write_le(d, 0, 2, static_cast<std::uint16_t>(current));
  write_le(d, 2, 4, static_cast<std::uint32_t>(velocity));
  write_le(d, 6, 4, static_cast<std::uint32_t>(position));
  return d;
}

void append_status(std::vector<std::uint8_t>& stream, std::uint8_t id, std::span<const std::uint8_t> data,
                   std::uint8_t error = 0) {
  std::array<std::uint8_t, 64> pkt{};
  const EncodeResult r = encode_status(id, error, data, pkt);
  ASSERT_TRUE(r.ok());
  stream.insert(stream.end(), pkt.begin(), pkt.begin() + static_cast<long>(r.size_bytes));
}

const std::array<std::uint8_t, 3> kIds{1, 2, 3};

TEST(ArmBus, SyncReadDecodesEveryServo) {
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({kIds, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
  EXPECT_EQ(arm.expected_reply_bytes(), 3u * 21u);
  for (std::uint8_t id : kIds)
    append_status(bus.reply, id, feedback_bytes(static_cast<std::int16_t>(-10 * id), 5 * id, 2048 + id));
  ArmFeedback fb;
  EXPECT_TRUE(arm.read_feedback(fb));
  ASSERT_EQ(bus.sent.size(), 1u);
  EXPECT_EQ(bus.sent[0][7], 0x82);  // Sync Read
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(fb.servos[i].valid);
    EXPECT_EQ(fb.servos[i].current_lsb, -10 * (i + 1));
    EXPECT_EQ(fb.servos[i].velocity_lsb, 5 * (i + 1));
    EXPECT_EQ(fb.servos[i].position_ticks, 2048 + i + 1);
  }
}

TEST(ArmBus, FastSyncReadDecodesTheCombinedReply) {
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({kIds, ReadMode::kFastSyncRead, 800'000, 0, 3}), Result::kOk);
  std::array<std::array<std::uint8_t, 10>, 3> data{feedback_bytes(1, 2, 3), feedback_bytes(-4, -5, -6),
                                                   feedback_bytes(7, 8, 100000)};
  std::array<FastReadSegment, 3> seg{{{1, 0, data[0]}, {2, 0x80, data[1]}, {3, 0, data[2]}}};
  std::array<std::uint8_t, 128> pkt{};
  const EncodeResult r = encode_fast_read_reply(seg, pkt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.size_bytes, arm.expected_reply_bytes());
  bus.reply.assign(pkt.begin(), pkt.begin() + static_cast<long>(r.size_bytes));
  ArmFeedback fb;
  EXPECT_TRUE(arm.read_feedback(fb));
  EXPECT_EQ(bus.sent[0][7], 0x8A);
  EXPECT_EQ(fb.servos[1].current_lsb, -4);
  EXPECT_EQ(fb.servos[2].position_ticks, 100000);
  EXPECT_EQ(fb.alert_mask, 0b010);  // servo 2's hardware alert bit
}

TEST(ArmBus, BadOrMissingRepliesAreFlaggedNeverUsed) {
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({kIds, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
  const auto good = feedback_bytes(1, 1, 1);
  append_status(bus.reply, 1, good);
  std::vector<std::uint8_t> corrupt;
  append_status(corrupt, 2, good);
  corrupt[12] ^= 0x40;  // a data bit flipped on the wire: CRC fails
  bus.reply.insert(bus.reply.end(), corrupt.begin(), corrupt.end());
  append_status(bus.reply, 3, good, /*error=*/4);  // data range error: the reply carries no valid data
  ArmFeedback fb;
  EXPECT_FALSE(arm.read_feedback(fb));
  EXPECT_EQ(fb.invalid_mask, 0b110);
  EXPECT_TRUE(fb.servos[0].valid);
  EXPECT_EQ(arm.receiver_statistics().crc_errors, 1u);
  // Servo 3 now stops answering: vanished after 3 ticks in a row, not before.
  for (int tick = 1; tick <= 3; ++tick) {
    bus.reply.clear();
    bus.at = 0;
    append_status(bus.reply, 1, good);
    append_status(bus.reply, 2, good);
    arm.read_feedback(fb);
    EXPECT_EQ(fb.invalid_mask, 0b100);
    EXPECT_EQ(fb.vanished_mask, tick < 2 ? 0u : 0b100u) << "tick " << tick;  // 1 miss before + 2 = 3
  }
  EXPECT_EQ(arm.statistics().incomplete_reads, 4u);
}

TEST(ArmBus, StuffedRepliesLongerThanExpectedAreStillRead) {
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({kIds, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
  // Position 0x00FDFFFF... little-endian FF FF FD inside the data: the status gets a stuffing byte.
  std::array<std::uint8_t, 10> d = feedback_bytes(0, 0, 0);
  d[6] = 0xFF;
  d[7] = 0xFF;
  d[8] = 0xFD;
  for (std::uint8_t id : kIds) append_status(bus.reply, id, d);
  EXPECT_GT(bus.reply.size(), arm.expected_reply_bytes());
  ArmFeedback fb;
  EXPECT_TRUE(arm.read_feedback(fb));
  EXPECT_EQ(fb.servos[2].position_ticks, 0x00FDFFFF);
}

// An FD in the data that is no stuffing (not after FF FF FD) sends the reply down the full decode; replies in
// another order than the request still land in their servos' slots (the in-place path looks for the next
// servo first, then everywhere).
TEST(ArmBus, RepliesWithALoneFdAndOutOfOrderAreRead) {
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({kIds, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
  std::array<std::uint8_t, 10> lone_fd = feedback_bytes(0, 0, 0);
  lone_fd[0] = 0xFD;  // Present Current 0x00FD
  append_status(bus.reply, kIds[2], feedback_bytes(7, -7, 1234));
  append_status(bus.reply, kIds[0], lone_fd);
  append_status(bus.reply, kIds[1], feedback_bytes(-3, 3, -1234));
  ArmFeedback fb;
  ASSERT_TRUE(arm.read_feedback(fb));
  EXPECT_EQ(fb.servos[0].current_lsb, 0xFD);
  EXPECT_EQ(fb.servos[1].position_ticks, -1234);
  EXPECT_EQ(fb.servos[2].position_ticks, 1234);
  EXPECT_EQ(fb.servos[2].velocity_lsb, -7);
}

TEST(ArmBus, WritesGoalCurrentsInOneSyncWrite) {
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({kIds, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
  const std::array<std::int16_t, 3> currents{43, -43, 0};
  EXPECT_TRUE(arm.write_goal_currents(currents));
  ASSERT_EQ(bus.sent.size(), 1u);
  const auto& p = bus.sent[0];
  EXPECT_EQ(p[7], 0x83);
  EXPECT_EQ(p[8] | (p[9] << 8), 102);  // Goal Current
  EXPECT_EQ(p[12], 1);
  EXPECT_EQ(static_cast<std::int16_t>(p[13] | (p[14] << 8)), 43);
  EXPECT_EQ(static_cast<std::int16_t>(p[16] | (p[17] << 8)), -43);
  EXPECT_FALSE(arm.write_goal_currents(std::span(currents).first(2)));  // wrong count: refused
}

// write_goal_currents() patches a packet encoded at configure(): the bytes must be encode_sync_write()'s for
// any currents, including those whose bytes are FF or FD (the stuffing pattern's), and any servo IDs.
TEST(ArmBus, PatchedGoalCurrentWriteEqualsTheFullEncoder) {
  const std::vector<std::vector<std::uint8_t>> id_sets = {
      {1, 2, 3, 4, 5, 6, 7, 8, 9}, {252, 0, 0xFC, 0xFB, 17}, {42}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}};
  std::mt19937 rng(20261212);
  const std::array<std::int16_t, 6> edges{
      -1, -3, 0x7FFF, -0x8000, static_cast<std::int16_t>(0xFDFF), static_cast<std::int16_t>(0xFFFD)};
  for (const auto& ids : id_sets) {
    ScriptedBus bus;
    StepClock clock;
    ArmBus<ScriptedBus, StepClock> arm(bus, clock);
    ASSERT_EQ(arm.configure({ids, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
    for (int trial = 0; trial < 2000; ++trial) {
      std::vector<std::int16_t> currents(ids.size());
      for (auto& c : currents)
        c = trial % 3 == 0 ? edges[rng() % edges.size()] : static_cast<std::int16_t>(rng() & 0xFFFF);
      ASSERT_TRUE(arm.write_goal_currents(currents));
      std::vector<std::array<std::uint8_t, 2>> data(ids.size());
      std::vector<SyncWriteEntry> entries(ids.size());
      for (std::size_t i = 0; i < ids.size(); ++i) {
        data[i] = {static_cast<std::uint8_t>(currents[i]), static_cast<std::uint8_t>(currents[i] >> 8)};
        entries[i] = {ids[i], data[i]};
      }
      std::array<std::uint8_t, 128> want{};
      const EncodeResult r = encode_sync_write(102, 2, entries, want);
      ASSERT_TRUE(r.ok());
      ASSERT_EQ(bus.sent.back(),
                std::vector<std::uint8_t>(want.begin(), want.begin() + static_cast<long>(r.size_bytes)))
          << "trial " << trial;
    }
    EXPECT_EQ(arm.statistics().writes, 2000u);
  }
}

}  // namespace
}  // namespace airec::dxl
