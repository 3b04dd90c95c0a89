// One servo bus as a tool that is not on a real-time path sees it (`airec calib capture`): send a request's
// bytes, take the reply bytes that arrive before a deadline, wait. The same code then writes the same bytes
// to a real adapter in real time (SerialServoTransport) and to the simulated servos in virtual time
// (ServoChainTransport, host/src/sim/servo_chain_transport.hpp), so a test runs faster than real time.
// TransportBus and TransportClock wrap a transport as hal::ServoBus and hal::MonotonicClock, for the
// project's Dynamixel code (dxl::ArmBus, dxl::ServoConfigurator). Virtual dispatch once per packet: coarse,
// as the style allows at host boundaries.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "airec/hal/clock.hpp"
#include "airec/hal/servo_bus.hpp"
#include "dxl/serial_port.hpp"

namespace airec::host {

class ServoTransport {
 public:
  virtual ~ServoTransport() = default;
  // false if the bytes could not be sent.
  virtual bool send(std::span<const std::uint8_t> request) = 0;
  // Reply bytes into buffer until it is full or the deadline (now_ns() time) passes; returns the count.
  virtual std::size_t receive(std::span<std::uint8_t> buffer, std::uint64_t deadline_ns) = 0;
  virtual std::uint64_t now_ns() = 0;
  virtual void sleep_ns(std::uint64_t duration_ns) = 0;
  virtual std::uint32_t baud_rate() const = 0;
  // For the CSV's provenance and messages: "serial /dev/ttyUSB0 at 4000000 bps", "sim leader ...".
  virtual std::string description() const = 0;
};

struct TransportBus {
  ServoTransport& transport;
  bool send(std::span<const std::uint8_t> tx) { return transport.send(tx); }
  std::size_t receive(std::span<std::uint8_t> rx, std::uint64_t deadline_ns) {
    return transport.receive(rx, deadline_ns);
  }
  std::uint32_t baud_rate() const { return transport.baud_rate(); }
};
static_assert(hal::ServoBus<TransportBus>);

struct TransportClock {
  ServoTransport& transport;
  std::uint64_t now_ns() { return transport.now_ns(); }
};
static_assert(hal::MonotonicClock<TransportClock>);

// A real adapter (U2D2, ...) on a serial port, CLOCK_MONOTONIC, real sleeps.
class SerialServoTransport final : public ServoTransport {
 public:
  // false with error set (naming the device and the reason).
  bool open(const std::string& device, std::uint32_t baud, std::string& error);
  bool send(std::span<const std::uint8_t> request) override;
  std::size_t receive(std::span<std::uint8_t> buffer, std::uint64_t deadline_ns) override;
  std::uint64_t now_ns() override { return clock_.now_ns(); }
  void sleep_ns(std::uint64_t duration_ns) override;
  std::uint32_t baud_rate() const override { return port_.baud_rate(); }
  std::string description() const override;

 private:
  SerialPort port_;
  HostClock clock_;
  std::string device_;
};

}  // namespace airec::host
