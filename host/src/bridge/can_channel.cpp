#include "bridge/can_channel.hpp"

#include <ctime>

namespace airec::host::bridge {
namespace {
std::uint64_t read_clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}
}  // namespace

std::uint64_t monotonic_now_ns() {
  return read_clock_ns(CLOCK_MONOTONIC);
}

std::uint64_t wall_now_ns() {
  return read_clock_ns(CLOCK_REALTIME);
}

std::uint64_t realtime_stamp_to_monotonic(std::uint64_t stamp_realtime_ns, std::uint64_t wall_at_receive_ns,
                                          std::uint64_t monotonic_at_receive_ns, std::uint64_t max_age_ns) {
  if (stamp_realtime_ns == 0) return monotonic_at_receive_ns;
  // The stamp's age on the wall clock; the same age on the monotonic clock unless the wall clock stepped.
  if (stamp_realtime_ns > wall_at_receive_ns) return monotonic_at_receive_ns;  // in the future: stepped back
  const std::uint64_t age_ns = wall_at_receive_ns - stamp_realtime_ns;
  if (age_ns > max_age_ns || age_ns > monotonic_at_receive_ns) return monotonic_at_receive_ns;
  return monotonic_at_receive_ns - age_ns;
}

const char* to_string(CanBusState s) {
  switch (s) {
    case CanBusState::kErrorActive:
      return "error-active";
    case CanBusState::kErrorWarning:
      return "error-warning";
    case CanBusState::kErrorPassive:
      return "error-passive";
    case CanBusState::kBusOff:
      return "bus-off";
    case CanBusState::kStopped:
      return "stopped";
  }
  return "?";
}

}  // namespace airec::host::bridge
