// The safe state's word to the servos: Torque Enable 0 on every servo that still answers. Goal Current 0
// (what LeaderApp writes in the safe state) leaves the motor energised in current mode and relies on the loop
// writing it; torque off makes a servo limp on its own, and a servo left in another operating mode by a
// previous run (position mode would hold a position) limp too.
//
// First a broadcast Write (no servo answers a broadcast), which reaches every servo on the bus whatever its
// ID: in the safe state the calibration that names the IDs may be the thing that is broken. Then, for each ID
// we expect, a Write with its status reply, so the caller learns which servos confirmed. Bounded: one reply
// timeout per ID.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "airec/dxl/control_table.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/hal/clock.hpp"
#include "airec/hal/servo_bus.hpp"

namespace airec::firmware {

// Returns bit i set for each ids[i] that confirmed Torque Enable 0 with an error-free status (at most 16).
template <hal::ServoBus Bus, hal::MonotonicClock Clock>
std::uint16_t torque_off_servos(Bus& bus, Clock& clock, std::span<const std::uint8_t> ids,
                                std::uint32_t reply_timeout_ns) {
  std::array<std::uint8_t, 16> tx{};
  const std::array<std::uint8_t, 1> zero{0};
  const dxl::EncodeResult all =
      dxl::encode_write(dxl::kBroadcastId, dxl::xm::kTorqueEnable.address, zero, tx);
  if (all.ok()) (void)bus.send(std::span<const std::uint8_t>(tx.data(), all.size_bytes));
  std::uint16_t confirmed = 0;
  dxl::Receiver rx;
  std::array<std::uint8_t, 16> params{};
  for (std::size_t i = 0; i < ids.size() && i < 16; ++i) {
    const dxl::EncodeResult e = dxl::encode_write(ids[i], dxl::xm::kTorqueEnable.address, zero, tx);
    if (!e.ok()) continue;
    rx.reset();
    if (!bus.send(std::span<const std::uint8_t>(tx.data(), e.size_bytes))) continue;
    const std::uint64_t deadline = clock.now_ns() + reply_timeout_ns;
    std::array<std::uint8_t, 1> byte{};
    bool done = false;
    while (!done && bus.receive(byte, deadline) == 1) {
      for (dxl::RxEvent ev = rx.push_byte(byte[0]); ev != dxl::RxEvent::kNone && !done; ev = rx.poll()) {
        dxl::StatusPacket status;
        if (ev != dxl::RxEvent::kPacketReady ||
            dxl::decode_status(rx.packet(), params, status, dxl::CrcCheck::kAlreadyVerified) !=
                dxl::Result::kOk ||
            status.id != ids[i])
          continue;
        done = true;
        if (dxl::error_number(status.error) == dxl::ErrorNumber::kNone)
          confirmed = static_cast<std::uint16_t>(confirmed | (1u << i));
      }
    }
  }
  return confirmed;
}

}  // namespace airec::firmware
