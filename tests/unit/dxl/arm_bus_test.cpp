#include "airec/dxl/arm_bus.hpp"

#include <gtest/gtest.h>

#include <algorithm>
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

// The in-place Sync Read path against a reference built from the receiver alone: the same stream, pushed
// byte by byte through a Receiver and decoded with decode_status, gives the readings ArmBus must report
// (first usable reply per servo asked, no error) and the receiver statistics it must count. The streams mix
// good replies with the cases the in-place path hands over: FD and FF FF FD in the data (stuffed on the
// wire), error replies, bit flips, replies out of order, duplicated, missing, and noise between replies.
TEST(ArmBus, InPlaceSyncReadEqualsTheReceiverPath) {
  const std::vector<std::uint8_t> ids{1, 2, 3, 4, 5, 6, 7, 8, 9};
  std::mt19937 rng(4);
  for (int trial = 0; trial < 3000; ++trial) {
    ScriptedBus bus;
    StepClock clock;
    ArmBus<ScriptedBus, StepClock> arm(bus, clock);
    ASSERT_EQ(arm.configure({ids, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
    std::vector<std::uint8_t> order(ids);
    if (trial % 7 == 3) std::swap(order[rng() % 9], order[rng() % 9]);
    for (const std::uint8_t id : order) {
      if (trial % 5 == 1 && rng() % 9 == 0) continue;  // missing
      std::array<std::uint8_t, 10> d{};
      for (auto& b : d) {
        const unsigned r = rng() % 8;
        b = r == 0 ? 0xFD : r == 1 ? 0xFF : static_cast<std::uint8_t>(rng());
      }
      if (trial % 4 == 0 && rng() % 3 == 0) {  // FF FF FD somewhere in the data: stuffed
        const std::size_t at = rng() % 8;
        d[at] = 0xFF;
        d[at + 1] = 0xFF;
        d[at + 2] = 0xFD;
      }
      const std::uint8_t err = rng() % 20 == 0 ? static_cast<std::uint8_t>(1 + rng() % 7) : std::uint8_t{0};
      const std::size_t before = bus.reply.size();
      append_status(bus.reply, id, d, static_cast<std::uint8_t>(err | (rng() % 10 == 0 ? 0x80 : 0)));
      if (trial % 3 == 2 && rng() % 6 == 0)  // a bit flip anywhere in this reply
        bus.reply[before + rng() % (bus.reply.size() - before)] ^=
            static_cast<std::uint8_t>(1u << (rng() % 8));
      if (trial % 6 == 5 && rng() % 5 == 0) bus.reply.push_back(static_cast<std::uint8_t>(rng()));  // noise
      if (trial % 11 == 7 && rng() % 9 == 0) append_status(bus.reply, id, d);                       // twice
    }
    ArmFeedback fb;
    arm.read_feedback(fb);
    // Reference: the bytes ArmBus took (it stops once every servo answered), through the receiver byte by
    // byte, then decode_status, first usable reply per servo.
    Receiver rx;
    std::array<ServoFeedback, 9> want{};
    std::array<std::uint8_t, 64> params{};
    for (std::size_t k = 0; k < bus.at; ++k) {
      const std::uint8_t b = bus.reply[k];
      for (RxEvent e = rx.push_byte(b); e != RxEvent::kNone; e = rx.poll()) {
        StatusPacket st;
        if (e != RxEvent::kPacketReady ||
            decode_status(rx.packet(), params, st, CrcCheck::kAlreadyVerified) != Result::kOk)
          continue;
        const auto it = std::find(ids.begin(), ids.end(), st.id);
        if (it == ids.end() || st.params.size() != 10 || error_number(st.error) != ErrorNumber::kNone)
          continue;
        ServoFeedback& f = want[static_cast<std::size_t>(it - ids.begin())];
        if (f.valid) continue;
        f.current_lsb = static_cast<std::int16_t>(st.params[0] | (st.params[1] << 8));
        std::uint32_t v = 0, q = 0;
        ASSERT_TRUE(read_le(st.params, 2, 4, v) && read_le(st.params, 6, 4, q));
        f.velocity_lsb = static_cast<std::int32_t>(v);
        f.position_ticks = static_cast<std::int32_t>(q);
        f.servo_error = st.error;
        f.valid = true;
      }
    }
    for (std::size_t i = 0; i < 9; ++i) {
      ASSERT_EQ(fb.servos[i].valid, want[i].valid) << "trial " << trial << " servo " << i;
      if (!want[i].valid) continue;
      EXPECT_EQ(fb.servos[i].current_lsb, want[i].current_lsb);
      EXPECT_EQ(fb.servos[i].velocity_lsb, want[i].velocity_lsb);
      EXPECT_EQ(fb.servos[i].position_ticks, want[i].position_ticks);
      EXPECT_EQ(fb.servos[i].servo_error, want[i].servo_error);
    }
    EXPECT_EQ(arm.receiver_statistics().packets, rx.stats().packets) << "trial " << trial;
    EXPECT_EQ(arm.receiver_statistics().crc_errors, rx.stats().crc_errors) << "trial " << trial;
  }
}

// A configure() that fails after a good one leaves no fast path of the old layout: the write is encoded in
// full for the IDs now held, and a reply is matched to the servos now asked.
TEST(ArmBus, AFailedReconfigureLeavesNoStaleFastPath) {
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({kIds, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
  const std::array<std::uint8_t, 3> repeated{4, 5, 4};  // refused: an ID twice
  EXPECT_NE(arm.configure({repeated, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
  append_status(bus.reply, kIds[0], feedback_bytes(1, 2, 3));
  ArmFeedback fb;
  arm.read_feedback(fb);
  EXPECT_FALSE(fb.servos[0].valid);  // servo 1 was not asked this time
}

// write_goal_currents() patches a packet encoded at configure(): the bytes must be encode_sync_write()'s for
// any currents, including those whose bytes are FF or FD (the stuffing pattern's), and any servo IDs.
TEST(ArmBus, PatchedGoalCurrentWriteEqualsTheFullEncoder) {
  const std::vector<std::vector<std::uint8_t>> id_sets = {
      {1, 2, 3, 4, 5, 6, 7, 8, 9}, {252, 0, 0xFB, 0xFA, 17}, {42}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}};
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

// write_goal_currents_then_zero (DxlJointBus's write: the joints' currents, then 0 for the gripper trigger)
// sends exactly what write_goal_currents sends for the currents padded with zeros, for every count of given
// currents; more currents than servos are refused and nothing is sent.
TEST(ArmBus, ZeroPaddedGoalCurrentWriteEqualsThePaddedWrite) {
  const std::vector<std::vector<std::uint8_t>> id_sets = {
      {1, 2, 3, 4, 5, 6, 7, 8, 9}, {252, 0, 0xFB, 0xFA, 17}, {42}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}};
  std::mt19937 rng(20261221);
  for (const auto& ids : id_sets) {
    ScriptedBus bus, padded_bus;
    StepClock clock, padded_clock;
    ArmBus<ScriptedBus, StepClock> arm(bus, clock), padded_arm(padded_bus, padded_clock);
    ASSERT_EQ(arm.configure({ids, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
    ASSERT_EQ(padded_arm.configure({ids, ReadMode::kSyncRead, 800'000, 0, 3}), Result::kOk);
    for (int trial = 0; trial < 500; ++trial) {
      for (std::size_t given = 0; given <= ids.size(); ++given) {
        std::vector<std::int16_t> padded(ids.size(), 0);
        for (std::size_t i = 0; i < given; ++i) padded[i] = static_cast<std::int16_t>(rng() & 0xFFFF);
        ASSERT_TRUE(arm.write_goal_currents_then_zero(std::span<const std::int16_t>(padded.data(), given)));
        ASSERT_TRUE(padded_arm.write_goal_currents(padded));
        ASSERT_EQ(bus.sent.back(), padded_bus.sent.back()) << "trial " << trial << ", " << given << " given";
      }
    }
    const std::vector<std::int16_t> too_many(ids.size() + 1, 1);
    const std::size_t sent = bus.sent.size();
    EXPECT_FALSE(arm.write_goal_currents_then_zero(too_many));
    EXPECT_EQ(bus.sent.size(), sent);
    EXPECT_EQ(arm.statistics().writes, 500u * (ids.size() + 1));
  }
}

}  // namespace
}  // namespace airec::dxl
