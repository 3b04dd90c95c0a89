// A hal::CanPort over an slcan serial adapter (see slcan_codec.hpp for the dialects): CANable / CANable 2.0,
// candleLight boards with slcan firmware, USBtin, Lawicel CANUSB. The bridge uses it where SocketCAN is not
// available or wanted (no slcand/kernel module needed); it talks to the tty directly.
//
// open() runs the Lawicel start sequence and checks each reply; send()/receive() are non-blocking and do not
// allocate: a frame is encoded into a fixed buffer and written with one write(2); receive() reads whatever
// the tty holds into a fixed buffer and decodes it. Remote frames are counted (remote_frames()), not
// returned.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "bridge/can_channel.hpp"
#include "bridge/slcan_codec.hpp"

namespace airec::host::bridge {

struct SlcanOptions {
  std::string name = "slcan0";         // as logs show the interface
  std::uint32_t serial_baud = 115200;  // UART adapters need the firmware's rate; USB CDC ones ignore it
  std::uint32_t bitrate_kbit = 500;    // nominal rate: 10, 20, 50, 100, 125, 250, 500, 800, 1000 (S0..S8)
  bool fd = false;                     // CAN FD (CANable 2.0 firmware): also sends the data rate (Y command)
  std::uint32_t data_bitrate_kbit =
      2000;                    // with fd: 500, 1000, 2000, 4000, 5000, 8000 (Y0, Y1, Y2, Y4, Y5, Y8)
  int reply_timeout_ms = 300;  // per command of the start sequence
};

// The S/Y command digit for a rate, or -1 when slcan cannot set it (without custom bit timing).
int slcan_bitrate_code(std::uint32_t bitrate_kbit);
int slcan_data_bitrate_code(std::uint32_t data_bitrate_kbit);

class SlcanChannel {
 public:
  SlcanChannel(const SlcanChannel&) = delete;
  SlcanChannel& operator=(const SlcanChannel&) = delete;
  SlcanChannel() = default;
  // open() in one step.
  SlcanChannel(const std::string& device, const SlcanOptions& options) { open(device, options); }
  ~SlcanChannel() { close(); }

  // Sends C (close, in case the adapter was left open), the bit rate (S, and Y with fd), then O (open), each
  // answered by ACK within reply_timeout_ms. Throws std::runtime_error naming the device and what went wrong:
  // a rate slcan cannot set, no such device, no reply ("is this an slcan adapter?"), a NACK. Not real-time.
  void open(const std::string& device, const SlcanOptions& options);
  // Sends C and closes the tty; bus_state() is kStopped afterwards. Idempotent.
  void close();
  bool is_open() const { return fd_ >= 0; }

  const std::string& name() const { return name_; }
  bool send(const hal::CanFrame& frame);
  bool receive(ReceivedCanFrame& out);
  int readable_fd() const { return fd_; }
  CanBusState bus_state() const { return fd_ >= 0 ? state_ : CanBusState::kStopped; }
  const CanChannelCounters& counters() const { return counters_; }

  // Asks for the status flags (F); the reply updates bus_state() in a later receive(). Non-blocking; false
  // if it could not be written. Lawicel adapters answer it; CANable 1.0 firmware does not (state stays
  // error-active).
  bool request_status();
  std::uint64_t remote_frames() const { return remote_frames_; }
  std::uint64_t nacks() const { return nacks_; }  // NACKs after open (a refused frame: also in tx_dropped)
  std::uint8_t last_status_flags() const { return status_flags_; }

 private:
  void apply(const SlcanEvent& e);
  bool flush_pending_tx();
  bool write_line(const char* line, std::size_t size);
  bool fill_rx();  // one read(2); false when nothing came
  // The start sequence: writes `command` and waits for its ACK; throws with `what` on NACK or timeout.
  void command_or_throw(const std::string& command, const std::string& what, bool nack_is_ok);
  // The adapter's next ACK or NACK (other lines skipped); kNone when none came by deadline_ms
  // (CLOCK_MONOTONIC). Throws if the device hangs up while waiting for the reply to `what`.
  SlcanEventKind next_reply(std::uint64_t deadline_ms, const std::string& what);

  std::string name_ = "slcan0";
  std::string device_;
  int fd_ = -1;
  int reply_timeout_ms_ = 300;
  CanBusState state_ = CanBusState::kStopped;
  CanChannelCounters counters_{};
  std::uint64_t remote_frames_ = 0;
  std::uint64_t nacks_ = 0;
  std::uint8_t status_flags_ = 0;
  SlcanDecoder decoder_;
  std::array<std::uint8_t, 1024> rx_{};
  std::size_t rx_length_ = 0;
  std::size_t rx_position_ = 0;
  std::uint64_t rx_time_ns_ = 0;  // monotonic_now_ns() of the read that brought rx_
  // A line the tty took only part of: the rest goes first, or the adapter would see a corrupt line.
  std::array<char, kSlcanMaxLineBytes> tx_pending_{};
  std::size_t tx_pending_length_ = 0;
};

static_assert(hal::CanPort<SlcanChannel>);

}  // namespace airec::host::bridge
