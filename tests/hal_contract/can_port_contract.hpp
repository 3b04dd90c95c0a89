// The hal::CanPort contract (hal/include/airec/hal/can_port.hpp), written once and run on every backend
// (Zephyr's tests/drivers/can/api/ runs one suite on each of its CAN drivers the same way).
//
// A backend joins by a rig: the port under test, a peer that puts frames on its bus and takes what it sends,
// the port's clock, and an explicit CanPortTraits saying what the backend can carry and how its receive
// side shows overflow. Where a backend cannot keep a promise as written, its trait says so and the suite
// asserts what the backend does instead (never a skip).
//
// A rig R has:
//   static constexpr CanPortTraits kTraits;
//   Port& port();                               the hal::CanPort under test
//   bool peer_send(const hal::CanFrame&);       a frame on the bus, toward port()
//   bool peer_receive(hal::CanFrame&);          a frame port() sent, if one has arrived (never waits)
//   std::uint64_t now_ns();                     port()'s clock
//   void idle();                                let a little time pass while waiting (sleep or advance)
//   std::size_t overfill();                     make the receive side overflow as kTraits.overflow says;
//                                               returns the frames it put on the bus toward port()
//   std::uint64_t overflow_count();             where that overflow is counted
//   void close();                               close or stop port()
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "airec/hal/can_port.hpp"

namespace airec::hal_contract {

enum class ReceiveOverflow {
  kDropsNewestAndCounts,     // the port's own ring is full: newest frames dropped, counted (in-memory bus)
  kAdapterReportsOverrun,    // the adapter's FIFO overflows; the port counts what the adapter reports (slcan)
  kStreamCorruptionCounted,  // lost bytes cut a record: counted as malformed, the next frame arrives (UART)
  kKernelCountsDrops,        // the socket buffer overflows; the kernel's drop count is counted (SocketCAN)
};

struct CanPortTraits {
  const char* name = "";
  bool fd_frames = true;     // carries CAN FD frames (up to 64 bytes, bit-rate switch)
  bool extended_ids = true;  // carries 29-bit identifiers
  ReceiveOverflow overflow = ReceiveOverflow::kDropsNewestAndCounts;
  // What the stamp is: when the bus delivered the frame (kernel, bus model) or when the port read the bytes
  // that completed it (slcan, UART: no stamp of their own). Either way inside the send/receive window.
  bool stamped_at_delivery = true;
};

inline hal::CanFrame contract_frame(std::uint32_t id, std::uint8_t length, bool extended = false,
                                    bool fd = false, bool brs = false, std::uint8_t seed = 0) {
  hal::CanFrame f;
  f.id = id;
  f.extended = extended;
  f.fd = fd;
  f.bit_rate_switch = brs;
  f.length_bytes = length;
  for (std::uint8_t i = 0; i < length && i < hal::kCanFdMaxBytes; ++i)
    f.data[i] = static_cast<std::uint8_t>(seed * 31 + i * 7 + 1);
  return f;
}

// Frames that exercise what the backend carries: every classic length, the id bounds, and (when it carries
// them) extended ids and every CAN FD length with and without bit-rate switching.
inline std::vector<hal::CanFrame> contract_frames(const CanPortTraits& t) {
  std::vector<hal::CanFrame> frames;
  std::uint8_t seed = 0;
  for (std::uint8_t n = 0; n <= 8; ++n)
    frames.push_back(contract_frame(0x100u + n, n, false, false, false, ++seed));
  frames.push_back(contract_frame(0x000, 8, false, false, false, ++seed));
  frames.push_back(contract_frame(0x7FF, 8, false, false, false, ++seed));
  if (t.extended_ids) {
    frames.push_back(contract_frame(0x1FFF'FFFF, 8, true, false, false, ++seed));
    frames.push_back(contract_frame(0x0000'0800, 3, true, false, false, ++seed));
  }
  if (t.fd_frames) {
    for (const std::uint8_t n : {0, 8, 12, 16, 20, 24, 32, 48, 64}) {
      frames.push_back(contract_frame(0x200u + n, n, false, true, false, ++seed));
      frames.push_back(contract_frame(0x300u + n, n, false, true, true, ++seed));
    }
    if (t.extended_ids) frames.push_back(contract_frame(0x1ABC'DEF0, 64, true, true, true, ++seed));
  }
  return frames;
}

// What no backend may send: an identifier its format cannot carry, a length CAN (FD) cannot carry, bit-rate
// switching on a classic frame.
inline std::vector<hal::CanFrame> invalid_frames() {
  return {contract_frame(0x800, 1),                       // 12 bits in a standard id
          contract_frame(0x2000'0000, 1, true),           // 30 bits in an extended id
          contract_frame(0x123, 9),                       // classic CAN carries at most 8 bytes
          contract_frame(0x123, 13, false, true),         // not a CAN FD length
          contract_frame(0x123, 65, false, true),         // beyond CAN FD's 64
          contract_frame(0x123, 8, false, false, true)};  // BRS on a classic frame
}

inline bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  if (a.id != b.id || a.extended != b.extended || a.fd != b.fd || a.length_bytes != b.length_bytes)
    return false;
  if (a.fd && a.bit_rate_switch != b.bit_rate_switch) return false;
  for (std::uint8_t i = 0; i < a.length_bytes; ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}

inline std::string describe(const hal::CanFrame& f) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "id 0x%X%s%s%s len %u", f.id, f.extended ? " ext" : "", f.fd ? " fd" : "",
                f.bit_rate_switch ? " brs" : "", f.length_bytes);
  return buf;
}

// How long a test waits for frames that should come: generous, because the peer may be a thread of this
// loaded test process or a VM; a frame that comes sooner is taken at once.
inline constexpr auto kArrivalTimeout = std::chrono::seconds(5);

template <typename Rig>
class CanPortContract : public ::testing::Test {
 protected:
  // receive() until a frame comes or the timeout passes.
  bool receive_within(hal::ReceivedCanFrame& out) {
    const auto deadline = std::chrono::steady_clock::now() + kArrivalTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (rig.port().receive(out)) return true;
      rig.idle();
    }
    return false;
  }
  bool peer_receive_within(hal::CanFrame& out) {
    const auto deadline = std::chrono::steady_clock::now() + kArrivalTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (rig.peer_receive(out)) return true;
      rig.idle();
    }
    return false;
  }
  // Lets time pass (a few idles) and says whether anything arrived on either side meanwhile.
  bool anything_arrives_briefly() {
    for (int i = 0; i < 20; ++i) {
      hal::ReceivedCanFrame rx;
      hal::CanFrame f;
      if (rig.port().receive(rx) || rig.peer_receive(f)) return true;
      rig.idle();
    }
    return false;
  }

  Rig rig;
};

TYPED_TEST_SUITE_P(CanPortContract);

TYPED_TEST_P(CanPortContract, FramesFromThePeerArriveCompleteAndInOrder) {
  const auto frames = contract_frames(TypeParam::kTraits);
  for (const hal::CanFrame& f : frames) ASSERT_TRUE(this->rig.peer_send(f)) << describe(f);
  for (const hal::CanFrame& sent : frames) {
    hal::ReceivedCanFrame rx;
    ASSERT_TRUE(this->receive_within(rx)) << "missing " << describe(sent);
    EXPECT_TRUE(same_frame(rx.frame, sent)) << "got " << describe(rx.frame) << ", sent " << describe(sent);
  }
}

TYPED_TEST_P(CanPortContract, FramesSentArriveCompleteAndInOrder) {
  const auto frames = contract_frames(TypeParam::kTraits);
  for (const hal::CanFrame& f : frames) {
    ASSERT_TRUE(this->rig.port().send(f)) << describe(f);
    this->rig.idle();  // a real transmit queue is a few frames deep: give the peer time to take them
  }
  for (const hal::CanFrame& sent : frames) {
    hal::CanFrame got;
    ASSERT_TRUE(this->peer_receive_within(got)) << "missing " << describe(sent);
    EXPECT_TRUE(same_frame(got, sent)) << "got " << describe(got) << ", sent " << describe(sent);
  }
}

TYPED_TEST_P(CanPortContract, StampsAreNonDecreasingAndInsideTheSendToReceiveWindow) {
  std::uint64_t previous_ns = 0;
  for (int i = 0; i < 20; ++i) {
    const std::uint64_t before_send_ns = this->rig.now_ns();
    ASSERT_TRUE(
        this->rig.peer_send(contract_frame(0x123, 8, false, false, false, static_cast<std::uint8_t>(i))));
    hal::ReceivedCanFrame rx;
    ASSERT_TRUE(this->receive_within(rx));
    const std::uint64_t after_receive_ns = this->rig.now_ns();
    EXPECT_GE(rx.rx_time_ns, before_send_ns) << i;
    EXPECT_LE(rx.rx_time_ns, after_receive_ns) << i;
    EXPECT_GE(rx.rx_time_ns, previous_ns) << i;
    previous_ns = rx.rx_time_ns;
  }
}

TYPED_TEST_P(CanPortContract, InvalidFramesAreRefusedAndNothingGoesOnTheBus) {
  for (const hal::CanFrame& f : invalid_frames()) EXPECT_FALSE(this->rig.port().send(f)) << describe(f);
  EXPECT_FALSE(this->anything_arrives_briefly());
  // The port still works after the refusals.
  const hal::CanFrame good = contract_frame(0x321, 2);
  ASSERT_TRUE(this->rig.port().send(good));
  hal::CanFrame got;
  ASSERT_TRUE(this->peer_receive_within(got));
  EXPECT_TRUE(same_frame(got, good));
}

TYPED_TEST_P(CanPortContract, ReceiveWithNothingWaitingReturnsFalseWithoutBlocking) {
  hal::ReceivedCanFrame rx;
  for (int i = 0; i < 100; ++i) {
    const auto start = std::chrono::steady_clock::now();
    EXPECT_FALSE(this->rig.port().receive(rx));
    // Blocking would mean waiting for a frame that never comes; 200 ms only tolerates a loaded machine
    // descheduling this thread once.
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(200));
  }
}

TYPED_TEST_P(CanPortContract, AFullReceiveSideLosesFramesVisiblyAndKeepsWorking) {
  const std::uint64_t counted_before = this->rig.overflow_count();
  const std::size_t sent = this->rig.overfill();
  // Take what the receive side kept (whole, in order), until it is quiet.
  std::size_t kept = 0;
  std::uint32_t last_id = 0;
  hal::ReceivedCanFrame rx;
  for (int quiet = 0; quiet < 20;) {
    if (this->rig.port().receive(rx)) {
      if (kept > 0) {
        EXPECT_GT(rx.frame.id, last_id) << "frames kept in order";
      }
      last_id = rx.frame.id;
      ++kept;
      quiet = 0;
    } else {
      this->rig.idle();
      ++quiet;
    }
  }
  // And the port receives again. A loss is counted by then at the latest: SocketCAN reports the socket's
  // drop count with the next frame it delivers (SO_RXQ_OVFL), so the count is read after that frame.
  const hal::CanFrame after = contract_frame(0x456, 4);
  ASSERT_TRUE(this->rig.peer_send(after));
  ASSERT_TRUE(this->receive_within(rx));
  EXPECT_TRUE(same_frame(rx.frame, after));
  const std::uint64_t counted = this->rig.overflow_count() - counted_before;
  EXPECT_GT(counted, 0u) << "the loss is counted";
  switch (TypeParam::kTraits.overflow) {
    case ReceiveOverflow::kDropsNewestAndCounts:
    case ReceiveOverflow::kKernelCountsDrops:
      // Every frame is either received or counted as lost: none vanishes unseen.
      EXPECT_EQ(kept + counted, sent);
      break;
    case ReceiveOverflow::kAdapterReportsOverrun:
    case ReceiveOverflow::kStreamCorruptionCounted:
      // What was lost never reached the port: nothing of it is delivered.
      EXPECT_EQ(kept, 0u);
      break;
  }
}

TYPED_TEST_P(CanPortContract, AClosedPortRefusesToSendAndReceivesNothing) {
  ASSERT_TRUE(this->rig.peer_send(contract_frame(0x111, 1)));
  this->rig.close();
  EXPECT_FALSE(this->rig.port().send(contract_frame(0x222, 1)));
  hal::ReceivedCanFrame rx;
  for (int i = 0; i < 20; ++i) {
    EXPECT_FALSE(this->rig.port().receive(rx));
    this->rig.idle();
  }
}

REGISTER_TYPED_TEST_SUITE_P(CanPortContract, FramesFromThePeerArriveCompleteAndInOrder,
                            FramesSentArriveCompleteAndInOrder,
                            StampsAreNonDecreasingAndInsideTheSendToReceiveWindow,
                            InvalidFramesAreRefusedAndNothingGoesOnTheBus,
                            ReceiveWithNothingWaitingReturnsFalseWithoutBlocking,
                            AFullReceiveSideLosesFramesVisiblyAndKeepsWorking,
                            AClosedPortRefusesToSendAndReceivesNothing);

}  // namespace airec::hal_contract
