// What the bridge knows of a CAN (FD) interface besides hal::CanPort's send/receive: the controller's error
// state, its counters, and the bridge's clocks. The interfaces themselves (SocketCAN, slcan, the UART
// carrier, sim_hal's in-memory bus, the simulated and Dynamixel followers) are hal::CanPort backends, seen
// through AnyCanPort (any_can_port.hpp).
#pragma once

#include <cstdint>
#include <string>

#include "airec/hal/can_frame.hpp"
#include "airec/hal/can_port.hpp"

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

// The bridge names the hal's received frame as before.
using ReceivedCanFrame = hal::ReceivedCanFrame;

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

}  // namespace airec::host::bridge
