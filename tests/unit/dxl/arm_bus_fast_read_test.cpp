// ArmBus's Fast Sync Read, the leader's default read: the combined reply taken in place
// (take_fast_reply_in_place) must give what the receiver path gives (Receiver, then
// decode_fast_sync_read_reply), for good replies and for every kind of damage the bus can do to one.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "airec/dxl/arm_bus.hpp"

namespace airec::dxl {
namespace {

struct ScriptedBus {
  std::vector<std::uint8_t> reply;
  std::size_t at = 0;
  bool send(std::span<const std::uint8_t>) { return true; }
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

using Bytes = std::vector<std::uint8_t>;

Bytes fast_reply(const std::vector<std::uint8_t>& ids, const std::vector<std::array<std::uint8_t, 10>>& data,
                 const std::vector<std::uint8_t>& errors) {
  std::vector<FastReadSegment> seg(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) seg[i] = {ids[i], errors[i], data[i]};
  std::array<std::uint8_t, 256> pkt{};
  const EncodeResult r = encode_fast_read_reply(seg, pkt);
  EXPECT_TRUE(r.ok());
  return Bytes(pkt.begin(), pkt.begin() + static_cast<long>(r.size_bytes));
}

// What the receiver path makes of `bytes`: each packet framed byte by byte, decoded in full, the first
// usable reading per servo kept.
std::array<ServoFeedback, kMaxArmServos> reference(const std::vector<std::uint8_t>& ids,
                                                   std::span<const std::uint8_t> bytes, Receiver& rx) {
  std::array<ServoFeedback, kMaxArmServos> want{};
  for (const std::uint8_t b : bytes) {
    for (RxEvent e = rx.push_byte(b); e != RxEvent::kNone; e = rx.poll()) {
      if (e != RxEvent::kPacketReady) continue;
      std::array<FastReadEntry, kMaxArmServos> entries{};
      if (decode_fast_sync_read_reply(rx.packet(), ids, 10,
                                      std::span<FastReadEntry>(entries.data(), ids.size())) != Result::kOk)
        continue;
      for (std::size_t i = 0; i < ids.size(); ++i) {
        ServoFeedback& f = want[i];
        if (f.valid || error_number(entries[i].error) != ErrorNumber::kNone) continue;
        std::uint32_t c = 0, v = 0, q = 0;
        EXPECT_TRUE(read_le(entries[i].data, 0, 2, c) && read_le(entries[i].data, 2, 4, v) &&
                    read_le(entries[i].data, 6, 4, q));
        f.current_lsb = static_cast<std::int16_t>(c);
        f.velocity_lsb = static_cast<std::int32_t>(v);
        f.position_ticks = static_cast<std::int32_t>(q);
        f.servo_error = entries[i].error;
        f.valid = true;
      }
    }
  }
  return want;
}

TEST(ArmBusFastSyncRead, InPlaceEqualsTheReceiverPath) {
  std::mt19937 rng(20261212);
  int in_place_trials = 0;
  for (int trial = 0; trial < 6000; ++trial) {
    std::vector<std::uint8_t> ids{1, 2, 3, 4, 5, 6, 7, 8, 9};
    if (trial % 13 == 4) ids = {252, 0, 17, 42, 2};  // other IDs and counts
    ScriptedBus bus;
    StepClock clock;
    ArmBus<ScriptedBus, StepClock> arm(bus, clock);
    ASSERT_EQ(arm.configure({ids, ReadMode::kFastSyncRead, 800'000, 0, 3}), Result::kOk);
    std::vector<std::array<std::uint8_t, 10>> data(ids.size());
    std::vector<std::uint8_t> errors(ids.size(), 0);
    for (auto& d : data)
      for (auto& b : d) {
        const unsigned r = rng() % 8;  // many FF and FD bytes: nothing of a fast reply is stuffed
        b = r == 0 ? 0xFD : r == 1 ? 0xFF : static_cast<std::uint8_t>(rng());
      }
    for (auto& e : errors) {
      if (rng() % 15 == 0) e = static_cast<std::uint8_t>(1 + rng() % 7);
      if (rng() % 10 == 0) e = static_cast<std::uint8_t>(e | 0x80);  // hardware alert: reading still used
    }
    std::vector<std::uint8_t> reply_ids = ids;
    if (trial % 9 == 2) std::swap(reply_ids[rng() % ids.size()], reply_ids[rng() % ids.size()]);
    Bytes r = fast_reply(reply_ids, data, errors);
    switch (trial % 8) {
      case 1:  // a bit flip anywhere
        r[rng() % r.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 2:  // noise before the reply
        r.insert(r.begin(), static_cast<std::uint8_t>(rng()));
        break;
      case 3:  // cut short (the last servo silent, or a dropped byte)
        r.resize(r.size() - 1 - rng() % 20);
        break;
      case 4:  // a second copy after it
        if (rng() % 2 == 0) {
          const Bytes copy = r;
          r.insert(r.end(), copy.begin(), copy.end());
        }
        break;
      case 5: {  // a damaged reply, then a good one
        Bytes bad = r;
        bad[rng() % bad.size()] ^= 0x10;
        r.insert(r.begin(), bad.begin(), bad.end());
        break;
      }
      default:
        break;
    }
    bus.reply = r;
    ArmFeedback fb;
    arm.read_feedback(fb);
    Receiver rx;
    const auto want = reference(ids, std::span<const std::uint8_t>(bus.reply.data(), bus.at), rx);
    if (trial % 8 == 0 && trial % 9 != 2) ++in_place_trials;
    for (std::size_t i = 0; i < ids.size(); ++i) {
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
  EXPECT_GT(in_place_trials, 500);
}

// One corrupted combined reply loses every servo for that tick (the cost of one framing for nine), and the
// next good one reads them all again.
TEST(ArmBusFastSyncRead, ACorruptedReplyLosesEveryServoForOneRead) {
  const std::vector<std::uint8_t> ids{1, 2, 3, 4, 5, 6, 7, 8, 9};
  ScriptedBus bus;
  StepClock clock;
  ArmBus<ScriptedBus, StepClock> arm(bus, clock);
  ASSERT_EQ(arm.configure({ids, ReadMode::kFastSyncRead, 800'000, 0, 3}), Result::kOk);
  const std::vector<std::array<std::uint8_t, 10>> data(ids.size(), std::array<std::uint8_t, 10>{1, 2, 3});
  const Bytes good = fast_reply(ids, data, std::vector<std::uint8_t>(ids.size(), 0));
  Bytes bad = good;
  bad[40] ^= 0x01;
  bus.reply = bad;
  ArmFeedback fb;
  EXPECT_FALSE(arm.read_feedback(fb));
  EXPECT_EQ(fb.invalid_mask, 0x1FF);
  EXPECT_EQ(arm.receiver_statistics().crc_errors, 1u);
  bus.reply = good;
  bus.at = 0;
  EXPECT_TRUE(arm.read_feedback(fb));
  EXPECT_EQ(fb.servos[8].current_lsb, 0x0201);
  EXPECT_EQ(arm.receiver_statistics().packets, 1u);
}

}  // namespace
}  // namespace airec::dxl
