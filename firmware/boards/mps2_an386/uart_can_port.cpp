#include "uart_can_port.hpp"

#include "board.hpp"

#include <atomic>

#include "memory_map.hpp"

namespace airec::board::mps2_an386 {
namespace {

using R = CmsdkUartRegisters;

// Orders our data accesses against the volatile index that publishes them (thread vs ISR on one core).
inline void publish_fence() {
  std::atomic_signal_fence(std::memory_order_seq_cst);
}

void nvic_set_enabled(int irq, bool on) {
  reg32(on ? cortex_m::kNvicIser0 : cortex_m::kNvicIcer0) = 1u << static_cast<unsigned>(irq);
  if (!on) asm volatile("dsb\n\tisb" ::: "memory");  // the line is masked before the next instruction
}

constinit UartCanPort g_host_link_port{kUart1Base, kUart1RxIrq, kUart1TxIrq};

}  // namespace

UartCanPort& host_link_port() {
  return g_host_link_port;
}

void UartCanPort::start() {
  for (const int irq : {rx_irq_, tx_irq_}) {
    // Priority 0xFF, SysTick's: the M4 implements the top bits of the byte.
    reinterpret_cast<volatile std::uint8_t*>(cortex_m::kNvicIpr0)[irq] = 0xFFu;
    reg32(cortex_m::kNvicIcpr0) = 1u << static_cast<unsigned>(irq);
  }
  uart_.clear_interrupts(R::kIntRx | R::kIntTx);
  uart_.set_interrupts(true, true);
  nvic_set_enabled(rx_irq_, true);
  nvic_set_enabled(tx_irq_, true);
}

std::size_t UartCanPort::tx_ring_bytes_used() const {
  return static_cast<std::size_t>(tx_head_ - tx_tail_);
}

bool UartCanPort::send(const hal::CanFrame& frame) {
  std::array<std::uint8_t, link::kCarrierFrameMaxBytes> bytes{};
  const std::size_t n = link::encode_carrier_frame(frame, bytes);
  if (n == 0 || kTxRingBytes - tx_ring_bytes_used() < n) {
    ++stats_.frames_refused;
    return false;
  }
  std::uint32_t head = tx_head_;
  for (std::size_t i = 0; i < n; ++i, ++head) tx_ring_[head & (kTxRingBytes - 1)] = bytes[i];
  publish_fence();
  tx_head_ = head;
  ++stats_.frames_sent;
  stats_.bytes_sent += n;
  start_transmitter();
  return true;
}

// If the transmitter is idle (no TX interrupt to come), sends the first byte here; the interrupt sends the
// rest. The TX line is masked meanwhile, so the ISR cannot write DATA between our test and our write.
void UartCanPort::start_transmitter() {
  nvic_set_enabled(tx_irq_, false);
  if (!tx_active_ && tx_tail_ != tx_head_) {
    const std::uint32_t tail = tx_tail_;
    if (uart_.write_byte(tx_ring_[tail & (kTxRingBytes - 1)], 0) == UartStatus::kOk) {
      tx_active_ = true;
      tx_tail_ = tail + 1u;
    }
  }
  nvic_set_enabled(tx_irq_, true);
}

bool UartCanPort::receive(hal::ReceivedCanFrame& out) {
  stats_.rx_ring_drops = isr_rx_ring_drops_;
  stats_.rx_overruns = isr_rx_overruns_;
  stats_.bytes_received = isr_bytes_received_;
  // At most one ring's worth per call, so that a host flooding the line cannot hold the loop here.
  std::uint32_t tail = rx_tail_;
  const std::uint32_t head = rx_head_;
  publish_fence();
  bool got = false;
  for (std::size_t n = 0; tail != head && n < kRxRingBytes && !got; ++n, ++tail) {
    if (carrier_.push_byte(rx_ring_[tail & (kRxRingBytes - 1)]) == link::CarrierEvent::kFrame) {
      out.frame = carrier_.frame();
      out.rx_time_ns = board().clock.now_ns();
      ++stats_.frames_received;
      got = true;
    }
  }
  publish_fence();
  rx_tail_ = tail;
  return got;
}

// ISR context.
void UartCanPort::ISR_rx() {
  // Cleared before reading, so a byte that lands after the last read raises the interrupt again.
  uart_.clear_interrupts(R::kIntRx);
  for (;;) {
    std::uint8_t byte = 0;
    const UartStatus s = uart_.read_byte(byte);
    if (s == UartStatus::kNoData) break;
    if (s == UartStatus::kOverrun) {
      isr_rx_overruns_ = isr_rx_overruns_ + 1u;
      continue;
    }
    isr_bytes_received_ = isr_bytes_received_ + 1u;
    const std::uint32_t head = rx_head_;
    if (head - rx_tail_ >= kRxRingBytes) {
      isr_rx_ring_drops_ = isr_rx_ring_drops_ + 1u;
      continue;
    }
    rx_ring_[head & (kRxRingBytes - 1)] = byte;
    publish_fence();
    rx_head_ = head + 1u;
  }
}

// ISR context. A byte has left the TX buffer: send the next one, or mark the transmitter idle.
void UartCanPort::ISR_tx() {
  uart_.clear_interrupts(R::kIntTx);
  const std::uint32_t tail = tx_tail_;
  if (tail == tx_head_) {
    tx_active_ = false;
    return;
  }
  publish_fence();
  if (uart_.write_byte(tx_ring_[tail & (kTxRingBytes - 1)], 0) == UartStatus::kOk) {
    tx_tail_ = tail + 1u;
  } else {
    tx_active_ = false;  // the buffer was not free after all: the thread restarts the transmitter
  }
}

}  // namespace airec::board::mps2_an386

// ISR context: UART1's interrupt lines (the vector table in startup.cpp names them; images without this file
// get Default_Handler there).
extern "C" void ISR_Uart1Rx_Handler() {
  airec::board::mps2_an386::host_link_port().ISR_rx();
}
extern "C" void ISR_Uart1Tx_Handler() {
  airec::board::mps2_an386::host_link_port().ISR_tx();
}
