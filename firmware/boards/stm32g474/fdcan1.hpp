// The host link's CAN FD controller: FDCAN1 (RM0440 §44), polled, one TX FIFO and one RX FIFO path, frames as
// hal::CanFrame (classic or FD, standard or extended identifiers). A hal::CanPort: firmware/app/host_link.hpp
// runs on it as it runs on sim_hal's in-memory bus.
//
// Bit timing (2026-12-12), kernel clock 170 MHz (PLLQ, clock_tree.hpp), prescaler 1 in both phases, so one
// time quantum is one kernel clock (CiA 601-3 recommends the same, low prescaler for both phases):
//   nominal 1 Mbit/s: 170 tq = 1 sync + 135 (NTSEG1) + 34 (NTSEG2), sample point 80.0 %, SJW 34 tq;
//   data    5 Mbit/s:  34 tq = 1 sync +  26 (DTSEG1) +  7 (DTSEG2), sample point 79.4 %, SJW 7 tq,
//   transmitter delay compensation on, secondary sample point at 27 kernel clocks (the data sample point).
// The clock must come from the crystal: a CAN FD node at 5 Mbit/s needs better than HSI16's ±1 %.
//
// Message RAM (RM0440 §44.3, fixed layout per instance, 0x350 bytes from 0x4000A400 for FDCAN1): 28 standard
// filters, 8 extended filters, RX FIFO 0 and RX FIFO 1 with 3 elements each, a 3-element TX event FIFO and 3
// TX buffers; an RX/TX element is 18 words (2 header words + 64 data bytes). This driver uses no filter
// elements: the global filter accepts every standard-identifier data frame into RX FIFO 0 and rejects
// extended and remote frames (the host link uses 11-bit identifiers, common/link). TX buffers run as a FIFO
// (TXBC.TFQM = 0); the TX event FIFO is not used.
#pragma once

#include <cstdint>

#include "airec/hal/can_frame.hpp"
#include "airec/hal/can_port.hpp"
#include "systick_clock.hpp"

namespace airec::board::stm32g474 {

enum class CanSendStatus : std::uint8_t {
  kOk = 0,
  kTxFifoFull,  // all 3 TX buffers still pending (the bus is busy or nobody acknowledges)
  kBadFrame,    // a length CAN cannot carry, an identifier out of range, or FD options on a classic frame
  kBusOff,
};

struct Fdcan1Stats {
  std::uint32_t frames_sent = 0;
  std::uint32_t tx_fifo_full = 0;
  std::uint32_t bad_frames = 0;
  std::uint32_t sends_while_bus_off = 0;
  std::uint32_t frames_received = 0;
  std::uint32_t rx_fifo_lost = 0;  // times RX FIFO 0 was full and a frame was dropped (RXF0S.RF0L)
  std::uint32_t bus_off_events = 0;
};

class Fdcan1 {
 public:
  static constexpr std::uint32_t kNominalBitRate = 1'000'000;
  static constexpr std::uint32_t kDataBitRate = 5'000'000;

  // clock: stamps received frames (the board's SysTick clock, the application's time base).
  constexpr explicit Fdcan1(const SysTickClock& clock) : clock_(clock) {}
  Fdcan1(const Fdcan1&) = delete;
  Fdcan1& operator=(const Fdcan1&) = delete;

  // Configures FDCAN1 (kernel clock and pins are the board's: board_init), clears its message RAM and joins
  // the bus. Returns false if the controller did not enter or leave its initialisation mode.
  bool init();

  // Queues a frame in the TX FIFO, saying why not if it cannot.
  CanSendStatus try_send(const hal::CanFrame& frame);
  // hal::CanPort: false if the frame was not queued (try_send's reason is in the statistics).
  bool send(const hal::CanFrame& frame) { return try_send(frame) == CanSendStatus::kOk; }
  // hal::CanPort: the oldest frame of RX FIFO 0, if any (false: the FIFO is empty), stamped with the SysTick
  // clock when it is taken from the FIFO (the controller's own timestamp counter is not used: it would be a
  // second time base). Never waits.
  bool receive(hal::ReceivedCanFrame& out);

  bool bus_off() const;
  // After bus-off the controller sits in initialisation mode; this clears INIT so that it rejoins after it
  // has seen 129 occurrences of 11 consecutive recessive bits (RM0440 §44.3, bus-off recovery).
  void recover_from_bus_off();

  const Fdcan1Stats& stats() const { return stats_; }

 private:
  const SysTickClock& clock_;
  Fdcan1Stats stats_{};
};

static_assert(airec::hal::CanPort<Fdcan1>);

// CAN FD's length codes (ISO 11898-1): DLC 0..8 are 0..8 bytes, 9..15 are 12, 16, 20, 24, 32, 48, 64 bytes.
std::uint8_t can_dlc_to_length(std::uint8_t dlc);
// The DLC for a valid length (hal::is_valid_length); 0xFF for any other.
std::uint8_t can_length_to_dlc(std::uint8_t length_bytes);

}  // namespace airec::board::stm32g474
