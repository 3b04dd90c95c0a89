// The in-memory CAN (FD) bus: the one in-process CAN backend of the project (the simulator, the in-process
// bench, the HIL and loop tests). Any number of ports; a frame sent on one is delivered to every other port,
// in the order the bus carried it, each port with a bounded ring allocated when the port is added. Nothing
// allocates after add_port().
//
// Each port is a hal::CanPort (hal/can_port.hpp), with what the bridge also reads (name, readable_fd,
// counters):
//   - Full: a receiving port whose ring has no room drops the frame and counts it (rx_dropped), as a
//     controller's full RX FIFO does; the sender and the other ports are not affected (send() is true).
//   - Threads: one thread may send and one receive on each port at a time (the bench's sender and the bridge
//     loop). The bus's order is kept by one lock over send(); a ring is filled only under that lock and
//     emptied only by its port's receiver, so it is a single-producer single-consumer ring (atomic indices,
//     no lock on the receive path).
//   - readable_fd(): an eventfd, readable while frames wait in the ring (the bridge's loop sleeps on it).
//   - Stamps: from the clock given at construction (monotonic_now_ns for the bench, a virtual clock in the
//     simulator), so non-decreasing per port when that clock is monotonic. Without wire time a frame is
//     stamped when it is sent and can be received at once.
//   - Wire time (optional, CanWireTiming): frames serialise on the bus; a frame starts when it is sent or
//     when the previous frame ended, whichever is later, lasts can_frame_duration_ns(), and is stamped
//     with and visible to receive() only from the time it ended. Until then it waits in the ring (counted
//     as pending, the eventfd readable).
//   - close(): the port refuses send() and receive() returns false; frames for it are no longer queued.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "airec/hal/can_port.hpp"

namespace airec::sim {

// The bus's bit rates; a zero nominal rate means no wire time. data_bit_rate applies to the data phase of
// CAN FD frames sent with bit-rate switching (0: the nominal rate).
struct CanWireTiming {
  std::uint32_t nominal_bit_rate = 0;
  std::uint32_t data_bit_rate = 0;
};

// The bits a frame takes on the wire, split by phase: nominal-rate bits (arbitration, and for classic or
// non-BRS frames everything) and data-rate bits (a BRS frame's ESI to CRC). Field sizes from ISO 11898-1:
//   classic: SOF, id (11, or 11 + SRR + IDE + 18), RTR, IDE/r0 r1, DLC 4, data, CRC 15, CRC delimiter, ACK,
//            ACK delimiter, EOF 7, intermission 3;
//   FD:      SOF, id, RRS, IDE, FDF, res, BRS, ESI, DLC 4, data, stuff count 4, CRC 17 (<= 16 bytes) or 21,
//            its fixed stuff bits (one per 4 bits, plus one before the stuff count), then as classic.
// Stuff bits: the worst case, one after every four bits of the dynamically stuffed span (SOF to the end of
// the data for FD, to the end of the CRC for classic): floor((span - 1) / 4), the bound the CAN
// schedulability analyses use (Davis et al. 2007), so the wire time is an upper bound.
struct CanFrameBits {
  std::uint32_t nominal = 0;
  std::uint32_t data = 0;
};
CanFrameBits can_frame_bits(const hal::CanFrame& frame);
// How long the frame occupies the bus, rounded up to whole nanoseconds; 0 without wire time.
std::uint64_t can_frame_duration_ns(const hal::CanFrame& frame, const CanWireTiming& timing);

struct CanBusPortCounters {
  std::uint64_t tx_frames = 0;   // send() true
  std::uint64_t tx_dropped = 0;  // send() false: invalid frame or closed port
  std::uint64_t rx_frames = 0;   // receive() true
  std::uint64_t rx_dropped = 0;  // frames for this port that found its ring full
};

class CanBus;

class CanBusPort {
 public:
  CanBusPort(const CanBusPort&) = delete;
  CanBusPort& operator=(const CanBusPort&) = delete;
  ~CanBusPort();

  bool send(const hal::CanFrame& frame);
  bool receive(hal::ReceivedCanFrame& out);

  const std::string& name() const { return name_; }
  int readable_fd() const { return event_fd_; }
  CanBusPortCounters counters() const;
  // Frames in the ring, delivered or still on the wire.
  std::size_t pending() const;
  std::size_t capacity() const { return ring_.size(); }
  void close();
  bool is_open() const { return open_.load(std::memory_order_acquire); }

  // The counters by their former names (sim's earlier bus).
  std::uint64_t sent() const { return counters().tx_frames; }
  std::uint64_t received() const { return counters().rx_frames; }
  std::uint64_t overflows() const { return counters().rx_dropped; }

 private:
  friend class CanBus;
  CanBusPort(CanBus& bus, std::size_t queue_capacity, std::string name);
  // Under the bus's lock: queue one frame that ends on the wire at ready_ns.
  void enqueue(const hal::CanFrame& frame, std::uint64_t ready_ns);

  CanBus& bus_;
  std::string name_;
  int event_fd_ = -1;
  std::atomic<bool> open_{true};
  std::vector<hal::ReceivedCanFrame> ring_;
  std::atomic<std::size_t> head_{0};  // frames ever queued: written under the bus's send lock
  std::atomic<std::size_t> tail_{0};  // frames ever taken: written by the receiver
  std::atomic<std::uint64_t> tx_frames_{0}, tx_dropped_{0}, rx_frames_{0}, rx_dropped_{0};
};

class CanBus {
 public:
  using Clock = std::function<std::uint64_t()>;
  // clock: what stamps frames (ns, monotonic); empty: CLOCK_MONOTONIC. wire: the bit rates, or none.
  explicit CanBus(Clock clock = {}, CanWireTiming wire = {});
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;

  // Before any thread sends or receives: the ports are fixed once traffic runs.
  CanBusPort& add_port(std::size_t queue_capacity = 256, std::string name = "");
  std::uint64_t frames() const { return frames_.load(std::memory_order_relaxed); }
  const CanWireTiming& wire_timing() const { return wire_; }
  std::uint64_t now_ns() const { return clock_(); }

 private:
  friend class CanBusPort;
  bool deliver(const CanBusPort& from, const hal::CanFrame& frame);

  Clock clock_;
  CanWireTiming wire_;
  std::mutex send_mutex_;          // the bus's order: one frame at a time
  std::uint64_t bus_free_ns_ = 0;  // with wire time: when the last frame ends
  std::vector<std::unique_ptr<CanBusPort>> ports_;
  std::atomic<std::uint64_t> frames_{0};
};

static_assert(hal::CanPort<CanBusPort>);

}  // namespace airec::sim
