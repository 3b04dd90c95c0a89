#include "airec/sim/can_bus.hpp"

#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace airec::sim {

namespace {

std::uint64_t clock_monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u + static_cast<std::uint64_t>(ts.tv_nsec);
}

// Worst-case dynamic stuff bits over a span of `bits` (one after every four equal bits: 5 bits per 4 after
// the first).
std::uint32_t worst_case_stuff_bits(std::uint32_t bits) {
  return bits == 0 ? 0 : (bits - 1) / 4;
}

std::uint64_t bits_to_ns(std::uint32_t bits, std::uint32_t bit_rate) {
  return (static_cast<std::uint64_t>(bits) * 1'000'000'000u + bit_rate - 1) / bit_rate;
}

}  // namespace

CanFrameBits can_frame_bits(const hal::CanFrame& f) {
  const std::uint32_t data_bits = 8u * f.length_bytes;
  // Control and the end of the frame: CRC delimiter, ACK, ACK delimiter, EOF 7, intermission 3.
  constexpr std::uint32_t kTail = 1 + 1 + 1 + 7 + 3;
  CanFrameBits bits;
  if (!f.fd) {
    // SOF 1 + id 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 = 19 (extended: SOF, 11, SRR, IDE, 18, RTR, r1, r0, DLC =
    // 39), then data and CRC 15: all of it stuffed.
    const std::uint32_t stuffed = (f.extended ? 39u : 19u) + data_bits + 15u;
    bits.nominal = stuffed + worst_case_stuff_bits(stuffed) + kTail;
    return bits;
  }
  // Arbitration at the nominal rate: SOF, id (11 or 11 + SRR + IDE + 18), RRS, IDE (standard only), FDF,
  // res, BRS.
  const std::uint32_t arbitration =
      f.extended ? (1u + 11u + 1u + 1u + 18u + 1u + 1u + 1u + 1u) : (1u + 11u + 1u + 1u + 1u + 1u + 1u);
  // ESI, DLC 4, data: dynamically stuffed together with the arbitration field.
  const std::uint32_t control_and_data = 1u + 4u + data_bits;
  const std::uint32_t crc_bits = f.length_bytes <= 16 ? 17u : 21u;
  // Stuff count 4 (3 + parity), CRC, and the fixed stuff bits: one before the stuff count, one per 4 bits.
  const std::uint32_t crc_field = 4u + crc_bits + 1u + (4u + crc_bits) / 4u;
  const std::uint32_t stuff = worst_case_stuff_bits(arbitration + control_and_data);
  if (f.bit_rate_switch) {
    // The arbitration's share of the stuff bits stays at the nominal rate.
    const std::uint32_t arbitration_stuff = worst_case_stuff_bits(arbitration);
    bits.nominal = arbitration + arbitration_stuff + kTail;
    bits.data = control_and_data + (stuff - arbitration_stuff) + crc_field;
  } else {
    bits.nominal = arbitration + control_and_data + stuff + crc_field + kTail;
  }
  return bits;
}

std::uint64_t can_frame_duration_ns(const hal::CanFrame& frame, const CanWireTiming& timing) {
  if (timing.nominal_bit_rate == 0) return 0;
  const CanFrameBits bits = can_frame_bits(frame);
  const std::uint32_t data_rate = timing.data_bit_rate != 0 ? timing.data_bit_rate : timing.nominal_bit_rate;
  return bits_to_ns(bits.nominal, timing.nominal_bit_rate) +
         (bits.data ? bits_to_ns(bits.data, data_rate) : 0);
}

CanBusPort::CanBusPort(CanBus& bus, std::size_t queue_capacity, std::string name)
    : bus_(bus), name_(std::move(name)), ring_(queue_capacity == 0 ? 1 : queue_capacity) {
  event_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (event_fd_ < 0) throw std::runtime_error(std::string("sim::CanBus: eventfd: ") + std::strerror(errno));
}

CanBusPort::~CanBusPort() {
  ::close(event_fd_);
}

CanBusPortCounters CanBusPort::counters() const {
  return {tx_frames_.load(std::memory_order_relaxed), tx_dropped_.load(std::memory_order_relaxed),
          rx_frames_.load(std::memory_order_relaxed), rx_dropped_.load(std::memory_order_relaxed)};
}

std::size_t CanBusPort::pending() const {
  return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
}

void CanBusPort::close() {
  open_.store(false, std::memory_order_release);
}

bool CanBusPort::send(const hal::CanFrame& frame) {
  if (!is_open() || !hal::is_valid_frame(frame) || !bus_.deliver(*this, frame)) {
    tx_dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  tx_frames_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

void CanBusPort::enqueue(const hal::CanFrame& frame, std::uint64_t ready_ns) {
  if (!is_open()) return;
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) == ring_.size()) {
    rx_dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  hal::ReceivedCanFrame& slot = ring_[head % ring_.size()];
  slot.frame = frame;
  slot.rx_time_ns = ready_ns;
  head_.store(head + 1, std::memory_order_release);
  const std::uint64_t one = 1;
  // A failed write only means the counter is saturated (readable already): nothing to do.
  [[maybe_unused]] const ssize_t n = ::write(event_fd_, &one, sizeof one);
}

bool CanBusPort::receive(hal::ReceivedCanFrame& out) {
  if (!is_open()) return false;
  const std::size_t tail = tail_.load(std::memory_order_relaxed);
  if (tail == head_.load(std::memory_order_acquire)) {
    std::uint64_t drained = 0;
    [[maybe_unused]] const ssize_t n = ::read(event_fd_, &drained, sizeof drained);
    // A frame may have landed between the check and the read: look again so none waits for the next wake.
    if (tail == head_.load(std::memory_order_acquire)) return false;
  }
  const hal::ReceivedCanFrame& oldest = ring_[tail % ring_.size()];
  // With wire time, a frame still on the wire stays queued (the eventfd stays readable).
  if (bus_.wire_.nominal_bit_rate != 0 && oldest.rx_time_ns > bus_.clock_()) return false;
  out = oldest;
  tail_.store(tail + 1, std::memory_order_release);
  rx_frames_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

CanBus::CanBus(Clock clock, CanWireTiming wire)
    : clock_(clock ? std::move(clock) : Clock(clock_monotonic_ns)), wire_(wire) {}

CanBusPort& CanBus::add_port(std::size_t queue_capacity, std::string name) {
  if (name.empty()) name = "sim-can" + std::to_string(ports_.size());
  ports_.push_back(std::unique_ptr<CanBusPort>(new CanBusPort(*this, queue_capacity, std::move(name))));
  return *ports_.back();
}

bool CanBus::deliver(const CanBusPort& from, const hal::CanFrame& frame) {
  const std::lock_guard<std::mutex> lock(send_mutex_);
  const std::uint64_t now = clock_();
  std::uint64_t ready_ns = now;
  if (wire_.nominal_bit_rate != 0) {
    const std::uint64_t start = now > bus_free_ns_ ? now : bus_free_ns_;
    ready_ns = start + can_frame_duration_ns(frame, wire_);
    bus_free_ns_ = ready_ns;
  }
  // Without wire time the stamp is the clock's reading as it is: a test may give a clock that steps (a
  // SocketCAN stamp conversion fooled by a wall-clock step) to see that the bridge copes.
  frames_.fetch_add(1, std::memory_order_relaxed);
  for (auto& port : ports_)
    if (port.get() != &from) port->enqueue(frame, ready_ns);
  return true;
}

}  // namespace airec::sim
