// The ServoBus contract on the host's termios SerialPort, opened on a pseudo-terminal whose far end is
// PtyServo (tests/support/pty_servo.hpp): a thread answering with the project's own Dynamixel codec. Real
// time (CLOCK_MONOTONIC), so durations are asserted as a lower bound and a generous upper bound.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>

#include "dxl/serial_port.hpp"
#include "pty_servo.hpp"
#include "servo_bus_contract.hpp"

namespace airec::hal_contract {
namespace {

class SerialPortBackend {
 public:
  using Bus = host::SerialPort;
  static constexpr bool kVirtualTime = false;
  // The test process shares two cores with parallel builds (load 9.5 seen on 2026-12-17, see
  // tests/unit/host/serial_port_test.cpp), so a poll() wake-up can come tens of ms late. 480 ms keeps the
  // bound SerialPort.ReceiveHonoursTheDeadline had (under 500 ms for a 20 ms wait) and is still far below
  // kFarWait_ns, what a receive that blocked wrongly would cost.
  static constexpr std::uint64_t kRealTimeSlack_ns = 480'000'000;
  // Held answers are gated by the peer, not timed, so any wait misses them; 20 ms keeps the suite quick.
  static constexpr std::uint64_t kShortWait_ns = 20'000'000;
  // send() does not flush: the dxl commands call flush_input() before a request (docs/dynamixel.md).
  static constexpr bool kSendDropsStaleInput = false;
  static constexpr bool kWireTimeObservable = false;
  static constexpr const char* kNoWireTimeReason =
      "a pty has no wire: bytes leave at once whatever the rate (on an adapter, tcdrain() waits for them)";
  // termios hands on what the adapter delivers; one that hears its own transmission echoes it, and the
  // caller's dxl::Receiver drops the echo as an instruction packet.
  static constexpr bool kPassesLineEcho = true;
  static constexpr std::array<const char*, 2> kFailures{"closed port", "adapter unplugged (the pty hung up)"};

  explicit SerialPortBackend(std::uint32_t baud_bps)
      : peer_(host::testing::PtyServoConfig{
            {kPeerIds.begin(), kPeerIds.end()}, kPeerModelNumber, kPeerFirmware}) {
    if (peer_.path().empty()) {
      why_not_ = "openpty failed";
    } else if (!port_.open(peer_.path(), baud_bps)) {
      why_not_ = port_.error();
    }
  }

  Bus& bus() { return port_; }
  bool ready() { return why_not_.empty(); }
  std::string why_not() const { return why_not_; }
  std::uint64_t now_ns() { return clock_.now_ns(); }

  void hold_replies() { peer_.hold_replies(); }
  void release_replies() { peer_.release_replies(); }
  bool wait_until_arrived(std::size_t n) {
    // Generous: the peer is a thread of this process on a loaded machine.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (peer_.bytes_readable_at_port() < n) {
      if (std::chrono::steady_clock::now() > give_up) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return true;
  }
  void fail(std::size_t failure) {
    if (failure == 0) {
      port_.close();
    } else {
      peer_.hang_up();
    }
  }
  void set_peer_echo(bool on) { peer_.set_echo(on); }

 private:
  host::testing::PtyServo peer_;
  host::SerialPort port_;
  host::HostClock clock_;
  std::string why_not_;
};

static_assert(ServoBusBackend<SerialPortBackend>);

INSTANTIATE_TYPED_TEST_SUITE_P(ServoBusOnSerialPort, ServoBusContract, SerialPortBackend);

}  // namespace
}  // namespace airec::hal_contract
