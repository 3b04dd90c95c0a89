// The simulated bus, byte by byte through the codec's encoders and decoders: round trips, the order and
// timing of Sync / Fast Sync / Bulk Read replies, baud-rate agreement, half-duplex collisions, every fault
// kind (produced when configured, never otherwise), and determinism. The timing test prints its figures.
#include "airec/sim/servo_bus.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <iostream>
#include <memory>
#include <span>
#include <vector>

#include "airec/dxl/arm_bus.hpp"
#include "airec/dxl/control_table.hpp"
#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/sim/arm_plant.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/world.hpp"
#include "inertia_plant.hpp"

namespace airec::sim {
namespace {

namespace xm = dxl::xm;
using Bytes = std::vector<std::uint8_t>;

using testing::InertiaPlant;

// n servos with IDs 1..n on ports 0..n-1, all on one bus. Port i starts at i * 0.1 rad so that every servo
// reads differently.
struct Rig {
  explicit Rig(std::size_t n, std::uint8_t return_delay_2us = 0, const SimServoBusConfig& bus_config = {})
      : plant(n, 0.01, 0.5), world(plant), bus(world, bus_config) {
    for (std::size_t i = 0; i < n; ++i) {
      plant.motors()[i].position_rad = 0.1 * static_cast<double>(i);
      SimServoConfig c;
      c.id = static_cast<std::uint8_t>(i + 1);
      c.return_delay_time_2us = return_delay_2us;
      servos.push_back(std::make_unique<SimServo>(c));
      EXPECT_TRUE(world.attach(*servos.back(), i));
      bus.attach(*servos.back());
    }
    for (std::size_t i = 0; i < n; ++i) ids.push_back(static_cast<std::uint8_t>(i + 1));
  }

  template <typename Encode>
  Bytes encode(Encode&& encode_into) {
    std::array<std::uint8_t, dxl::kMaxPacketBytes> out{};
    const dxl::EncodeResult r = encode_into(std::span<std::uint8_t>(out));
    EXPECT_TRUE(r.ok()) << dxl::to_string(r.result);
    return Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(r.size_bytes));
  }
  // Everything that arrives within timeout_ns of the request's end, framed. The clock ends at the deadline.
  std::vector<Bytes> transact(const Bytes& request, std::uint64_t timeout_ns = 20'000'000) {
    EXPECT_TRUE(bus.send(request));
    std::array<std::uint8_t, 4096> rx{};
    const std::size_t n = bus.receive(rx, world.now_ns() + timeout_ns);
    return frame(std::span<const std::uint8_t>(rx.data(), n));
  }
  std::vector<Bytes> frame(std::span<const std::uint8_t> bytes) {
    std::vector<Bytes> packets;
    receiver.feed(bytes, [&](dxl::RxEvent e, const dxl::Receiver& r) {
      if (e == dxl::RxEvent::kPacketReady) packets.emplace_back(r.packet().begin(), r.packet().end());
    });
    receiver.idle(10'000, [&](dxl::RxEvent, const dxl::Receiver&) {});
    return packets;
  }
  Bytes sync_read_feedback() {
    return encode([&](auto out) {
      return dxl::encode_sync_read(xm::kPresentFeedbackBlock.address, xm::kPresentFeedbackBlock.size_bytes,
                                   ids, out);
    });
  }
  Bytes fast_sync_read_feedback() {
    return encode([&](auto out) {
      return dxl::encode_fast_sync_read(xm::kPresentFeedbackBlock.address,
                                        xm::kPresentFeedbackBlock.size_bytes, ids, out);
    });
  }
  Bytes sync_write_goal_currents(std::int16_t current_lsb) {
    std::vector<std::array<std::uint8_t, 2>> data(ids.size());
    std::vector<dxl::SyncWriteEntry> entries;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      dxl::store_u16_le(data[i], static_cast<std::uint16_t>(current_lsb));
      entries.push_back({ids[i], data[i]});
    }
    return encode(
        [&](auto out) { return dxl::encode_sync_write(xm::kGoalCurrent.address, 2, entries, out); });
  }

  InertiaPlant plant;
  World world;
  SimServoBus bus;
  std::vector<std::unique_ptr<SimServo>> servos;
  Bytes ids;
  dxl::Receiver receiver;
};

struct Decoded {
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  Bytes params;
};
Decoded decode(const Bytes& packet) {
  std::array<std::uint8_t, dxl::kMaxPacketBytes> buffer{};
  dxl::StatusPacket s;
  EXPECT_EQ(dxl::decode_status(packet, buffer, s), dxl::Result::kOk);
  return Decoded{s.id, s.error, Bytes(s.params.begin(), s.params.end())};
}
std::int32_t position_in(const Bytes& feedback) {
  std::int32_t v = 0;
  EXPECT_TRUE(xm::read_signed_field(feedback, xm::kPresentFeedbackBlock.address, xm::kPresentPosition, v));
  return v;
}

// ---------------------------------------------------------------- round trips

TEST(SimServoBus, PingRoundTripCostsWireTimeAndReturnDelay) {
  Rig rig(1, 10);  // 20 us
  const Bytes ping = rig.encode([](auto out) { return dxl::encode_ping(1, out); });
  ASSERT_TRUE(rig.bus.send(ping));
  EXPECT_EQ(rig.world.now_ns(), 10u * 2500u) << "10 bytes at 4 Mbps, 2.5 us each";
  std::array<std::uint8_t, 14> rx{};
  ASSERT_EQ(rig.bus.receive(rx, rig.world.now_ns() + 1'000'000), rx.size());
  EXPECT_EQ(rig.world.now_ns(), 25'000u + 20'000u + 14u * 2500u) << "request + Return Delay + 14-byte status";
  const Decoded s = decode(Bytes(rx.begin(), rx.end()));
  EXPECT_EQ(s.id, 1);
  EXPECT_EQ(s.params, (Bytes{0xFC, 0x03, 48}));  // model 1020, firmware 48
}

TEST(SimServoBus, ReceiveWaitsUntilTheDeadlineWhenNothingComes) {
  Rig rig(1, 250);
  ASSERT_TRUE(rig.bus.send(rig.encode([](auto out) { return dxl::encode_ping(1, out); })));
  const std::uint64_t sent = rig.world.now_ns();
  std::array<std::uint8_t, 14> rx{};
  EXPECT_EQ(rig.bus.receive(rx, sent + 100'000), 0u) << "the reply starts 500 us later";
  EXPECT_EQ(rig.world.now_ns(), sent + 100'000);
  EXPECT_EQ(rig.bus.receive(std::span(rx).first(5), sent + 1'000'000), 5u);
  EXPECT_EQ(rig.world.now_ns(), sent + 500'000 + 5 * 2500) << "clock at the fifth byte's arrival";
  EXPECT_EQ(rig.bus.receive(std::span(rx).subspan(5), sent + 1'000'000), 9u);
}

TEST(SimServoBus, WriteThenReadBack) {
  Rig rig(2);
  const std::array<std::uint8_t, 1> on{1};
  auto replies =
      rig.transact(rig.encode([&](auto out) { return dxl::encode_write(2, xm::kLed.address, on, out); }));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(decode(replies[0]).id, 2);
  EXPECT_EQ(decode(replies[0]).error, 0);
  replies = rig.transact(rig.encode([](auto out) { return dxl::encode_read(2, xm::kLed.address, 1, out); }));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(decode(replies[0]).params, Bytes{1});
  EXPECT_EQ(rig.servos[0]->register_value(xm::kLed), 0u) << "servo 1 was not addressed";
  // An error travels in the status ERR byte.
  replies = rig.transact(
      rig.encode([&](auto out) { return dxl::encode_write(2, xm::kModelNumber.address, on, out); }));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(dxl::error_number(decode(replies[0]).error), dxl::ErrorNumber::kAccess);
}

TEST(SimServoBus, SyncReadOfEightReturnsEightStatusPacketsInIdOrder) {
  Rig rig(8);
  const auto replies = rig.transact(rig.sync_read_feedback());
  ASSERT_EQ(replies.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    const Decoded s = decode(replies[i]);
    EXPECT_EQ(s.id, i + 1);
    ASSERT_EQ(s.params.size(), 10u);
    EXPECT_EQ(position_in(s.params), rig.servos[i]->register_signed(xm::kPresentPosition));
  }
  EXPECT_EQ(position_in(decode(replies[0]).params), 2048);
  EXPECT_GT(position_in(decode(replies[7]).params), 2048 + 400) << "port 7 is at 0.7 rad";
}

TEST(SimServoBus, FastSyncReadReturnsOneCombinedPacket) {
  Rig rig(8);
  const auto replies = rig.transact(rig.fast_sync_read_feedback());
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].size(), 8u + 8u * (4u + 10u)) << "header + INST, then ERR ID DATA CRC per servo";
  std::array<dxl::FastReadEntry, 8> entries{};
  ASSERT_EQ(dxl::decode_fast_sync_read_reply(replies[0], rig.ids, 10, entries), dxl::Result::kOk);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(entries[i].id, i + 1);
    EXPECT_TRUE(entries[i].segment_crc_ok);
    EXPECT_EQ(position_in(Bytes(entries[i].data.begin(), entries[i].data.end())),
              rig.servos[i]->register_signed(xm::kPresentPosition));
  }
}

TEST(SimServoBus, BulkReadAndBroadcastPing) {
  Rig rig(3);
  const std::array<dxl::BulkReadEntry, 2> request{
      {{3, xm::kPresentTemperature.address, 1}, {1, xm::kModelNumber.address, 2}}};
  auto replies = rig.transact(rig.encode([&](auto out) { return dxl::encode_bulk_read(request, out); }));
  ASSERT_EQ(replies.size(), 2u);
  EXPECT_EQ(decode(replies[0]).id, 3) << "in the order of the request";
  EXPECT_EQ(decode(replies[0]).params, Bytes{32});
  EXPECT_EQ(decode(replies[1]).params, (Bytes{0xFC, 0x03}));
  replies = rig.transact(rig.encode([](auto out) { return dxl::encode_ping(dxl::kBroadcastId, out); }));
  ASSERT_EQ(replies.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(decode(replies[i]).id, i + 1);
  EXPECT_EQ(rig.bus.stats().overlapping_bytes, 0u);
}

// ---------------------------------------------------------------- timing

// The per-tick transaction of the leader loop: Sync Read of 8 servos x 10 bytes (126..135: current, velocity,
// position) and a Sync Write of 8 Goal Currents. Returns its virtual duration.
std::uint64_t tick_duration_ns(std::uint8_t return_delay_2us) {
  Rig rig(8, return_delay_2us);
  const Bytes read = rig.sync_read_feedback();
  const Bytes write = rig.sync_write_goal_currents(10);
  const std::uint64_t start = rig.world.now_ns();
  EXPECT_TRUE(rig.bus.send(read));
  std::array<std::uint8_t, 8 * 21> rx{};
  EXPECT_EQ(rig.bus.receive(rx, start + 50'000'000), rx.size());
  EXPECT_EQ(rig.frame(rx).size(), 8u);
  EXPECT_TRUE(rig.bus.send(write));
  const std::uint64_t duration = rig.world.now_ns() - start;
  // Exactly: request (14 + 8 bytes) + 8 x (Return Delay + 21-byte status) + Sync Write (14 + 8 x 3 bytes).
  EXPECT_EQ(duration, 22u * 2500u + 8u * (return_delay_2us * 2000u + 21u * 2500u) + 38u * 2500u);
  for (const auto& servo : rig.servos) EXPECT_EQ(servo->register_signed(xm::kGoalCurrent), 10);
  return duration;
}

TEST(SimServoBus, TickTimingAt4MbpsWithAndWithoutReturnDelay) {
  const std::uint64_t fast_ns = tick_duration_ns(0);
  const std::uint64_t default_ns = tick_duration_ns(250);
  std::cout << "[ timing ] 8 servos, Sync Read 10 B + Sync Write 2 B at 4 Mbps: Return Delay 0 -> "
            << static_cast<double>(fast_ns) / 1000.0 << " us; Return Delay 250 (500 us) -> "
            << static_cast<double>(default_ns) / 1000.0 << " us\n";
  EXPECT_LT(fast_ns, 1'000'000u);
  EXPECT_GT(default_ns, 4'000'000u);
}

TEST(SimServoBus, BaudRatesMustAgree) {
  Rig rig(1);
  const Bytes ping = rig.encode([](auto out) { return dxl::encode_ping(1, out); });
  const std::array<std::uint8_t, 1> one_mbps{static_cast<std::uint8_t>(xm::BaudRate::k1M)};
  auto replies = rig.transact(
      rig.encode([&](auto out) { return dxl::encode_write(1, xm::kBaudRate.address, one_mbps, out); }));
  ASSERT_EQ(replies.size(), 1u) << "the status still goes out at the old speed";
  EXPECT_TRUE(rig.transact(ping).empty()) << "now the servo runs at 1 Mbps and the bus at 4";
  EXPECT_EQ(rig.bus.fault_counters(0).unheard_baud_mismatch, 1u);
  rig.bus.set_baud_rate(1'000'000);
  const std::uint64_t before = rig.world.now_ns();
  ASSERT_TRUE(rig.bus.send(ping));
  EXPECT_EQ(rig.world.now_ns() - before, 10u * 10'000u) << "10 us per byte at 1 Mbps";
  std::array<std::uint8_t, 14> rx{};
  EXPECT_EQ(rig.bus.receive(rx, rig.world.now_ns() + 2'000'000), rx.size());
}

TEST(SimServoBus, TalkingOverAnAnswerGarblesBoth) {
  Rig rig(2, 250);
  const Bytes ping1 = rig.encode([](auto out) { return dxl::encode_ping(1, out); });
  const Bytes ping2 = rig.encode([](auto out) { return dxl::encode_ping(2, out); });
  ASSERT_TRUE(rig.bus.send(ping1));
  rig.world.advance_by(510'000);  // servo 1 has just started its reply
  ASSERT_TRUE(rig.bus.send(ping2));
  EXPECT_EQ(rig.bus.stats().collisions, 1u);
  EXPECT_GT(rig.bus.stats().bytes_garbled_by_collision, 0u);
  std::array<std::uint8_t, 256> rx{};
  const std::size_t n = rig.bus.receive(rx, rig.world.now_ns() + 5'000'000);
  EXPECT_TRUE(rig.frame(std::span(rx).first(n)).empty()) << "servo 1's reply is damaged, servo 2 heard noise";
  EXPECT_EQ(rig.servos[1]->stats().packets_executed, 0u);
  // Waiting for the answer before talking again is clean.
  EXPECT_EQ(rig.transact(ping2).size(), 1u);
  EXPECT_EQ(rig.bus.stats().collisions, 1u);
}

// ---------------------------------------------------------------- faults

struct FaultRun {
  std::vector<Bytes> packets;
  FaultCounters counters;  // of servo ID 3
  FaultCounters total;     // of all servos
  dxl::RxStats host_receiver;
  std::uint64_t duration_ns = 0;  // request start to the last byte received
};

FaultRun sync_read_with_faults(const FaultConfig& faults_of_id3, bool fast = false,
                               SilentServoPolicy policy = SilentServoPolicy::kStopAtSilentServo) {
  SimServoBusConfig config;
  config.silent_servo = policy;
  Rig rig(8, 0, config);
  rig.bus.set_faults(2, faults_of_id3);
  const Bytes request = fast ? rig.fast_sync_read_feedback() : rig.sync_read_feedback();
  const std::uint64_t start = rig.world.now_ns();
  EXPECT_TRUE(rig.bus.send(request));
  std::array<std::uint8_t, 4096> rx{};
  std::size_t n = 0;
  std::uint64_t last_byte_ns = start;
  // Byte by byte, so the clock stops at the last byte rather than at the deadline.
  while (rig.bus.receive(std::span(rx).subspan(n, 1), start + 10'000'000) == 1) {
    ++n;
    last_byte_ns = rig.world.now_ns();
  }
  FaultRun run;
  run.packets = rig.frame(std::span(rx).first(n));
  run.counters = rig.bus.fault_counters(2);
  run.total = rig.bus.total_fault_counters();
  run.host_receiver = rig.receiver.stats();
  run.duration_ns = last_byte_ns - start;
  return run;
}

std::vector<std::uint8_t> ids_of(const std::vector<Bytes>& packets) {
  std::vector<std::uint8_t> ids;
  for (const Bytes& p : packets) ids.push_back(decode(p).id);
  return ids;
}

void expect_only(const FaultCounters& c, std::uint32_t dropped, std::uint32_t corrupted, std::uint32_t late,
                 std::uint32_t duplicated) {
  EXPECT_EQ(c.dropped, dropped);
  EXPECT_EQ(c.corrupted, corrupted);
  EXPECT_EQ(c.late, late);
  EXPECT_EQ(c.duplicated, duplicated);
}

TEST(SimServoBusFaults, NoneWhenNoneConfigured) {
  const FaultRun run = sync_read_with_faults(FaultConfig{});
  EXPECT_EQ(ids_of(run.packets), (Bytes{1, 2, 3, 4, 5, 6, 7, 8}));
  expect_only(run.total, 0, 0, 0, 0);
  EXPECT_EQ(run.total.answers, 8u);
  EXPECT_EQ(run.total.stalled_in_sequence + run.total.unheard_vanished, 0u);
  EXPECT_EQ(run.host_receiver.crc_errors, 0u);
  EXPECT_EQ(run.duration_ns, 22u * 2500u + 8u * 21u * 2500u);
}

TEST(SimServoBusFaults, DropLosesTheAnswerButNotItsTime) {
  FaultConfig f;
  f.drop_probability = 1.0;
  const FaultRun run = sync_read_with_faults(f);
  EXPECT_EQ(ids_of(run.packets), (Bytes{1, 2, 4, 5, 6, 7, 8}));
  expect_only(run.total, 1, 0, 0, 0);
  EXPECT_EQ(run.duration_ns, 22u * 2500u + 8u * 21u * 2500u) << "servo 4 still waited for servo 3's reply";
}

TEST(SimServoBusFaults, CorruptionFailsTheCrc) {
  FaultConfig f;
  f.corrupt_probability = 1.0;
  const FaultRun run = sync_read_with_faults(f);
  EXPECT_EQ(ids_of(run.packets), (Bytes{1, 2, 4, 5, 6, 7, 8}));
  EXPECT_EQ(run.host_receiver.crc_errors, 1u);
  expect_only(run.total, 0, 1, 0, 0);
}

TEST(SimServoBusFaults, LateAnswerDelaysTheRestOfTheSequence) {
  FaultConfig f;
  f.late_probability = 1.0;
  f.late_extra_ns = 300'000;
  const FaultRun run = sync_read_with_faults(f);
  EXPECT_EQ(ids_of(run.packets), (Bytes{1, 2, 3, 4, 5, 6, 7, 8}));
  expect_only(run.total, 0, 0, 1, 0);
  EXPECT_EQ(run.duration_ns, 22u * 2500u + 8u * 21u * 2500u + 300'000u);
}

TEST(SimServoBusFaults, DuplicateSendsTheAnswerTwice) {
  FaultConfig f;
  f.duplicate_probability = 1.0;
  const FaultRun run = sync_read_with_faults(f);
  EXPECT_EQ(ids_of(run.packets), (Bytes{1, 2, 3, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(run.packets[2], run.packets[3]);
  expect_only(run.total, 0, 0, 0, 1);
}

TEST(SimServoBusFaults, VanishedServoStallsOrIsSkippedBySequencePolicy) {
  FaultConfig f;
  f.vanished = true;
  const FaultRun stop = sync_read_with_faults(f);
  EXPECT_EQ(ids_of(stop.packets), (Bytes{1, 2}));
  EXPECT_EQ(stop.counters.unheard_vanished, 1u);
  EXPECT_EQ(stop.total.stalled_in_sequence, 5u) << "IDs 4..8 waited for ID 3";
  expect_only(stop.total, 0, 0, 0, 0);
  const FaultRun skip = sync_read_with_faults(f, false, SilentServoPolicy::kSkipSilentServo);
  EXPECT_EQ(ids_of(skip.packets), (Bytes{1, 2, 4, 5, 6, 7, 8}));
  EXPECT_EQ(skip.total.stalled_in_sequence, 0u);
  EXPECT_EQ(skip.duration_ns, 22u * 2500u + 7u * 21u * 2500u);
}

TEST(SimServoBusFaults, VanishAfterAnswersThenSilentForGood) {
  Rig rig(1);
  FaultConfig f;
  f.vanish_after_answers = 3;
  rig.bus.set_faults(0, f);
  const Bytes ping = rig.encode([](auto out) { return dxl::encode_ping(1, out); });
  for (int i = 0; i < 3; ++i) EXPECT_EQ(rig.transact(ping).size(), 1u);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(rig.transact(ping).empty());
  EXPECT_EQ(rig.bus.fault_counters(0).answers, 3u);
  EXPECT_EQ(rig.bus.fault_counters(0).unheard_vanished, 3u);
}

TEST(SimServoBusFaults, FastSyncReadFaultsBreakTheCombinedPacket) {
  FaultConfig drop;
  drop.drop_probability = 1.0;
  FaultRun run = sync_read_with_faults(drop, true);
  EXPECT_TRUE(run.packets.empty()) << "a part is missing: the packet is short of its LEN";
  EXPECT_EQ(run.host_receiver.timeouts, 1u);
  expect_only(run.total, 1, 0, 0, 0);
  FaultConfig corrupt;
  corrupt.corrupt_probability = 1.0;
  run = sync_read_with_faults(corrupt, true);
  EXPECT_TRUE(run.packets.empty());
  EXPECT_EQ(run.host_receiver.crc_errors, 1u);
  expect_only(run.total, 0, 1, 0, 0);
  FaultConfig vanished;
  vanished.vanished = true;
  run = sync_read_with_faults(vanished, true);
  EXPECT_TRUE(run.packets.empty());
  EXPECT_EQ(run.total.stalled_in_sequence, 5u);
  run = sync_read_with_faults(FaultConfig{}, true);
  ASSERT_EQ(run.packets.size(), 1u);
  EXPECT_EQ(run.duration_ns, 22u * 2500u + (8u + 8u * 14u) * 2500u);
}

// ArmBus (the loop's reader, common/) against the simulated bus: what it detects is what was injected.
TEST(SimServoBusFaults, ArmBusDetectsExactlyWhatWasInjected) {
  Rig rig(8);
  FaultConfig f;
  f.drop_probability = 0.05;
  f.corrupt_probability = 0.05;
  rig.bus.set_faults(4, f);
  rig.bus.set_faults(6, f);
  dxl::ArmBus<SimServoBus, VirtualClock> arm(rig.bus, rig.world.clock());
  ASSERT_EQ(arm.configure(dxl::ArmBusConfig{rig.ids, dxl::ReadMode::kSyncRead}), dxl::Result::kOk);
  const std::array<std::int16_t, 8> zeros{};
  dxl::ArmFeedback feedback;
  for (std::uint64_t tick = 1; tick <= 400; ++tick) {
    arm.read_feedback(feedback);
    ASSERT_TRUE(arm.write_goal_currents(zeros));
    rig.world.advance_to(tick * 1'000'000);
  }
  const FaultCounters total = rig.bus.total_fault_counters();
  EXPECT_GT(total.dropped, 10u);
  EXPECT_GT(total.corrupted, 10u);
  EXPECT_EQ(arm.statistics().missing_replies, total.dropped + total.corrupted);
  EXPECT_EQ(arm.receiver_statistics().crc_errors, total.corrupted);
  std::cout << "[ faults ] 400 ticks: injected " << total.dropped << " drops + " << total.corrupted
            << " corruptions; ArmBus missed " << arm.statistics().missing_replies << " replies\n";
}

// ---------------------------------------------------------------- determinism

struct Trace {
  std::vector<WireEvent> wire;
  std::vector<std::uint64_t> clock_ns;
  std::vector<Bytes> received;
  bool operator==(const Trace&) const = default;
};

Trace run_scenario(std::uint64_t seed) {
  SimServoBusConfig config;
  config.fault_seed = seed;
  Rig rig(8, 5, config);
  Trace trace;
  rig.bus.set_wire_log(&trace.wire);
  FaultConfig f;
  f.drop_probability = 0.2;
  f.corrupt_probability = 0.2;
  f.late_probability = 0.2;
  f.late_extra_ns = 50'000;
  f.duplicate_probability = 0.2;
  for (std::size_t i = 0; i < 8; i += 2) rig.bus.set_faults(i, f);
  for (const auto& servo : rig.servos) {
    const std::array<std::uint8_t, 1> mode0{0};
    (void)rig.transact(rig.encode(
        [&](auto out) { return dxl::encode_write(servo->id(), xm::kOperatingMode.address, mode0, out); }));
    const std::array<std::uint8_t, 1> on{1};
    (void)rig.transact(rig.encode(
        [&](auto out) { return dxl::encode_write(servo->id(), xm::kTorqueEnable.address, on, out); }));
  }
  for (int tick = 0; tick < 100; ++tick) {
    for (Bytes& p : rig.transact(rig.sync_read_feedback(), 2'000'000)) trace.received.push_back(p);
    trace.clock_ns.push_back(rig.world.now_ns());
    EXPECT_TRUE(rig.bus.send(rig.sync_write_goal_currents(static_cast<std::int16_t>(tick % 50))));
    trace.clock_ns.push_back(rig.world.now_ns());
  }
  return trace;
}

TEST(SimServoBus, IdenticalRunsGiveIdenticalBytesAndClock) {
  const Trace a = run_scenario(7);
  const Trace b = run_scenario(7);
  EXPECT_GT(a.wire.size(), 10'000u);
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(a.wire == run_scenario(8).wire) << "the seed matters";
}

}  // namespace
}  // namespace airec::sim
