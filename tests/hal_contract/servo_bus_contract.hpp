// The ServoBus contract: what every hal::ServoBus backend promises, written once as a GoogleTest typed suite
// and run on each backend (Zephyr's tests/drivers/<class>/api/ way). A backend joins with one file: a
// "backend" type satisfying ServoBusBackend below (how to make the bus, read its clock, and a peer that
// answers like Dynamixel servos) and
//     INSTANTIATE_TYPED_TEST_SUITE_P(ServoBusOnMyBackend, ServoBusContract, MyBackend);
// (ctest names its tests ServoBusOn<backend>.<promise><backend type>: ctest -R ServoBusOn runs them all).
//
// The promises (hal/include/airec/hal/servo_bus.hpp; the table in docs/dynamixel.md, "The ServoBus
// contract"):
//   1. send(tx) puts exactly tx on the line; what receive() then returns is exactly the peer's bytes, in the
//      order they came, nothing added.
//   2. receive(rx, deadline) writes at most rx.size() bytes and returns as soon as rx is full; it returns
//      fewer only because the deadline passed.
//   3. A deadline already passed does not block: receive returns at once with what has already arrived (even
//      bytes that arrived after that deadline: they waited in the UART).
//   4. A silent peer costs the deadline and no more.
//   5. Bytes arriving after a deadline are not lost: the next receive gets them. Whether they survive the
//      next send() is the backend's (kSendDropsStaleInput): the boards' UARTs drop them before sending, the
//      host's serial port and the simulated bus keep them (their callers flush_input() where they must).
//   6. Our own transmission is not returned as a reply; a backend that passes its line's echo on
//      (kPassesLineEcho) returns it unchanged before the reply, and dxl::Receiver + decode_status drop it.
//   7. send() returns once the last byte has left (the line turns around): no earlier than the bytes' wire
//      time at baud_rate(), 8N1, and at most one byte time later.
//   8. baud_rate() is the rate the bus was configured with, and the one it talks at.
//   9. A closed or failed bus's send() returns false, and nothing comes back.
// Time: with a virtual clock (kVirtualTime) every duration is asserted exactly; with a real one, a lower
// bound and an upper bound of kRealTimeSlack_ns (justified in the backend).
// Where a backend cannot keep a promise, its trait says so and the test asserts what the backend does
// instead (never a skip).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "airec/dxl/packet.hpp"
#include "airec/dxl/protocol.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/hal/servo_bus.hpp"

namespace airec::hal_contract {

// The peer every backend puts on its bus: three XM430-W350 (model 1020), firmware 48, IDs 1, 2, 3, answering
// Ping, and broadcast Ping in ID order. kAbsentId is on no bus.
inline constexpr std::array<std::uint8_t, 3> kPeerIds{1, 2, 3};
inline constexpr std::uint16_t kPeerModelNumber = 1020;
inline constexpr std::uint8_t kPeerFirmware = 48;
inline constexpr std::uint8_t kAbsentId = 99;

template <typename B>
concept ServoBusBackend = requires(B& b, const B& cb, std::size_t n, std::size_t failure) {
  requires hal::ServoBus<typename B::Bus>;
  // Made with a baud rate, its peer listening at that rate: B(baud_bps).
  requires std::constructible_from<B, std::uint32_t>;
  { b.bus() } -> std::same_as<typename B::Bus&>;
  { b.ready() } -> std::same_as<bool>;  // the bus is open and the peer in place
  { cb.why_not() } -> std::convertible_to<std::string>;
  { b.now_ns() } -> std::same_as<std::uint64_t>;  // the clock the deadlines are in
  // The peer's next answers come only after a wait of kShortWait_ns from the request's end (held back)...
  b.hold_replies();
  // ... and from now on answers are no longer held (an answer held so far comes).
  b.release_replies();
  // Waits (advancing virtual time, or polling the port) until n bytes wait to be received; false if they
  // do not come within a generous bound.
  { b.wait_until_arrived(n) } -> std::same_as<bool>;
  // Breaks the bus in one of kFailures ways (closed, unplugged, ...).
  b.fail(failure);
  { B::kFailures.size() } -> std::convertible_to<std::size_t>;
  { B::kVirtualTime } -> std::convertible_to<bool>;
  { B::kRealTimeSlack_ns } -> std::convertible_to<std::uint64_t>;
  { B::kShortWait_ns } -> std::convertible_to<std::uint64_t>;
  { B::kSendDropsStaleInput } -> std::convertible_to<bool>;
  { B::kWireTimeObservable } -> std::convertible_to<bool>;
  // true: the bus passes on an echo its line gives (the caller's receiver must drop it); the backend then
  // has set_peer_echo(bool) to make its line echo.
  { B::kPassesLineEcho } -> std::convertible_to<bool>;
};

using Bytes = std::vector<std::uint8_t>;

inline Bytes ping_request(std::uint8_t id) {
  std::array<std::uint8_t, dxl::kMaxPacketBytes> out{};
  const dxl::EncodeResult r = dxl::encode_ping(id, out);
  EXPECT_TRUE(r.ok());
  return Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(r.size_bytes));
}

// What servo `id` of the peer answers to a Ping, encoded here, independently of the peer.
inline Bytes ping_reply(std::uint8_t id) {
  const std::array<std::uint8_t, 3> params{static_cast<std::uint8_t>(kPeerModelNumber & 0xFF),
                                           static_cast<std::uint8_t>(kPeerModelNumber >> 8), kPeerFirmware};
  std::array<std::uint8_t, dxl::kMaxPacketBytes> out{};
  const dxl::EncodeResult r = dxl::encode_status(id, 0, params, out);
  EXPECT_TRUE(r.ok());
  return Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(r.size_bytes));
}

inline Bytes broadcast_ping_replies() {
  Bytes all;
  for (const std::uint8_t id : kPeerIds) {
    const Bytes one = ping_reply(id);
    all.insert(all.end(), one.begin(), one.end());
  }
  return all;
}

// 8N1: 10 bit times a byte, rounded up to whole ns.
inline std::uint64_t wire_time_ns(std::size_t bytes, std::uint32_t baud_bps) {
  return (static_cast<std::uint64_t>(bytes) * 10u * 1'000'000'000u + baud_bps - 1u) / baud_bps;
}

// A deadline far enough that only a broken bus reaches it.
inline constexpr std::uint64_t kFarWait_ns = 10'000'000'000;
// How long a silent peer is waited for (the deadline promise 4).
inline constexpr std::uint64_t kSilentWait_ns = 20'000'000;

template <typename Backend>
class ServoBusContract : public ::testing::Test {
 protected:
  static constexpr std::uint32_t kDefaultBaud_bps = 4'000'000;

  void SetUp() override { ASSERT_TRUE(backend_.ready()) << backend_.why_not(); }

  typename Backend::Bus& bus() { return backend_.bus(); }
  std::uint64_t now_ns() { return backend_.now_ns(); }

  // Everything received into a buffer of `capacity` by `deadline_ns`.
  Bytes receive(std::size_t capacity, std::uint64_t deadline_ns) {
    Bytes rx(capacity);
    rx.resize(bus().receive(rx, deadline_ns));
    return rx;
  }

  // An elapsed time against a wait that must have passed: exact on virtual time, else at least it and at
  // most kRealTimeSlack_ns more.
  static void expect_waited(std::uint64_t elapsed_ns, std::uint64_t wait_ns) {
    if constexpr (Backend::kVirtualTime) {
      EXPECT_EQ(elapsed_ns, wait_ns);
    } else {
      EXPECT_GE(elapsed_ns, wait_ns);
      EXPECT_LT(elapsed_ns, wait_ns + Backend::kRealTimeSlack_ns);
    }
  }
  // A call that must not wait.
  static void expect_no_wait(std::uint64_t elapsed_ns) {
    if constexpr (Backend::kVirtualTime) {
      EXPECT_EQ(elapsed_ns, 0u);
    } else {
      EXPECT_LT(elapsed_ns, Backend::kRealTimeSlack_ns);
    }
  }

  Backend backend_{kDefaultBaud_bps};
};

TYPED_TEST_SUITE_P(ServoBusContract);

// Promise 1.
TYPED_TEST_P(ServoBusContract, ReplyIsExactlyThePeersBytesInOrder) {
  ASSERT_TRUE(this->bus().send(ping_request(dxl::kBroadcastId)));
  const Bytes expected = broadcast_ping_replies();
  EXPECT_EQ(this->receive(expected.size(), this->now_ns() + kFarWait_ns), expected);
  ASSERT_TRUE(this->bus().send(ping_request(2)));
  EXPECT_EQ(this->receive(ping_reply(2).size(), this->now_ns() + kFarWait_ns), ping_reply(2));
  // Nothing more: no echo, no padding.
  EXPECT_EQ(this->receive(16, this->now_ns() + TypeParam::kShortWait_ns), Bytes{});
}

// Promise 2: at most rx.size(), returned as soon as it is full.
TYPED_TEST_P(ServoBusContract, ReceiveFillsAtMostTheBufferAndReturnsWhenFull) {
  ASSERT_TRUE(this->bus().send(ping_request(dxl::kBroadcastId)));
  const Bytes expected = broadcast_ping_replies();
  constexpr std::size_t kFirst = 5;
  constexpr std::uint8_t kGuard = 0xA5;
  std::array<std::uint8_t, 64> buffer{};
  buffer.fill(kGuard);
  const std::uint64_t deadline_ns = this->now_ns() + kFarWait_ns;
  ASSERT_EQ(this->bus().receive(std::span(buffer).first(kFirst), deadline_ns), kFirst);
  EXPECT_LT(this->now_ns(), deadline_ns) << "a full buffer does not wait for the deadline";
  EXPECT_TRUE(std::all_of(buffer.begin() + kFirst, buffer.end(), [](std::uint8_t b) { return b == kGuard; }))
      << "nothing written beyond rx.size()";
  const std::size_t rest = expected.size() - kFirst;
  ASSERT_EQ(this->bus().receive(std::span(buffer).subspan(kFirst, rest), deadline_ns), rest);
  EXPECT_LT(this->now_ns(), deadline_ns);
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), buffer.begin()));
  EXPECT_EQ(buffer[expected.size()], kGuard);
}

// Promise 2: fewer than asked only at the deadline.
TYPED_TEST_P(ServoBusContract, ReceiveReturnsShortOnlyAtTheDeadline) {
  ASSERT_TRUE(this->bus().send(ping_request(1)));
  ASSERT_TRUE(this->backend_.wait_until_arrived(ping_reply(1).size()));
  const std::uint64_t t0 = this->now_ns();
  EXPECT_EQ(this->receive(64, t0 + TypeParam::kShortWait_ns), ping_reply(1));
  this->expect_waited(this->now_ns() - t0, TypeParam::kShortWait_ns);
}

// Promise 3.
TYPED_TEST_P(ServoBusContract, PastDeadlineReturnsWhatHasArrivedAtOnce) {
  const std::uint64_t sent_ns = this->now_ns();
  ASSERT_TRUE(this->bus().send(ping_request(1)));
  ASSERT_TRUE(this->backend_.wait_until_arrived(ping_reply(1).size()));
  const std::uint64_t t0 = this->now_ns();
  // The deadline is before the reply arrived, and has passed: the reply is there all the same.
  EXPECT_EQ(this->receive(64, sent_ns), ping_reply(1));
  this->expect_no_wait(this->now_ns() - t0);
}

// Promise 3, with nothing there.
TYPED_TEST_P(ServoBusContract, PastDeadlineOnAQuietLineReturnsNothingAtOnce) {
  const std::uint64_t t0 = this->now_ns();
  EXPECT_EQ(this->receive(64, t0 == 0 ? 0 : t0 - 1), Bytes{});
  EXPECT_EQ(this->receive(64, 0), Bytes{});
  this->expect_no_wait(this->now_ns() - t0);
}

// Promise 4 (and the deadline of a receive before any request: nobody talks).
TYPED_TEST_P(ServoBusContract, SilentPeerCostsTheDeadlineAndNoMore) {
  std::uint64_t t0 = this->now_ns();
  EXPECT_EQ(this->receive(8, t0 + kSilentWait_ns), Bytes{}) << "nobody talks";
  this->expect_waited(this->now_ns() - t0, kSilentWait_ns);

  ASSERT_TRUE(this->bus().send(ping_request(kAbsentId)));
  t0 = this->now_ns();
  EXPECT_EQ(this->receive(ping_reply(1).size(), t0 + kSilentWait_ns), Bytes{}) << "no servo has that ID";
  this->expect_waited(this->now_ns() - t0, kSilentWait_ns);
}

// Promise 5: a late answer is the next receive's.
TYPED_TEST_P(ServoBusContract, BytesAfterTheDeadlineWaitForTheNextReceive) {
  this->backend_.hold_replies();
  ASSERT_TRUE(this->bus().send(ping_request(1)));
  const std::uint64_t t0 = this->now_ns();
  EXPECT_EQ(this->receive(ping_reply(1).size(), t0 + TypeParam::kShortWait_ns), Bytes{}) << "held back";
  this->expect_waited(this->now_ns() - t0, TypeParam::kShortWait_ns);
  this->backend_.release_replies();
  EXPECT_EQ(this->receive(ping_reply(1).size(), this->now_ns() + kFarWait_ns), ping_reply(1));
}

// Promise 5: and across the next send, as the backend says.
TYPED_TEST_P(ServoBusContract, LateBytesAndTheNextSendAsTheBackendSays) {
  this->backend_.hold_replies();
  ASSERT_TRUE(this->bus().send(ping_request(1)));
  EXPECT_EQ(this->receive(ping_reply(1).size(), this->now_ns() + TypeParam::kShortWait_ns), Bytes{});
  this->backend_.release_replies();
  ASSERT_TRUE(this->backend_.wait_until_arrived(ping_reply(1).size())) << "the late answer came";
  ASSERT_TRUE(this->bus().send(ping_request(2)));
  Bytes expected = ping_reply(2);
  if constexpr (!TypeParam::kSendDropsStaleInput) {
    // Kept: the stale answer first, then the new one (the caller flushes if it wants them gone).
    const Bytes stale = ping_reply(1);
    expected.insert(expected.begin(), stale.begin(), stale.end());
  }
  EXPECT_EQ(this->receive(expected.size(), this->now_ns() + kFarWait_ns), expected);
  EXPECT_EQ(this->receive(16, this->now_ns() + TypeParam::kShortWait_ns), Bytes{});
}

// Promise 6: what a send puts on a half-duplex line does not come back as a reply, or, where the
// backend passes its line's echo on (an adapter that hears itself), it comes back unchanged before the
// reply and the receiver drops it as an instruction packet (docs/dynamixel.md, "The receiver").
TYPED_TEST_P(ServoBusContract, OwnTransmissionIsNotTakenForAReply) {
  const Bytes request = ping_request(3);
  Bytes expected = ping_reply(3);
  if constexpr (TypeParam::kPassesLineEcho) {
    this->backend_.set_peer_echo(true);
    expected.insert(expected.begin(), request.begin(), request.end());
  }
  ASSERT_TRUE(this->bus().send(request));
  const Bytes got = this->receive(expected.size(), this->now_ns() + kFarWait_ns);
  EXPECT_EQ(got, expected);
  dxl::Receiver receiver;
  std::vector<dxl::Result> decoded;
  std::vector<std::uint8_t> ids;
  receiver.feed(got, [&](dxl::RxEvent e, const dxl::Receiver& r) {
    if (e != dxl::RxEvent::kPacketReady) return;
    std::array<std::uint8_t, dxl::kMaxPacketBytes> params{};
    dxl::StatusPacket status;
    decoded.push_back(dxl::decode_status(r.packet(), params, status));
    ids.push_back(status.id);
  });
  std::vector<dxl::Result> expected_results{dxl::Result::kOk};
  if constexpr (TypeParam::kPassesLineEcho)
    expected_results.insert(expected_results.begin(), dxl::Result::kNotStatus);
  EXPECT_EQ(decoded, expected_results);
  ASSERT_FALSE(ids.empty());
  EXPECT_EQ(ids.back(), 3);
}

// Promise 7.
TYPED_TEST_P(ServoBusContract, SendReturnsOnceTheLastByteHasLeft) {
  if constexpr (!TypeParam::kWireTimeObservable) {
    // No wire to time (the trait says why). What is left of the promise still holds and is asserted: when
    // send() returns, every byte has been handed to the line, so the peer hears the whole request and
    // answers without anything more being sent.
    SCOPED_TRACE(TypeParam::kNoWireTimeReason);
    ASSERT_TRUE(this->bus().send(ping_request(1)));
    Bytes rx(ping_reply(1).size());
    rx.resize(this->bus().receive(rx, this->now_ns() + kFarWait_ns));
    EXPECT_EQ(rx, ping_reply(1));
  } else {
    const Bytes request = ping_request(kAbsentId);
    const std::uint32_t baud = this->bus().baud_rate();
    const std::uint64_t t0 = this->now_ns();
    ASSERT_TRUE(this->bus().send(request));
    const std::uint64_t took_ns = this->now_ns() - t0;
    EXPECT_GE(took_ns, wire_time_ns(request.size(), baud));
    // At most one byte time more (a UART without a "transmitter empty" flag waits out its last byte).
    EXPECT_LE(took_ns, wire_time_ns(request.size() + 1, baud));
  }
}

// Promise 8: the rate reported is the one configured, and the peer at that rate answers.
TYPED_TEST_P(ServoBusContract, BaudRateIsTheConfiguredRate) {
  EXPECT_EQ(this->bus().baud_rate(), this->kDefaultBaud_bps);
  for (const std::uint32_t baud : {57'600u, 1'000'000u}) {
    TypeParam other(baud);
    ASSERT_TRUE(other.ready()) << other.why_not();
    EXPECT_EQ(static_cast<std::uint32_t>(other.bus().baud_rate()), baud);
    ASSERT_TRUE(other.bus().send(ping_request(1)));
    Bytes rx(ping_reply(1).size());
    rx.resize(other.bus().receive(rx, other.now_ns() + kFarWait_ns));
    EXPECT_EQ(rx, ping_reply(1)) << "at " << baud << " bps";
  }
}

// Promise 9.
TYPED_TEST_P(ServoBusContract, FailedBusRefusesToSend) {
  for (std::size_t failure = 0; failure < TypeParam::kFailures.size(); ++failure) {
    SCOPED_TRACE(TypeParam::kFailures[failure]);
    TypeParam broken(this->kDefaultBaud_bps);
    ASSERT_TRUE(broken.ready()) << broken.why_not();
    broken.fail(failure);
    EXPECT_FALSE(broken.bus().send(ping_request(1)));
    std::array<std::uint8_t, 16> rx{};
    EXPECT_EQ(broken.bus().receive(rx, broken.now_ns() + TypeParam::kShortWait_ns), 0u) << "nothing back";
  }
}

REGISTER_TYPED_TEST_SUITE_P(ServoBusContract, ReplyIsExactlyThePeersBytesInOrder,
                            ReceiveFillsAtMostTheBufferAndReturnsWhenFull,
                            ReceiveReturnsShortOnlyAtTheDeadline, PastDeadlineReturnsWhatHasArrivedAtOnce,
                            PastDeadlineOnAQuietLineReturnsNothingAtOnce, SilentPeerCostsTheDeadlineAndNoMore,
                            BytesAfterTheDeadlineWaitForTheNextReceive,
                            LateBytesAndTheNextSendAsTheBackendSays, OwnTransmissionIsNotTakenForAReply,
                            SendReturnsOnceTheLastByteHasLeft, BaudRateIsTheConfiguredRate,
                            FailedBusRefusesToSend);

}  // namespace airec::hal_contract
