// The host's side of the UART carrier (common/link/uart_carrier.hpp): a hal::CanPort over a byte stream that
// carries CAN frames as COBS records, the link the emulated board (QEMU's mps2-an386, whose UART1 is a
// chardev socket) or any serial host link speaks. The descriptor is a tty or pty (open_tty: raw mode,
// non-blocking) or any stream socket the caller connected (adopt).
//
// send() encodes the frame and writes it with one write(2); what the descriptor did not take goes first on
// the next send (a partial record would corrupt the stream), and while it waits send() refuses (tx_dropped).
// receive() decodes what the descriptor holds into frames, stamped with monotonic_now_ns() of the read that
// brought their last byte (there is no kernel stamp for a stream). Records the decoder rejects (bad COBS,
// CRC, length) are counted in malformed. Nothing allocates after open.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "airec/hal/can_port.hpp"
#include "airec/link/uart_carrier.hpp"
#include "bridge/can_channel.hpp"

namespace airec::host::bridge {

class UartCarrierPort {
 public:
  // Opens `device` (a tty or pty) raw and non-blocking at `baud` (a pty ignores it). Throws
  // std::runtime_error naming the device and the system error.
  static std::unique_ptr<UartCarrierPort> open_tty(const std::string& device, std::uint32_t baud,
                                                   std::string name = "uart0");
  // Takes ownership of a connected stream descriptor (made non-blocking here).
  static std::unique_ptr<UartCarrierPort> adopt(int fd, std::string name = "uart0");
  UartCarrierPort(const UartCarrierPort&) = delete;
  UartCarrierPort& operator=(const UartCarrierPort&) = delete;
  ~UartCarrierPort() { close(); }

  bool send(const hal::CanFrame& frame);
  bool receive(hal::ReceivedCanFrame& out);
  // Closes the descriptor; afterwards send() refuses and receive() returns false. Idempotent.
  void close();
  bool is_open() const { return fd_ >= 0; }

  const std::string& name() const { return name_; }
  int readable_fd() const { return fd_; }
  CanBusState bus_state() const { return fd_ >= 0 ? state_ : CanBusState::kStopped; }
  const CanChannelCounters& counters() const { return counters_; }
  const link::CarrierStats& carrier_stats() const { return decoder_.stats(); }

 private:
  UartCarrierPort(int fd, std::string name, bool zero_read_is_hangup)
      : name_(std::move(name)), fd_(fd), zero_read_is_hangup_(zero_read_is_hangup) {}
  bool flush_pending_tx();

  std::string name_;
  int fd_ = -1;
  bool zero_read_is_hangup_ = false;
  CanBusState state_ = CanBusState::kErrorActive;
  CanChannelCounters counters_{};
  link::CarrierReceiver decoder_{};
  std::array<std::uint8_t, 1024> rx_{};
  std::size_t rx_length_ = 0;
  std::size_t rx_position_ = 0;
  std::uint64_t rx_time_ns_ = 0;
  std::array<std::uint8_t, link::kCarrierFrameMaxBytes> tx_pending_{};
  std::size_t tx_pending_length_ = 0;
};

static_assert(hal::CanPort<UartCarrierPort>);

}  // namespace airec::host::bridge
