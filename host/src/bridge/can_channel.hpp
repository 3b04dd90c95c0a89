// One CAN (FD) interface as the bridge sees it: SocketCAN (socketcan_channel), an slcan serial adapter
// (slcan_channel), the in-memory bus of sim_hal, or a log being replayed. Every backend gives the same thing:
// non-blocking send and receive, a receive timestamp per frame, the controller's error state, counters.
// The bridge's real-time loop calls send()/receive() only; everything that may allocate or block (opening,
// configuring) happens before the loop starts.
#pragma once

#include <cstdint>
#include <string>

#include "airec/hal/can_frame.hpp"

namespace airec::host::bridge {

// The controller's fault-confinement state (ISO 11898-1), as error frames or the adapter report it.
enum class CanBusState : std::uint8_t {
  kErrorActive,   // normal
  kErrorWarning,  // an error counter passed 96
  kErrorPassive,  // an error counter passed 127: the node no longer sends active error flags
  kBusOff,        // TEC passed 255: the controller left the bus until it is restarted
  kStopped,       // the interface is down or the adapter closed
};
const char* to_string(CanBusState s);

// The bridge's one control time base (decision D1 of issue 9): CLOCK_MONOTONIC in nanoseconds. Receive
// stamps, the loop's now and everything the pipeline is fed are on it; it never steps (date -s, NTP, a
// suspend), so a wall-clock step can neither freeze the bridge's time nor make it jump. HostClock (the
// Dynamixel follower's clock) reads this same function.
std::uint64_t monotonic_now_ns();
// CLOCK_REALTIME in nanoseconds: for what a person reads (the log's times, bridge_loop.hpp), never for
// control.
std::uint64_t wall_now_ns();

// A kernel receive stamp (SO_TIMESTAMPNS is CLOCK_REALTIME) on the monotonic clock, given both clocks read at
// receive(): stamp - (wall - monotonic). The wall clock may have stepped between the stamp and the reads, so
// the result is kept only when it is plausible: not after monotonic_at_receive_ns and at most max_age_ns
// before it; otherwise (or for a zero stamp) the time of the receive itself is returned. A step of s seconds
// therefore misplaces at most the frames already queued when it happened, by at most min(s, max_age_ns).
std::uint64_t realtime_stamp_to_monotonic(std::uint64_t stamp_realtime_ns, std::uint64_t wall_at_receive_ns,
                                          std::uint64_t monotonic_at_receive_ns, std::uint64_t max_age_ns);

struct ReceivedCanFrame {
  hal::CanFrame frame{};
  std::uint64_t rx_time_ns =
      0;  // receive time on monotonic_now_ns()'s clock (kernel stamp converted, or read at receive)
};

struct CanChannelCounters {
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_dropped = 0;  // send() refused: TX queue full, bus off, interface down
  std::uint64_t rx_dropped = 0;  // frames the kernel or the adapter reported lost (socket overflow, FIFO)
  std::uint64_t error_frames = 0;
  std::uint64_t bus_off_events = 0;
  std::uint64_t restarts = 0;   // controller restarts after bus-off
  std::uint64_t malformed = 0;  // received bytes that were not a frame (slcan lines, truncated reads)
};

class CanChannel {
 public:
  CanChannel() = default;
  CanChannel(const CanChannel&) = delete;
  CanChannel& operator=(const CanChannel&) = delete;
  virtual ~CanChannel() = default;

  virtual const std::string& name() const = 0;  // the interface name as logs show it ("can0", "slcan0")
  // False when the frame was not queued (counted in tx_dropped). Never blocks.
  virtual bool send(const hal::CanFrame& frame) = 0;
  // False when nothing is waiting. Never blocks. Error frames are consumed here (they update bus_state()
  // and the counters) and are not returned.
  virtual bool receive(ReceivedCanFrame& out) = 0;
  // A file descriptor that becomes readable when receive() may return a frame (epoll), or -1 if the
  // backend has none (in-memory bus, replay): the loop then polls.
  virtual int readable_fd() const { return -1; }
  virtual CanBusState bus_state() const = 0;
  virtual const CanChannelCounters& counters() const = 0;
};

}  // namespace airec::host::bridge
