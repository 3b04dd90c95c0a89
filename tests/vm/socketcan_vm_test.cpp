// SocketCanChannel on real SocketCAN, run inside the test VM (tests/vm/run_in_vm.sh): vcan0 and vcan1 are CAN
// FD virtual buses (MTU 72), vcan2 is classic (MTU 16). can-utils (cansend, candump) are the independent
// other end: what they send must come out of receive(), what send() puts on the bus must be what candump
// prints.
#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bridge/can_poller.hpp"
#include "bridge/socketcan_channel.hpp"

// Every allocation of this binary (operator new and the C allocator) is counted, so that a test can show that
// send() and receive() allocate nothing: they run on the bridge's real-time thread. The replacements pair
// with malloc/free on purpose.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}
// glibc's __libc_* entry points let the counting wrappers forward without counting twice or recursing.
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = __libc_malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
extern "C" void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}

namespace airec::host::bridge {
namespace {

using namespace std::chrono_literals;

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

void shell(const std::string& command) {
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
}

SocketCanOptions classic_options() {
  SocketCanOptions o;
  o.fd = false;
  return o;
}

// Waits up to `timeout` for a frame (receive() never blocks; the poller sleeps).
bool receive_within(SocketCanChannel& channel, ReceivedCanFrame& out, std::chrono::milliseconds timeout) {
  CanPoller poller;
  poller.add(channel);
  const std::int64_t deadline = monotonic_ns() + std::chrono::nanoseconds(timeout).count();
  for (;;) {
    if (channel.receive(out)) return true;
    const std::int64_t left = deadline - monotonic_ns();
    if (left <= 0) return false;
    poller.wait(left);
  }
}

// Since Linux 6.0 the kernel sets CANFD_FDF in the flags of every FD frame it delivers (candump prints "##5"
// for BRS): drop that bit so that the expected text does not depend on the kernel version.
std::string without_fdf_flag(std::string frame_text) {
  const std::size_t at = frame_text.find("##");
  if (at == std::string::npos || at + 2 >= frame_text.size()) return frame_text;
  const int flags = std::stoi(frame_text.substr(at + 2, 1), nullptr, 16) & ~CANFD_FDF;
  frame_text[at + 2] = "0123456789ABCDEF"[flags];
  return frame_text;
}

// candump in the background, started before the frames it must see: -L prints "(time) ifname frame", -n stops
// after n frames, -T gives up after a silence so that a missing frame fails the test instead of hanging it.
class Candump {
 public:
  Candump(const std::string& ifname, int frames) {
    const std::string command = "candump -L -n " + std::to_string(frames) + " -T 3000 " + ifname;
    pipe_ = ::popen(command.c_str(), "r");
    if (pipe_ == nullptr) throw std::runtime_error("cannot start " + command);
    std::this_thread::sleep_for(300ms);  // candump's socket must be bound before the frames are sent
  }
  ~Candump() {
    if (pipe_ != nullptr) ::pclose(pipe_);
  }
  // The frames as candump prints them ("123#DEADBEEF", "123##1AABB..."), without time and interface.
  std::vector<std::string> frames() {
    std::vector<std::string> out;
    char line[512];
    while (std::fgets(line, sizeof(line), pipe_) != nullptr) {
      std::string s(line);
      while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
      out.push_back(without_fdf_flag(s.substr(s.rfind(' ') + 1)));
    }
    ::pclose(pipe_);
    pipe_ = nullptr;
    return out;
  }

 private:
  FILE* pipe_ = nullptr;
};

hal::CanFrame frame(std::uint32_t id, bool fd, std::uint8_t length_bytes, std::uint8_t first_byte = 0x10) {
  hal::CanFrame f;
  f.id = id;
  f.fd = fd;
  f.length_bytes = length_bytes;
  for (std::size_t i = 0; i < length_bytes; ++i) f.data[i] = static_cast<std::uint8_t>(first_byte + i);
  return f;
}

std::string hex(const hal::CanFrame& f) {
  std::string s;
  char byte[3];
  for (std::size_t i = 0; i < f.length_bytes; ++i) {
    std::snprintf(byte, sizeof(byte), "%02X", f.data[i]);
    s += byte;
  }
  return s;
}

TEST(SocketCanVm, ClassicFrameFromCansendIsReceived) {
  auto channel = SocketCanChannel::open("vcan2", classic_options());
  shell("cansend vcan2 123#DEADBEEF");
  ReceivedCanFrame rx;
  ASSERT_TRUE(receive_within(*channel, rx, 2s));
  EXPECT_EQ(rx.frame.id, 0x123u);
  EXPECT_FALSE(rx.frame.extended);
  EXPECT_FALSE(rx.frame.fd);
  ASSERT_EQ(rx.frame.length_bytes, 4);
  EXPECT_EQ(hex(rx.frame), "DEADBEEF");
  EXPECT_EQ(channel->counters().rx_frames, 1u);
}

TEST(SocketCanVm, ExtendedAndFdFramesFromCansendAreReceived) {
  auto channel = SocketCanChannel::open("vcan0", SocketCanOptions{});
  std::string payload;
  for (int i = 0; i < 64; ++i) payload += "A5";
  shell("cansend vcan0 12345678#0102 && cansend vcan0 140##1" + payload +
        " && cansend vcan0 141##0112233445566778899AABBCC");
  ReceivedCanFrame rx;
  ASSERT_TRUE(receive_within(*channel, rx, 2s));
  EXPECT_TRUE(rx.frame.extended);
  EXPECT_EQ(rx.frame.id, 0x12345678u);
  EXPECT_FALSE(rx.frame.fd);  // a classic frame on an FD socket stays classic
  EXPECT_EQ(hex(rx.frame), "0102");
  ASSERT_TRUE(receive_within(*channel, rx, 2s));
  EXPECT_EQ(rx.frame.id, 0x140u);
  EXPECT_TRUE(rx.frame.fd);
  EXPECT_TRUE(rx.frame.bit_rate_switch);
  ASSERT_EQ(rx.frame.length_bytes, 64);
  EXPECT_EQ(hex(rx.frame), payload);
  ASSERT_TRUE(receive_within(*channel, rx, 2s));
  EXPECT_TRUE(rx.frame.fd);
  EXPECT_FALSE(rx.frame.bit_rate_switch);
  EXPECT_EQ(rx.frame.length_bytes, 12);
}

TEST(SocketCanVm, SentFramesAreWhatCandumpSees) {
  auto channel = SocketCanChannel::open("vcan0", SocketCanOptions{});
  Candump candump("vcan0", 4);
  hal::CanFrame fd64 = frame(0x100, true, 64);
  fd64.bit_rate_switch = true;
  hal::CanFrame extended = frame(0x18DA00F1, false, 8);
  extended.extended = true;
  const hal::CanFrame fd20 = frame(0x109, true, 20, 0x80);
  ASSERT_TRUE(channel->send(frame(0x001, false, 1, 0x5A)));
  ASSERT_TRUE(channel->send(fd64));
  ASSERT_TRUE(channel->send(extended));
  ASSERT_TRUE(channel->send(fd20));
  const std::vector<std::string> seen = candump.frames();
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_EQ(seen[0], "001#5A");
  EXPECT_EQ(seen[1], "100##1" + hex(fd64));
  EXPECT_EQ(seen[2], "18DA00F1#" + hex(extended));
  EXPECT_EQ(seen[3], "109##0" + hex(fd20));
  EXPECT_EQ(channel->counters().tx_frames, 4u);
  EXPECT_EQ(channel->counters().tx_dropped, 0u);
}

TEST(SocketCanVm, InvalidFramesAreRefusedAndNothingReachesTheBus) {
  auto sender = SocketCanChannel::open("vcan2", classic_options());
  auto listener = SocketCanChannel::open("vcan2", classic_options());
  EXPECT_FALSE(sender->send(frame(0x10, false, 9)));   // 9 bytes: not a CAN length
  EXPECT_FALSE(sender->send(frame(0x800, false, 1)));  // 12-bit standard id
  EXPECT_FALSE(sender->send(frame(0x10, true, 8)));    // FD frame on a classic socket
  EXPECT_EQ(sender->counters().tx_dropped, 3u);
  EXPECT_EQ(sender->counters().tx_frames, 0u);
  ReceivedCanFrame rx;
  EXPECT_FALSE(receive_within(*listener, rx, 100ms));
}

TEST(SocketCanVm, FiltersPassOnlyTheirIdsAndFormat) {
  SocketCanOptions options;
  options.filters = {{0x100, 0x7C0, false}, {0x001, 0x7FF, false}};  // left arm block and the e-stop
  auto channel = SocketCanChannel::open("vcan1", options);
  // 0x12345120 is extended: same low bits as 0x120, wrong format.
  shell(
      "cansend vcan1 050#01 && cansend vcan1 12345120#02 && cansend vcan1 140#03 && cansend vcan1 120#04 && "
      "cansend vcan1 001#05 && cansend vcan1 13F#06");
  std::vector<std::uint32_t> ids;
  ReceivedCanFrame rx;
  while (receive_within(*channel, rx, 300ms)) ids.push_back(rx.frame.id);
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x120, 0x001, 0x13F}));
}

TEST(SocketCanVm, KernelTimestampsArePresentMonotonicAndRecent) {
  auto sender = SocketCanChannel::open("vcan0", SocketCanOptions{});
  auto listener = SocketCanChannel::open("vcan0", SocketCanOptions{});
  // The channel's stamps are the kernel's receive stamps moved onto CLOCK_MONOTONIC (issue 9: the bridge's
  // control time is monotonic; the kernel stamps on the wall clock).
  const auto before_ns = static_cast<std::uint64_t>(monotonic_ns());
  for (std::uint8_t i = 0; i < 20; ++i) {
    ASSERT_TRUE(sender->send(frame(0x100 + i, true, 64, i)));
    std::this_thread::sleep_for(1ms);
  }
  const auto after_ns = static_cast<std::uint64_t>(monotonic_ns());
  std::uint64_t previous_ns = 0;
  int received = 0;
  ReceivedCanFrame rx;
  while (receive_within(*listener, rx, 200ms)) {
    ++received;
    EXPECT_GE(rx.rx_time_ns, before_ns);
    EXPECT_LE(rx.rx_time_ns, after_ns);
    EXPECT_GT(rx.rx_time_ns, previous_ns);
    // Sent 1 ms apart: stamped when the frame arrived, not when receive() was called (all at the end).
    if (previous_ns != 0) {
      EXPECT_GE(rx.rx_time_ns - previous_ns, 900'000u);
    }
    previous_ns = rx.rx_time_ns;
  }
  EXPECT_EQ(received, 20);
}

TEST(SocketCanVm, ReceiveOnAnEmptyBusReturnsAtOnce) {
  auto channel = SocketCanChannel::open("vcan1", SocketCanOptions{});
  ReceivedCanFrame rx;
  const std::int64_t start = monotonic_ns();
  EXPECT_FALSE(channel->receive(rx));
  EXPECT_LT(monotonic_ns() - start, 5'000'000);
}

TEST(SocketCanVm, OwnMessagesAreSeenOnlyWhenAskedFor) {
  auto quiet = SocketCanChannel::open("vcan1", SocketCanOptions{});
  SocketCanOptions own;
  own.receive_own_messages = true;
  auto echoing = SocketCanChannel::open("vcan1", own);
  ASSERT_TRUE(quiet->send(frame(0x101, true, 8)));
  ASSERT_TRUE(echoing->send(frame(0x102, true, 8)));
  ReceivedCanFrame rx;
  ASSERT_TRUE(receive_within(*quiet, rx, 1s));
  EXPECT_EQ(rx.frame.id, 0x102u);
  EXPECT_FALSE(receive_within(*quiet, rx, 100ms));  // not its own 0x101
  std::vector<std::uint32_t> ids;
  while (receive_within(*echoing, rx, 200ms)) ids.push_back(rx.frame.id);
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x101, 0x102}));
}

TEST(SocketCanVm, PollerWakesOnAFrameAndTimesOutWithoutOne) {
  auto listener = SocketCanChannel::open("vcan1", SocketCanOptions{});
  auto other = SocketCanChannel::open("vcan0", SocketCanOptions{});
  CanPoller poller;
  poller.add(*other);
  poller.add(*listener);
  std::int64_t start = monotonic_ns();
  EXPECT_EQ(poller.wait(20'000'000), 0);
  EXPECT_GE(monotonic_ns() - start, 20'000'000);

  auto sender = SocketCanChannel::open("vcan1", SocketCanOptions{});
  std::thread later([&] {
    std::this_thread::sleep_for(50ms);
    sender->send(frame(0x120, true, 64));
  });
  start = monotonic_ns();
  const int ready = poller.wait(5'000'000'000);
  const std::int64_t waited_ns = monotonic_ns() - start;
  later.join();
  ASSERT_EQ(ready, 1);
  EXPECT_EQ(poller.ready(0), listener->readable_fd());
  EXPECT_GE(waited_ns, 40'000'000);
  EXPECT_LT(waited_ns, 2'000'000'000);
  ReceivedCanFrame rx;
  EXPECT_TRUE(listener->receive(rx));
}

// vcan carries error frames written by another socket (cansend with an 8-digit id that has CAN_ERR_FLAG) to
// sockets whose error mask matches: the whole state machine can be driven without a real controller.
TEST(SocketCanVm, ErrorFramesDriveTheBusStateAndAreNotReturned) {
  auto channel = SocketCanChannel::open("vcan2", classic_options());
  EXPECT_EQ(channel->bus_state(), CanBusState::kErrorActive);
  shell("cansend vcan2 20000004#0008000000000000");  // CRTL: TX warning
  shell("cansend vcan2 123#01");
  ReceivedCanFrame rx;
  ASSERT_TRUE(receive_within(*channel, rx, 1s));
  EXPECT_EQ(rx.frame.id, 0x123u);  // the error frame before it was consumed, not returned
  EXPECT_EQ(channel->bus_state(), CanBusState::kErrorWarning);
  shell("cansend vcan2 20000004#0020000000000000");  // CRTL: TX passive
  EXPECT_FALSE(receive_within(*channel, rx, 200ms));
  EXPECT_EQ(channel->bus_state(), CanBusState::kErrorPassive);
  shell("cansend vcan2 20000040#0000000000000000");  // bus-off
  EXPECT_FALSE(receive_within(*channel, rx, 200ms));
  EXPECT_EQ(channel->bus_state(), CanBusState::kBusOff);
  shell("cansend vcan2 20000100#0000000000000000");  // restarted
  EXPECT_FALSE(receive_within(*channel, rx, 200ms));
  EXPECT_EQ(channel->bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(channel->counters().error_frames, 4u);
  EXPECT_EQ(channel->counters().bus_off_events, 1u);
  EXPECT_EQ(channel->counters().restarts, 1u);
  EXPECT_EQ(channel->counters().rx_frames, 1u);

  // An empty error mask: the same frames never reach the socket.
  SocketCanOptions deaf = classic_options();
  deaf.error_mask = 0;
  auto no_errors = SocketCanChannel::open("vcan2", deaf);
  shell("cansend vcan2 20000040#0000000000000000");
  EXPECT_FALSE(receive_within(*no_errors, rx, 200ms));
  EXPECT_EQ(no_errors->bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(no_errors->counters().error_frames, 0u);
}

TEST(SocketCanVm, KernelDropsOnAFullReceiveQueueAreCounted) {
  SocketCanOptions small = classic_options();
  small.receive_buffer_bytes = 1;  // the kernel raises it to its minimum: a few frames
  auto listener = SocketCanChannel::open("vcan2", small);
  auto sender = SocketCanChannel::open("vcan2", classic_options());
  constexpr int kFrames = 300;
  for (int i = 0; i < kFrames; ++i) ASSERT_TRUE(sender->send(frame(0x200, false, 8)));
  ReceivedCanFrame rx;
  while (receive_within(*listener, rx, 100ms)) {
  }
  // The kernel reports its drop count (SO_RXQ_OVFL) with the next frame it queues: the frames read so far
  // were queued before the drops.
  ASSERT_TRUE(sender->send(frame(0x201, false, 8)));
  ASSERT_TRUE(receive_within(*listener, rx, 1s));
  EXPECT_EQ(rx.frame.id, 0x201u);
  const CanChannelCounters& c = listener->counters();
  EXPECT_GT(c.rx_dropped, 0u);
  EXPECT_GT(c.rx_frames, 1u);
  EXPECT_EQ(c.rx_frames + c.rx_dropped, static_cast<std::uint64_t>(kFrames) + 1);
}

TEST(SocketCanVm, AnInterfaceGoingDownStopsTheChannelAndSendsAreDropped) {
  shell("ip link add dev vcan3 type vcan && ip link set vcan3 up");
  auto channel = SocketCanChannel::open("vcan3", classic_options());
  ASSERT_TRUE(channel->send(frame(0x10, false, 2)));
  shell("ip link set vcan3 down");
  EXPECT_FALSE(channel->send(frame(0x10, false, 2)));
  EXPECT_EQ(channel->counters().tx_dropped, 1u);
  EXPECT_EQ(channel->bus_state(), CanBusState::kStopped);
  shell("ip link set vcan3 up");
  EXPECT_TRUE(channel->send(frame(0x10, false, 2)));
  EXPECT_EQ(channel->bus_state(), CanBusState::kErrorActive);
  shell("ip link del dev vcan3");
}

TEST(SocketCanVm, SendAndReceiveAllocateNothing) {
  auto sender = SocketCanChannel::open("vcan0", SocketCanOptions{});
  auto listener = SocketCanChannel::open("vcan0", SocketCanOptions{});
  const hal::CanFrame fd64 = frame(0x100, true, 64);
  ReceivedCanFrame rx;
  const std::uint64_t before = g_allocations.load();
  int received = 0;
  for (int i = 0; i < 1000; ++i) {
    sender->send(fd64);
    while (listener->receive(rx)) ++received;
  }
  listener->receive(rx);  // the empty case too
  const std::uint64_t allocations = g_allocations.load() - before;
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(received, 1000);
  // The counter works: these allocate.
  auto* probe = new int(1);
  void* block = std::malloc(16);
  EXPECT_GE(g_allocations.load(), before + allocations + 2);
  std::free(block);
  delete probe;
}

std::string open_error(const std::string& ifname, const SocketCanOptions& options) {
  try {
    SocketCanChannel::open(ifname, options);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(opened)";
}

TEST(SocketCanVm, OpeningErrorsSayWhatToDo) {
  const std::string missing = open_error("can9", SocketCanOptions{});
  EXPECT_NE(missing.find("can9"), std::string::npos) << missing;
  EXPECT_NE(missing.find("no such interface"), std::string::npos) << missing;
  EXPECT_NE(missing.find("ip link set can9 up type can bitrate 1000000 dbitrate 5000000 fd on"),
            std::string::npos)
      << missing;

  const std::string classic = open_error("vcan2", SocketCanOptions{});  // FD on an MTU-16 interface
  EXPECT_NE(classic.find("vcan2"), std::string::npos) << classic;
  EXPECT_NE(classic.find("MTU 16"), std::string::npos) << classic;
  EXPECT_NE(classic.find("fd on"), std::string::npos) << classic;
  EXPECT_EQ(open_error("vcan2", classic_options()), "(opened)");

  shell("ip link add dev vcan4 type vcan");  // created, not up
  const std::string down = open_error("vcan4", classic_options());
  EXPECT_NE(down.find("vcan4: the interface is down"), std::string::npos) << down;
  shell("ip link del dev vcan4");

  const std::string loopback = open_error("lo", classic_options());
  EXPECT_NE(loopback.find("lo: is not a CAN interface"), std::string::npos) << loopback;
}

}  // namespace
}  // namespace airec::host::bridge
