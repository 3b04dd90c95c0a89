// The CanPort contract (can_port_contract.hpp) on the host's backends: sim_hal's in-memory bus without and
// with wire time, slcan against a fake adapter on a pseudo-terminal, and the UART carrier on a
// pseudo-terminal. SocketCAN runs the same suite inside the test VM (can_port_contract_socketcan_test.cpp,
// label vm). Below the suite, what only the in-memory bus promises: its wire time.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <atomic>
#include <deque>
#include <mutex>
#include <thread>

#include "airec/link/uart_carrier.hpp"
#include "airec/sim/can_bus.hpp"
#include "bridge/any_can_port.hpp"
#include "bridge/slcan_channel.hpp"
#include "bridge/slcan_codec.hpp"
#include "bridge/uart_carrier_port.hpp"
#include "can_port_contract.hpp"

namespace airec::hal_contract {
namespace {

using host::bridge::AnyCanPort;

// ---- sim_hal's in-memory bus ----------------------------------------------------------------------------

// The port under test holds kRingFrames; overfill sends kOverfillExtra more than that without receiving.
constexpr std::size_t kRingFrames = 64;  // more than contract_frames(): that test sends them all first
constexpr std::size_t kOverfillExtra = 5;

class MemoryBusRigBase {
 public:
  explicit MemoryBusRigBase(sim::CanBus::Clock clock, sim::CanWireTiming wire)
      : bus_(std::move(clock), wire),
        port_(bus_.add_port(kRingFrames, "under-test")),
        peer_(bus_.add_port(4096, "peer")) {}
  sim::CanBusPort& port() { return port_; }
  bool peer_send(const hal::CanFrame& f) { return peer_.send(f); }
  bool peer_receive(hal::CanFrame& f) {
    hal::ReceivedCanFrame rx;
    if (!peer_.receive(rx)) return false;
    f = rx.frame;
    return true;
  }
  std::uint64_t now_ns() { return bus_.now_ns(); }
  std::size_t overfill() {
    std::size_t sent = 0;
    for (std::size_t i = 0; i < kRingFrames + kOverfillExtra; ++i)
      sent += peer_.send(contract_frame(0x10u + static_cast<std::uint32_t>(i), 1)) ? 1 : 0;
    return sent;
  }
  std::uint64_t overflow_count() { return port_.counters().rx_dropped; }
  void close() { port_.close(); }

 protected:
  sim::CanBus bus_;
  sim::CanBusPort& port_;
  sim::CanBusPort& peer_;
};

class MemoryBusRig : public MemoryBusRigBase {
 public:
  static constexpr CanPortTraits kTraits{"sim::CanBus", true, true, ReceiveOverflow::kDropsNewestAndCounts,
                                         true};
  MemoryBusRig() : MemoryBusRigBase({}, {}) {}
  void idle() { std::this_thread::yield(); }
};

// Wire time at the host link's rates (1 Mbit/s nominal, 5 Mbit/s data, as FDCAN1 runs), on a virtual clock
// that only idle() moves: a frame is received only once the clock has passed its end on the wire.
class WireTimeBusRig : public MemoryBusRigBase {
 public:
  static constexpr CanPortTraits kTraits{"sim::CanBus with wire time", true, true,
                                         ReceiveOverflow::kDropsNewestAndCounts, true};
  WireTimeBusRig()
      : MemoryBusRigBase([this] { return virtual_now_ns_.load(); },
                         sim::CanWireTiming{1'000'000, 5'000'000}) {}
  void idle() { virtual_now_ns_ += 20'000; }  // 20 us: a few frames' time

 private:
  std::atomic<std::uint64_t> virtual_now_ns_{1'000'000};
};

// ---- slcan on a pseudo-terminal -------------------------------------------------------------------------

// An slcan adapter faked on the pty's master: a thread ACKs every command of the start sequence and decodes
// the frame lines the channel writes; the test writes frame lines for the channel as the adapter would.
class SlcanPtyRig {
 public:
  static constexpr CanPortTraits kTraits{"slcan (pty)", true, true, ReceiveOverflow::kAdapterReportsOverrun,
                                         false};
  SlcanPtyRig() {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0) ADD_FAILURE() << "openpty";
    thread_ = std::thread([this] { serve(); });
    host::bridge::SlcanOptions o;
    o.fd = true;  // the CANable 2.0 dialect (d/b lines)
    o.data_bitrate_kbit = 5000;
    o.bitrate_kbit = 1000;
    o.reply_timeout_ms = 5000;  // the fake is a thread of this loaded process (slcan_channel_test.cpp)
    channel_.open(name, o);
  }
  ~SlcanPtyRig() {
    channel_.close();
    stop_ = true;
    thread_.join();
    ::close(master_);
    ::close(slave_);
  }
  host::bridge::SlcanChannel& port() { return channel_; }
  bool peer_send(const hal::CanFrame& f) {
    std::array<char, host::bridge::kSlcanMaxLineBytes> line{};
    const std::size_t n = host::bridge::encode_slcan_frame(f, line);
    return n > 0 && ::write(master_, line.data(), n) == static_cast<ssize_t>(n);
  }
  bool peer_receive(hal::CanFrame& f) {
    const std::lock_guard lock(mutex_);
    if (heard_.empty()) return false;
    f = heard_.front();
    heard_.pop_front();
    return true;
  }
  std::uint64_t now_ns() { return host::bridge::monotonic_now_ns(); }
  void idle() { std::this_thread::sleep_for(std::chrono::microseconds(500)); }
  // The adapter's receive FIFO overflowed: it says so in its status flags (data overrun), as a Lawicel
  // adapter answers F; the frames it lost are gone, none is delivered.
  std::size_t overfill() {
    const char status[] = "F08\r";
    EXPECT_EQ(::write(master_, status, 4), 4);
    return 0;
  }
  std::uint64_t overflow_count() { return channel_.counters().rx_dropped; }
  void close() { channel_.close(); }

 private:
  void serve() {
    host::bridge::SlcanDecoder decoder;
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      char buf[512];
      const ssize_t n = ::read(master_, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) {
        host::bridge::SlcanEvent e;
        if (buf[i] == '\r' && line_length_ == 0) {  // an empty command: answered as a Lawicel does
          ack();
          continue;
        }
        ++line_length_;
        const char first = line_length_ == 1 ? buf[i] : first_;
        if (line_length_ == 1) first_ = buf[i];
        if (buf[i] != '\r') {
          decoder.push(static_cast<std::uint8_t>(buf[i]), e);
          continue;
        }
        line_length_ = 0;
        if (decoder.push('\r', e) && e.kind == host::bridge::SlcanEventKind::kFrame) {
          const std::lock_guard lock(mutex_);
          heard_.push_back(e.frame);
        } else if (first != 't' && first != 'T' && first != 'd' && first != 'D' && first != 'b' &&
                   first != 'B') {
          ack();  // C, S, Y, O: a command of the start sequence
        }
      }
    }
  }
  void ack() {
    if (::write(master_, "\r", 1) != 1) ADD_FAILURE() << "ack";
  }

  int master_ = -1, slave_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::mutex mutex_;
  std::deque<hal::CanFrame> heard_;
  std::size_t line_length_ = 0;
  char first_ = 0;
  host::bridge::SlcanChannel channel_;
};

// ---- the UART carrier on a pseudo-terminal --------------------------------------------------------------

// The port on the pty's slave (as on a serial host link or QEMU's chardev pty); the test plays the board on
// the master, with the carrier's own encoder and decoder.
class UartCarrierPtyRig {
 public:
  static constexpr CanPortTraits kTraits{"UART carrier (pty)", true, true,
                                         ReceiveOverflow::kStreamCorruptionCounted, false};
  UartCarrierPtyRig() {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0) ADD_FAILURE() << "openpty";
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
    port_ = host::bridge::UartCarrierPort::open_tty(name, 115200, "uart-under-test");
  }
  ~UartCarrierPtyRig() {
    port_.reset();
    ::close(master_);
    ::close(slave_);
  }
  host::bridge::UartCarrierPort& port() { return *port_; }
  bool peer_send(const hal::CanFrame& f) {
    std::array<std::uint8_t, link::kCarrierFrameMaxBytes> bytes{};
    const std::size_t n = link::encode_carrier_frame(f, bytes);
    return n > 0 && ::write(master_, bytes.data(), n) == static_cast<ssize_t>(n);
  }
  bool peer_receive(hal::CanFrame& f) {
    for (;;) {
      while (position_ < length_)
        if (decoder_.push_byte(buffer_[position_++]) == link::CarrierEvent::kFrame) {
          f = decoder_.frame();
          return true;
        }
      const ssize_t n = ::read(master_, buffer_.data(), buffer_.size());
      if (n <= 0) return false;
      length_ = static_cast<std::size_t>(n);
      position_ = 0;
    }
  }
  std::uint64_t now_ns() { return host::bridge::monotonic_now_ns(); }
  void idle() { std::this_thread::sleep_for(std::chrono::microseconds(500)); }
  // Bytes lost on the line (a receive buffer that overflowed): one record with a byte missing from its
  // middle. Its CRC (or COBS) fails: counted as malformed, and the decoder resynchronises at its delimiter.
  std::size_t overfill() {
    std::array<std::uint8_t, link::kCarrierFrameMaxBytes> bytes{};
    const std::size_t n = link::encode_carrier_frame(contract_frame(0x77, 8), bytes);
    EXPECT_GT(n, 8u);
    std::array<std::uint8_t, link::kCarrierFrameMaxBytes> cut{};
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (i != 6) cut[m++] = bytes[i];
    EXPECT_EQ(::write(master_, cut.data(), m), static_cast<ssize_t>(m));
    return 0;
  }
  std::uint64_t overflow_count() { return port_->counters().malformed; }
  void close() { port_->close(); }

 private:
  int master_ = -1, slave_ = -1;
  std::unique_ptr<host::bridge::UartCarrierPort> port_;
  link::CarrierReceiver decoder_{};
  std::array<std::uint8_t, 1024> buffer_{};
  std::size_t length_ = 0, position_ = 0;
};

using HostBackends = ::testing::Types<MemoryBusRig, WireTimeBusRig, SlcanPtyRig, UartCarrierPtyRig>;
class BackendNames {
 public:
  template <typename Rig>
  static std::string GetName(int) {
    std::string name = Rig::kTraits.name;
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return name;
  }
};
INSTANTIATE_TYPED_TEST_SUITE_P(Host, CanPortContract, HostBackends, BackendNames);

// ---- the in-memory bus's wire time ----------------------------------------------------------------------

// Worst-case frame lengths from the CAN schedulability literature (Davis, Burns, Bril, Lukkien 2007, eq. 1):
// 8 data bytes take 135 bits with an 11-bit id and 160 bits with a 29-bit id, stuff bits included.
TEST(SimCanBusWireTime, ClassicFrameBitsAreTheWorstCaseOfTheLiterature) {
  EXPECT_EQ(sim::can_frame_bits(contract_frame(0x123, 8)).nominal, 135u);
  EXPECT_EQ(sim::can_frame_bits(contract_frame(0x123, 8, true)).nominal, 160u);
  EXPECT_EQ(sim::can_frame_bits(contract_frame(0x123, 0)).nominal, 55u);  // 34 + 8 stuff + 13
  EXPECT_EQ(sim::can_frame_duration_ns(contract_frame(0x123, 8), {1'000'000, 0}), 135'000u);
  EXPECT_EQ(sim::can_frame_duration_ns(contract_frame(0x123, 8), {500'000, 0}), 270'000u);
  EXPECT_EQ(sim::can_frame_duration_ns(contract_frame(0x123, 8), {}), 0u);
}

TEST(SimCanBusWireTime, BitRateSwitchingCarriesTheDataPhaseAtTheDataRate) {
  const hal::CanFrame slow = contract_frame(0x123, 64, false, true, false);
  const hal::CanFrame fast = contract_frame(0x123, 64, false, true, true);
  const sim::CanFrameBits s = sim::can_frame_bits(slow), f = sim::can_frame_bits(fast);
  EXPECT_EQ(s.data, 0u);
  EXPECT_EQ(s.nominal, f.nominal + f.data);  // the same bits, split by phase
  EXPECT_GT(f.data, 8u * 64u);               // the data phase holds the data at least
  const sim::CanWireTiming timing{1'000'000, 5'000'000};
  const std::uint64_t slow_ns = sim::can_frame_duration_ns(slow, timing);
  const std::uint64_t fast_ns = sim::can_frame_duration_ns(fast, timing);
  EXPECT_EQ(slow_ns, 1000u * s.nominal);
  EXPECT_EQ(fast_ns, 1000u * f.nominal + 200u * f.data);
  EXPECT_LT(fast_ns, slow_ns / 3);
}

TEST(SimCanBusWireTime, FramesSerialiseAndBecomeVisibleOnlyWhenTheBusHasCarriedThem) {
  std::uint64_t now_ns = 10'000;
  sim::CanBus bus([&] { return now_ns; }, sim::CanWireTiming{1'000'000, 0});
  sim::CanBusPort& a = bus.add_port(8, "a");
  sim::CanBusPort& b = bus.add_port(8, "b");
  sim::CanBusPort& c = bus.add_port(8, "c");
  const hal::CanFrame f = contract_frame(0x123, 8);
  ASSERT_TRUE(a.send(f));  // on the wire 10 us .. 145 us
  ASSERT_TRUE(c.send(f));  // waits for the bus: 145 us .. 280 us
  hal::ReceivedCanFrame rx;
  pollfd p{b.readable_fd(), POLLIN, 0};
  now_ns = 144'999;
  EXPECT_FALSE(b.receive(rx));
  EXPECT_EQ(::poll(&p, 1, 0), 1) << "readable while a frame is on its way";
  now_ns = 145'000;
  ASSERT_TRUE(b.receive(rx));
  EXPECT_EQ(rx.rx_time_ns, 145'000u);
  EXPECT_FALSE(b.receive(rx));  // the second frame is still on the wire
  now_ns = 400'000;
  ASSERT_TRUE(b.receive(rx));
  EXPECT_EQ(rx.rx_time_ns, 280'000u);
  // Each sender hears the other's frame, not its own.
  ASSERT_TRUE(a.receive(rx));
  EXPECT_EQ(rx.rx_time_ns, 280'000u);
  EXPECT_FALSE(a.receive(rx));
  ASSERT_TRUE(c.receive(rx));
  EXPECT_EQ(rx.rx_time_ns, 145'000u);
  EXPECT_FALSE(c.receive(rx));
  EXPECT_FALSE(b.receive(rx));
  EXPECT_EQ(::poll(&p, 1, 0), 0) << "not readable once the ring is empty";
  // An idle bus: the next frame starts when it is sent.
  now_ns = 1'000'000;
  ASSERT_TRUE(a.send(f));
  now_ns = 1'135'000;
  ASSERT_TRUE(b.receive(rx));
  EXPECT_EQ(rx.rx_time_ns, 1'135'000u);
}

TEST(SimCanBusWireTime, AFullPortDropsAndCountsWithoutAffectingTheOthers) {
  sim::CanBus bus;
  sim::CanBusPort& sender = bus.add_port(4, "sender");
  sim::CanBusPort& small = bus.add_port(2, "small");
  sim::CanBusPort& large = bus.add_port(8, "large");
  for (std::uint32_t i = 0; i < 5; ++i) EXPECT_TRUE(sender.send(contract_frame(i, 1)));
  EXPECT_EQ(small.counters().rx_dropped, 3u);
  EXPECT_EQ(large.counters().rx_dropped, 0u);
  EXPECT_EQ(large.pending(), 5u);
  hal::ReceivedCanFrame rx;
  ASSERT_TRUE(small.receive(rx));
  EXPECT_EQ(rx.frame.id, 0u);
  ASSERT_TRUE(small.receive(rx));
  EXPECT_EQ(rx.frame.id, 1u);
  EXPECT_FALSE(small.receive(rx));
}

TEST(SimCanBusWireTime, TheBridgeSeesAPortThroughAnyCanPortWithItsCounters) {
  sim::CanBus bus;
  sim::CanBusPort& a = bus.add_port(4, "can0");
  sim::CanBusPort& b = bus.add_port(4, "leader");
  const AnyCanPort any(a);
  EXPECT_EQ(any.name(), "can0");
  EXPECT_EQ(any.readable_fd(), a.readable_fd());
  ASSERT_TRUE(b.send(contract_frame(0x55, 2)));
  hal::ReceivedCanFrame rx;
  ASSERT_TRUE(any.receive(rx));
  EXPECT_EQ(rx.frame.id, 0x55u);
  EXPECT_TRUE(any.send(contract_frame(0x56, 2)));
  EXPECT_FALSE(any.send(contract_frame(0x800, 2)));
  EXPECT_EQ(any.counters().rx_frames, 1u);
  EXPECT_EQ(any.counters().tx_frames, 1u);
  EXPECT_EQ(any.counters().tx_dropped, 1u);
  EXPECT_EQ(any.bus_state(), host::bridge::CanBusState::kErrorActive);
}

}  // namespace
}  // namespace airec::hal_contract
