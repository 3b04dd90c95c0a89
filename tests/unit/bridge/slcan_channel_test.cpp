// SlcanChannel against a fake adapter on a pseudo-terminal: a thread that answers the Lawicel start sequence
// (ACK, or NACK where told to), records every line it is sent, and injects whatever bytes a test gives it.
#include "bridge/slcan_channel.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace airec::host::bridge {
namespace {

class FakeSlcanAdapter {
 public:
  // nack_command: a command (e.g. "O", "S8", "Y5") answered with BELL (by default the empty line, as a
  // CANable does); silent: answer nothing at all; empty_line_reply_delay_ms: answer each empty line that late
  // (an adapter, or this thread, slow to answer).
  explicit FakeSlcanAdapter(std::string nack_command = "", bool silent = false,
                            int empty_line_reply_delay_ms = 0)
      : nack_command_(std::move(nack_command)),
        silent_(silent),
        empty_line_reply_delay_ms_(empty_line_reply_delay_ms) {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) == 0) path_ = name;
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeSlcanAdapter() {
    stop_ = true;
    thread_.join();
    ::close(master_);
    ::close(slave_);
  }
  const std::string& path() const { return path_; }
  std::vector<std::string> lines() {
    std::lock_guard lock(mutex_);
    return lines_;
  }
  // Frames and replies as the adapter sends them, e.g. "t1232AABB\r".
  void inject(std::string_view bytes) {
    if (::write(master_, bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) ADD_FAILURE();
  }
  // Waits until `count` lines arrived (the channel's writes are asynchronous to this thread).
  bool wait_lines(std::size_t count) {
    for (int i = 0; i < 200; ++i) {
      if (lines().size() >= count) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 private:
  void serve() {
    std::string line;
    while (!stop_) {
      pollfd p{master_, POLLIN, 0};
      if (::poll(&p, 1, 10) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(master_, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) {
        if (buf[i] != '\r') {
          line += buf[i];
          continue;
        }
        if (!line.empty()) {
          std::lock_guard lock(mutex_);
          lines_.push_back(line);
        }
        const char first = line.empty() ? '\0' : line[0];
        const bool frame =
            first == 't' || first == 'T' || first == 'd' || first == 'D' || first == 'b' || first == 'B';
        if (line.empty() && empty_line_reply_delay_ms_ > 0)
          std::this_thread::sleep_for(std::chrono::milliseconds(empty_line_reply_delay_ms_));
        if (!silent_ && !frame) inject(line == nack_command_ ? "\a" : "\r");  // CANable: frames get no reply
        line.clear();
      }
    }
  }

  int master_ = -1, slave_ = -1;
  std::string path_;
  std::string nack_command_;
  bool silent_;
  int empty_line_reply_delay_ms_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::string> lines_;
  std::thread thread_;
};

// Receive stamps are on the bridge's monotonic clock (D1).
std::uint64_t stamp_clock_ns() {
  return monotonic_now_ns();
}

// receive() until a frame comes or 1 s passes.
bool receive_within(SlcanChannel& ch, ReceivedCanFrame& out) {
  for (int i = 0; i < 200; ++i) {
    if (ch.receive(out)) return true;
    pollfd p{ch.readable_fd(), POLLIN, 0};
    ::poll(&p, 1, 5);
  }
  return false;
}

// The fake adapter is a thread of this (loaded) test process, not a USB device: under load it may answer
// hundreds of milliseconds late (one run in 200 took over 300 ms at load 16, 2026-12-17). These tests check
// the sequence and the replies, not the timeout, so they give the fake 5 s (a reply that comes sooner is
// taken at once: no test waits longer for it); the timeout itself is checked with a silent adapter below.
SlcanOptions patient(SlcanOptions o = {}) {
  o.reply_timeout_ms = 5000;
  return o;
}

std::string error_of(const std::string& device, const SlcanOptions& o) {
  try {
    SlcanChannel ch(device, o);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(SlcanChannel, OpensWithTheLawicelSequence) {
  FakeSlcanAdapter adapter;
  SlcanOptions o = patient();
  o.bitrate_kbit = 1000;
  o.fd = true;
  o.data_bitrate_kbit = 5000;
  o.name = "slcan3";
  SlcanChannel ch(adapter.path(), o);
  EXPECT_EQ(ch.name(), "slcan3");
  EXPECT_EQ(ch.bus_state(), CanBusState::kErrorActive);
  EXPECT_GE(ch.readable_fd(), 0);
  const std::vector<std::string> want{"C", "S8", "Y5", "O"};
  EXPECT_EQ(adapter.lines(), want);
  ch.close();
  EXPECT_EQ(ch.bus_state(), CanBusState::kStopped);
  ASSERT_TRUE(adapter.wait_lines(5));
  EXPECT_EQ(adapter.lines().back(), "C");
  EXPECT_FALSE(ch.send(hal::CanFrame{}));
  EXPECT_EQ(ch.counters().tx_dropped, 1u);
}

// The cause of the flaky OpensWithTheLawicelSequence (issue 9 item 17): the channel slept a fixed 20 ms after
// the three empty lines that clear the adapter, so replies to them that came later were taken for the replies
// to C, S8, ...: open() returned before the adapter had even read O, or failed with "refused S8" on the empty
// line's NACK. Here the adapter answers the empty lines 60 ms late each, every time: the sequence must still
// be C, S8, O, each answered by its own reply.
TEST(SlcanChannel, LateRepliesToTheClearingLinesAreNotTakenForACommandsReply) {
  FakeSlcanAdapter adapter("", false, /*empty_line_reply_delay_ms=*/60);
  SlcanOptions o = patient();
  o.bitrate_kbit = 1000;
  SlcanChannel ch(adapter.path(), o);
  const std::vector<std::string> want{"C", "S8", "O"};
  EXPECT_EQ(adapter.lines(), want);  // O was read (and answered) before open() returned
  EXPECT_EQ(ch.bus_state(), CanBusState::kErrorActive);
  ReceivedCanFrame rx;
  EXPECT_FALSE(ch.receive(rx));
  EXPECT_EQ(ch.nacks(), 0u);  // no reply left over to be counted as a refused frame
}

TEST(SlcanChannel, SendsClassicExtendedAndFdFrames) {
  FakeSlcanAdapter adapter;
  SlcanChannel ch(adapter.path(), patient());
  hal::CanFrame a;
  a.id = 0x123;
  a.length_bytes = 2;
  a.data[0] = 0xAB;
  a.data[1] = 0x01;
  hal::CanFrame b = a;
  b.id = 0x1ABCDEF0;
  b.extended = true;
  hal::CanFrame c;
  c.id = 0x7FF;
  c.fd = true;
  c.bit_rate_switch = true;
  c.length_bytes = 64;
  for (std::size_t i = 0; i < 64; ++i) c.data[i] = static_cast<std::uint8_t>(i);
  EXPECT_TRUE(ch.send(a));
  EXPECT_TRUE(ch.send(b));
  EXPECT_TRUE(ch.send(c));
  hal::CanFrame bad = a;
  bad.id = 0x800;
  EXPECT_FALSE(ch.send(bad));
  ASSERT_TRUE(adapter.wait_lines(6));
  const auto lines = adapter.lines();
  EXPECT_EQ(lines[3], "t1232AB01");
  EXPECT_EQ(lines[4], "T1ABCDEF02AB01");
  std::string fd_line = "b7FFF";
  for (int i = 0; i < 64; ++i) {
    char hex[3];
    std::snprintf(hex, sizeof hex, "%02X", i);
    fd_line += hex;
  }
  EXPECT_EQ(lines[5], fd_line);
  EXPECT_EQ(ch.counters().tx_frames, 3u);
  EXPECT_EQ(ch.counters().tx_dropped, 1u);
}

TEST(SlcanChannel, ReceivesFramesSplitAcrossReadsAndSkipsGarbage) {
  FakeSlcanAdapter adapter;
  SlcanChannel ch(adapter.path(), patient());
  ReceivedCanFrame rx;
  EXPECT_FALSE(ch.receive(rx));  // nothing waiting: returns at once
  const std::uint64_t before = stamp_clock_ns();
  adapter.inject("t12");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(ch.receive(rx));  // half a line
  adapter.inject("32AABB\r");
  ASSERT_TRUE(receive_within(ch, rx));
  EXPECT_EQ(rx.frame.id, 0x123u);
  EXPECT_EQ(rx.frame.length_bytes, 2);
  EXPECT_EQ(rx.frame.data[1], 0xBB);
  EXPECT_GE(rx.rx_time_ns, before);
  EXPECT_LE(rx.rx_time_ns, stamp_clock_ns());

  // Garbage, a remote frame, a bad line, then an extended frame with an adapter timestamp and an FD frame.
  adapter.inject("\x01\xFFnoise\rr1230\rt12G0\rT1FFFFFFF1771234\rd0019001122334455667788990A0B\r");
  ASSERT_TRUE(receive_within(ch, rx));
  EXPECT_TRUE(rx.frame.extended);
  EXPECT_EQ(rx.frame.id, 0x1FFFFFFFu);
  EXPECT_EQ(rx.frame.data[0], 0x77);
  ASSERT_TRUE(receive_within(ch, rx));
  EXPECT_TRUE(rx.frame.fd);
  EXPECT_FALSE(rx.frame.bit_rate_switch);
  EXPECT_EQ(rx.frame.length_bytes, 12);
  EXPECT_EQ(rx.frame.data[11], 0x0B);
  EXPECT_EQ(ch.counters().rx_frames, 3u);
  EXPECT_EQ(ch.counters().malformed, 2u);  // the noise line and t12G0
  EXPECT_EQ(ch.remote_frames(), 1u);
}

TEST(SlcanChannel, StatusFlagsSetTheBusState) {
  FakeSlcanAdapter adapter;
  SlcanChannel ch(adapter.path(), patient());
  ASSERT_TRUE(ch.request_status());
  ASSERT_TRUE(adapter.wait_lines(4));
  EXPECT_EQ(adapter.lines().back(), "F");
  adapter.inject("F20\r");  // the fake ACKs F with '\r'; a real adapter sends the flags: inject them
  ReceivedCanFrame rx;
  for (int i = 0; i < 100 && ch.bus_state() != CanBusState::kErrorPassive; ++i) {
    ch.receive(rx);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(ch.bus_state(), CanBusState::kErrorPassive);
  adapter.inject("F0C\r");
  for (int i = 0; i < 100 && ch.bus_state() != CanBusState::kErrorWarning; ++i) {
    ch.receive(rx);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(ch.bus_state(), CanBusState::kErrorWarning);
  EXPECT_EQ(ch.counters().rx_dropped, 1u);  // data overrun bit
  adapter.inject("\a");                     // a frame the adapter refused
  for (int i = 0; i < 100 && ch.nacks() == 0; ++i) {
    ch.receive(rx);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(ch.counters().tx_dropped, 1u);
}

TEST(SlcanChannel, ClearErrorsWhenOpeningFails) {
  const SlcanOptions o = patient();
  {
    FakeSlcanAdapter adapter("O");
    const std::string e = error_of(adapter.path(), o);
    EXPECT_NE(e.find(adapter.path()), std::string::npos) << e;
    EXPECT_NE(e.find("refused the open command (O) (NACK)"), std::string::npos) << e;
  }
  {
    FakeSlcanAdapter adapter("S6");
    EXPECT_NE(error_of(adapter.path(), o).find("refused S6 (500 kbit/s)"), std::string::npos);
  }
  {
    FakeSlcanAdapter adapter("Y2");
    SlcanOptions fd = o;
    fd.fd = true;
    EXPECT_NE(error_of(adapter.path(), fd).find("CANable 2.0"), std::string::npos);
  }
  {
    FakeSlcanAdapter adapter("C");  // NACK on close: the adapter was closed already, which is fine
    EXPECT_EQ(error_of(adapter.path(), o), "");
  }
  {
    FakeSlcanAdapter adapter("", /*silent=*/true);
    SlcanOptions quick = o;
    quick.reply_timeout_ms = 100;
    const std::string e = error_of(adapter.path(), quick);
    EXPECT_NE(e.find("no reply to the close command (C) within 100 ms: is this an slcan adapter?"),
              std::string::npos)
        << e;
  }
  EXPECT_NE(error_of("/dev/no_such_slcan", o).find("/dev/no_such_slcan: No such file or directory"),
            std::string::npos);
  SlcanOptions rate = o;
  rate.bitrate_kbit = 333;
  EXPECT_NE(error_of("/dev/null", rate).find("slcan cannot set 333 kbit/s"), std::string::npos);
  rate = o;
  rate.fd = true;
  rate.data_bitrate_kbit = 3000;
  EXPECT_NE(error_of("/dev/null", rate).find("data rate of 3000 kbit/s"), std::string::npos);
  rate = o;
  rate.serial_baud = 12345;
  EXPECT_NE(error_of("/dev/null", rate).find("serial rate 12345"), std::string::npos);
}

}  // namespace
}  // namespace airec::host::bridge
