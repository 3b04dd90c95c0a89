#include "dxl/servo_transport.hpp"

#include <chrono>
#include <thread>

namespace airec::host {

bool SerialServoTransport::open(const std::string& device, std::uint32_t baud, std::string& error) {
  device_ = device;
  if (!port_.open(device, baud)) {
    error = port_.error();
    return false;
  }
  return true;
}

bool SerialServoTransport::send(std::span<const std::uint8_t> request) {
  // Whatever a timed-out reply left behind would be taken for the next one's start.
  port_.flush_input();
  return port_.send(request);
}

std::size_t SerialServoTransport::receive(std::span<std::uint8_t> buffer, std::uint64_t deadline_ns) {
  return port_.receive(buffer, deadline_ns);
}

void SerialServoTransport::sleep_ns(std::uint64_t duration_ns) {
  std::this_thread::sleep_for(std::chrono::nanoseconds(duration_ns));
}

std::string SerialServoTransport::description() const {
  return "serial " + device_ + " at " + std::to_string(port_.baud_rate()) + " bps";
}

}  // namespace airec::host
