// A half-duplex servo bus (Dynamixel TTL/RS-485): one side talks at a time. send() puts the bytes on the line
// and returns once the last one has left (the line then turns around to listen); receive() collects the bytes
// that arrive, until the buffer is full or the deadline passes. Deadlines are in the ns of the system's
// hal::MonotonicClock, so the same loop code runs on a UART (firmware), a termios serial port (host) and the
// simulated bus (sim_hal), where wire time and return delays advance virtual time.
//
// The promises in full (a past deadline, a silent peer, late bytes, echo, failure) are the ServoBus contract:
// tests/hal_contract/servo_bus_contract.hpp, run on every backend the host can run (docs/dynamixel.md).
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

namespace airec::hal {

template <typename B>
concept ServoBus = requires(B& bus, std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx,
                            std::uint64_t deadline_ns) {
  // false if the bytes could not be sent (transmitter fault); nothing is then expected back.
  { bus.send(tx) } -> std::same_as<bool>;
  // The number of bytes written to rx: rx.size() unless the deadline passed first.
  { bus.receive(rx, deadline_ns) } -> std::same_as<std::size_t>;
  { bus.baud_rate() } -> std::convertible_to<std::uint32_t>;
};

}  // namespace airec::hal
