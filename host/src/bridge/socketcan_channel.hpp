// The SocketCAN backend of hal::CanPort: a CAN_RAW socket on one Linux CAN interface (can0, vcan0, ...).
// Every Linux CAN header and system call of the project lives in this adapter (socketcan_channel.cpp); the
// pure parts (frame conversion, filter conversion, error-frame decoding) are free functions here so that they
// are tested on machines whose kernel has no CAN. Real sockets are exercised in the VM tests
// (docs/vm-tests.md).
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <time.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bridge/can_channel.hpp"

namespace airec::host::bridge {

// One receive filter: a frame is received when (frame id & mask) == (id & mask) and its format (standard or
// extended) matches. RTR frames never match (hal::CanFrame cannot carry them).
struct CanReceiveFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

// Error classes the socket subscribes to by default: what changes the bus state or says the bus is unhealthy.
// CAN_ERR_BUSERROR is included because a controller that reports bus errors is the first sign of a cabling or
// termination fault; it can flood, but error frames never reach the bridge's pipeline (receive() consumes
// them).
inline constexpr std::uint32_t kDefaultCanErrorMask =
    CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED | CAN_ERR_BUSERROR | CAN_ERR_PROT;

struct SocketCanOptions {
  bool fd = true;                         // CAN_RAW_FD_FRAMES; the interface's MTU must be 72 (CANFD_MTU)
  std::vector<CanReceiveFilter> filters;  // empty: receive every frame
  std::uint32_t error_mask = kDefaultCanErrorMask;  // CAN_ERR_* classes delivered as error frames
  bool receive_own_messages = false;                // CAN_RAW_RECV_OWN_MSGS: frames this socket sent
  int receive_buffer_bytes = 0;                     // SO_RCVBUF(FORCE); 0 keeps the kernel's default
  bool kernel_timestamps = true;                    // SO_TIMESTAMPNS; false: rx_time_ns is read at receive()
};

// hal::CanFrame -> the bytes to write on a CAN_RAW socket. Returns CAN_MTU (classic, laid out as struct
// can_frame inside `out`), CANFD_MTU (FD), or 0 when the frame is not valid (id out of range, a length CAN or
// CAN FD cannot carry, BRS on a classic frame): such a frame is refused, never sent truncated.
std::size_t encode_socketcan_frame(const hal::CanFrame& in, canfd_frame& out);
// The classic-only form: false for an FD frame or an invalid one.
bool encode_socketcan_frame(const hal::CanFrame& in, can_frame& out);

// The bytes read from a CAN_RAW socket -> hal::CanFrame. `size_bytes` is what read()/recvmsg() returned:
// CAN_MTU for a classic frame, CANFD_MTU for an FD frame. False for anything else, for an invalid length, for
// an RTR frame (not representable) or an error frame (see apply_error_frame).
bool decode_socketcan_frame(const canfd_frame& in, std::size_t size_bytes, hal::CanFrame& out);
bool decode_socketcan_frame(const can_frame& in, hal::CanFrame& out);

can_filter to_can_filter(const CanReceiveFilter& filter);

// Folds one error frame (can_id has CAN_ERR_FLAG) into the bus state and the counters: every one counts in
// error_frames; CAN_ERR_CRTL's warning/passive/active bits set the fault-confinement state; CAN_ERR_BUSOFF
// enters kBusOff (counted in bus_off_events) and stays there until CAN_ERR_RESTARTED (counted in restarts) or
// a controller report of error-active; a controller RX overflow counts one frame in rx_dropped.
void apply_error_frame(const can_frame& error_frame, CanBusState& state, CanChannelCounters& counters);

class SocketCanChannel {
 public:
  SocketCanChannel(const SocketCanChannel&) = delete;
  SocketCanChannel& operator=(const SocketCanChannel&) = delete;
  // Opens and configures a CAN_RAW socket bound to `ifname`. Throws std::runtime_error naming the interface,
  // the system error and what to do about it (no CAN in the kernel, no such interface, interface down, not a
  // CAN interface, FD requested on a classic interface).
  static std::unique_ptr<SocketCanChannel> open(const std::string& ifname, const SocketCanOptions& options);
  ~SocketCanChannel();
  // Closes the socket: afterwards send() refuses, receive() returns false, bus_state() is kStopped.
  // Idempotent.
  void close();

  const std::string& name() const { return name_; }
  bool send(const hal::CanFrame& frame);
  bool receive(ReceivedCanFrame& out);
  int readable_fd() const { return socket_fd_; }
  CanBusState bus_state() const { return bus_state_; }
  const CanChannelCounters& counters() const { return counters_; }

 private:
  SocketCanChannel(std::string name, int socket_fd, bool fd_enabled, bool kernel_timestamps);

  std::string name_;
  int socket_fd_ = -1;
  bool fd_enabled_ = false;
  bool kernel_timestamps_ = true;
  CanBusState bus_state_ = CanBusState::kErrorActive;
  CanChannelCounters counters_{};
  // SO_RXQ_OVFL reports the socket's cumulative drop count; the last value seen turns it into increments.
  std::uint32_t last_socket_drops_ = 0;
  // The kernel stamps are CLOCK_REALTIME: converted with wall - monotonic read as a pair at most every
  // kStampOffsetRefresh_ns of stamps (and at once when the stamps step back or jump), not per frame: under
  // QEMU's emulation a clock read costs tens of microseconds, and two per frame made the bridge fall behind
  // (2026-12-17).
  bool have_stamp_offset_ = false;
  std::uint64_t stamp_offset_at_ns_ = 0;  // the kernel stamp when the pair was read
  std::uint64_t wall_minus_monotonic_ns_ = 0;

  // Preallocated buffers for send()/receive() (the real-time path allocates nothing).
  canfd_frame tx_frame_{};
  canfd_frame rx_frame_{};
  alignas(
      cmsghdr) unsigned char rx_control_[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))]{};
};

static_assert(hal::CanPort<SocketCanChannel>);

}  // namespace airec::host::bridge
