// The emulated board's host link: a hal::CanPort over CMSDK UART1. QEMU's mps2-an386 has no CAN controller,
// so the CAN frames of docs/protocol.md travel in the COBS carrier of common/link/uart_carrier.hpp (one
// record per frame, 0x00-delimited, CRC-16), the same bytes a serial host link would carry.
//
// Interrupt-driven, because the CMSDK UART buffers one byte each way: polling from the loop would move one
// byte per call, and one LeaderState is ~75 carrier bytes per tick.
//   - TX: send() encodes the whole frame into a 512-byte ring, or refuses it (false) if it does not fit:
//   never
//     a partial frame, never a wait. The TX interrupt moves the ring to the UART one byte at a time.
//   - RX: the RX interrupt copies each byte into a 256-byte ring (counted and dropped when full). receive()
//     runs the carrier decoder in thread mode over what has arrived and returns the next whole frame; the
//     interrupt handler does no decoding, so it stays a few dozen instructions.
// Both interrupts run at SysTick's priority (the lowest, 0xFF), so none of the three preempts another and the
// stack analysis adds one exception level for them together (tests/firmware/tools/stack_report.cpp).
//
// Each ring has one producer and one consumer (thread and ISR, on one core); an index is written only by its
// side, after the data it publishes (compiler fences: a single-core M4 needs no hardware barrier for that).
// The one register both sides write is DATA: the thread starts an idle transmitter with the TX interrupt
// masked in the NVIC, so exactly one side writes each byte.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "airec/hal/can_frame.hpp"
#include "airec/hal/can_port.hpp"
#include "airec/link/uart_carrier.hpp"
#include "cmsdk_uart.hpp"

namespace airec::board::mps2_an386 {

struct UartCanPortStats {
  std::uint32_t frames_sent = 0;
  std::uint32_t frames_refused = 0;  // send(): invalid frame, or no room in the TX ring
  std::uint32_t frames_received = 0;
  std::uint32_t rx_ring_drops = 0;  // bytes lost because the RX ring was full
  std::uint32_t rx_overruns = 0;    // bytes the UART itself lost (its one-byte buffer was not read in time)
  std::uint64_t bytes_sent = 0;
  std::uint64_t bytes_received = 0;
};

class UartCanPort {
 public:
  static constexpr std::size_t kTxRingBytes = 512;  // > 6 LeaderState records: a tick's frames always fit
  static constexpr std::size_t kRxRingBytes = 256;  // host commands are a few short frames per tick
  static_assert((kTxRingBytes & (kTxRingBytes - 1)) == 0 && (kRxRingBytes & (kRxRingBytes - 1)) == 0);

  constexpr UartCanPort(std::uintptr_t uart_base, int rx_irq, int tx_irq)
      : uart_(uart_base), rx_irq_(rx_irq), tx_irq_(tx_irq) {}

  // After the UART's init(): enables its RX and TX interrupts and their NVIC lines at the lowest priority.
  void start();

  // hal::CanPort. Never blocks. A received frame is stamped with the board's SysTick clock (board().clock)
  // when its last carrier byte is decoded, in thread mode.
  bool send(const hal::CanFrame& frame);
  bool receive(hal::ReceivedCanFrame& out);

  // ISR context: the UART's RX and TX interrupt handlers.
  void ISR_rx();
  void ISR_tx();

  const UartCanPortStats& stats() const { return stats_; }
  const link::CarrierStats& carrier_stats() const { return carrier_.stats(); }
  std::size_t tx_ring_bytes_used() const;

 private:
  void start_transmitter();

  CmsdkUart uart_;
  int rx_irq_;
  int tx_irq_;
  std::array<std::uint8_t, kTxRingBytes> tx_ring_{};
  std::array<std::uint8_t, kRxRingBytes> rx_ring_{};
  // Free-running indices (wrap at 2^32; the ring sizes divide it).
  volatile std::uint32_t tx_head_ = 0;  // thread writes
  volatile std::uint32_t tx_tail_ = 0;  // ISR writes
  volatile bool tx_active_ = false;     // a byte is in the UART and its TX interrupt will follow
  volatile std::uint32_t rx_head_ = 0;  // ISR writes
  volatile std::uint32_t rx_tail_ = 0;  // thread writes
  volatile std::uint32_t isr_rx_ring_drops_ = 0;
  volatile std::uint32_t isr_rx_overruns_ = 0;
  volatile std::uint32_t isr_bytes_received_ = 0;
  link::CarrierReceiver carrier_{};
  UartCanPortStats stats_{};
};

static_assert(hal::CanPort<UartCanPort>);

// The board's host link port on UART1 (static storage; its interrupt handlers are in uart_can_port.cpp).
UartCanPort& host_link_port();

}  // namespace airec::board::mps2_an386
