// The CanPort contract (can_port_contract.hpp) on SocketCAN: run inside the test VM (tests/vm, label vm),
// whose kernel has vcan; this machine's has no CAN. vcan0 is a CAN FD interface (tests/vm/run_in_vm.sh): the
// port under test and its peer are two CAN_RAW sockets on it (vcan delivers a frame to every other socket of
// the interface, as a bus delivers it to every other node).
#include <chrono>
#include <thread>

#include "bridge/socketcan_channel.hpp"
#include "can_port_contract.hpp"

namespace airec::hal_contract {
namespace {

using host::bridge::SocketCanChannel;
using host::bridge::SocketCanOptions;

// The smallest receive buffer the kernel grants (SO_RCVBUF is doubled and floored, to a few kB): a burst of
// kOverfillFrames overflows it for certain.
constexpr int kSmallReceiveBufferBytes = 4096;
constexpr std::size_t kOverfillFrames = 2000;

class SocketCanRig {
 public:
  static constexpr CanPortTraits kTraits{"SocketCAN vcan0", true, true, ReceiveOverflow::kKernelCountsDrops,
                                         true};
  // The port under test with the kernel's default receive buffer: the contract's bursts (a few dozen frames)
  // must arrive whole. overfill() alone reopens it with the smallest buffer.
  SocketCanRig() {
    port_ = SocketCanChannel::open("vcan0", SocketCanOptions{});
    peer_ = SocketCanChannel::open("vcan0", SocketCanOptions{});
  }
  SocketCanChannel& port() { return *port_; }
  bool peer_send(const hal::CanFrame& f) { return peer_->send(f); }
  bool peer_receive(hal::CanFrame& f) {
    hal::ReceivedCanFrame rx;
    if (!peer_->receive(rx)) return false;
    f = rx.frame;
    return true;
  }
  std::uint64_t now_ns() { return host::bridge::monotonic_now_ns(); }
  void idle() { std::this_thread::sleep_for(std::chrono::microseconds(200)); }
  std::size_t overfill() {
    SocketCanOptions small;
    small.receive_buffer_bytes = kSmallReceiveBufferBytes;
    port_ = SocketCanChannel::open("vcan0", small);  // before the burst: counted from zero
    std::size_t sent = 0;
    for (std::size_t i = 0; i < kOverfillFrames; ++i)
      sent +=
          peer_->send(contract_frame(0x10u + static_cast<std::uint32_t>(i), 8, false, true, true)) ? 1 : 0;
    return sent;
  }
  std::uint64_t overflow_count() { return port_->counters().rx_dropped; }
  void close() { port_->close(); }

 private:
  std::unique_ptr<SocketCanChannel> port_;
  std::unique_ptr<SocketCanChannel> peer_;
};

class BackendNames {
 public:
  template <typename Rig>
  static std::string GetName(int) {
    return "SocketCAN_vcan0";
  }
};
INSTANTIATE_TYPED_TEST_SUITE_P(Vm, CanPortContract, ::testing::Types<SocketCanRig>, BackendNames);

}  // namespace
}  // namespace airec::hal_contract
