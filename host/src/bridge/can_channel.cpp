#include "bridge/can_channel.hpp"

namespace airec::host::bridge {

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
