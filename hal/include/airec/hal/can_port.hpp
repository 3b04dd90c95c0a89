// A CAN (FD) port: send a frame, take a received one with its receive time, never waiting. The one CAN seam
// of the project: the STM32G474's FDCAN1, the emulated board's UART carrier (and its host side), SocketCAN
// and slcan on the host, and sim_hal's in-memory bus satisfy it, each with a static_assert next to its
// definition; the bridge's run-time polymorphism is a thin adapter over it
// (host/src/bridge/any_can_port.hpp).
//
// What every backend promises (tests/hal_contract/can_port_contract.hpp checks each one against this list;
// where a backend cannot keep a promise the suite says so with an explicit trait):
//   - send(frame) never blocks. true: the frame is queued to go on the bus whole. false: it was not
//     (an invalid frame, see hal::is_valid_frame; the transmit side full; the port closed, stopped or
//     bus-off); a refusal is counted by the backend, never silent.
//   - receive(out) never blocks. true: `out` holds one complete frame as it was sent. false: nothing is
//     waiting (or the port is closed).
//   - Order: frames from one sender are received in the order it sent them.
//   - Stamps: rx_time_ns is on the backend's monotonic clock (host: CLOCK_MONOTONIC, the bridge's
//     monotonic_now_ns(); MCU: the board's SysTick clock; sim: the bus's clock), not after the receive()
//     that returned it, and non-decreasing from one receive() to the next on the same port.
//   - Full: a receive side that has no room drops the newest frame and counts it (as a controller's full
//     RX FIFO does); a transmit side that has no room refuses the send.
//   - Closed or stopped: send() refuses, receive() returns false.
#pragma once

#include <concepts>

#include "airec/hal/can_frame.hpp"

namespace airec::hal {

template <typename P>
concept CanPort = requires(P& port, const CanFrame& out, ReceivedCanFrame& in) {
  { port.send(out) } -> std::same_as<bool>;
  { port.receive(in) } -> std::same_as<bool>;
};

}  // namespace airec::hal
