// Bringing one servo into the state the leader loop needs, over the bus, each step confirmed by the servo's
// status reply: Ping (model check), torque off (EEPROM is writable only then), Return Delay Time, Operating
// Mode, Current Limit, for mode 5 the Position P Gain / Goal Position / Goal Current of servo-native SHC, Bus
// Watchdog (the servo stops on its own if the loop dies), torque on. Used by the firmware at boot and by the
// simulator; the same code on every bus.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "airec/dxl/control_table.hpp"
#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/hal/clock.hpp"
#include "airec/hal/servo_bus.hpp"

namespace airec::dxl {

struct ServoSetup {
  std::uint8_t id = 1;
  std::uint16_t expected_model = 0;  // 0: any
  std::uint8_t return_delay_2us = 0;
  xm::OperatingMode mode = xm::OperatingMode::kCurrent;
  std::uint16_t current_limit_lsb = 0;  // 0: leave the servo's
  std::uint8_t bus_watchdog_20ms = 5;   // 100 ms; 0 disables
  // Mode 5 (servo-native SHC) only.
  std::uint16_t position_p_gain = 0;
  std::int32_t goal_position_ticks = 0;
  std::int16_t goal_current_lsb = 0;
  bool torque_on = true;
};

enum class SetupStep : std::uint8_t {
  kNone,
  kPing,
  kModel,
  kTorqueOff,
  kReturnDelay,
  kOperatingMode,
  kCurrentLimit,
  kPositionGain,
  kGoalCurrent,
  kGoalPosition,
  kBusWatchdog,
  kTorqueOn
};

constexpr const char* to_string(SetupStep s) {
  switch (s) {
    case SetupStep::kNone:
      return "none";
    case SetupStep::kPing:
      return "ping";
    case SetupStep::kModel:
      return "model number";
    case SetupStep::kTorqueOff:
      return "torque off";
    case SetupStep::kReturnDelay:
      return "return delay time";
    case SetupStep::kOperatingMode:
      return "operating mode";
    case SetupStep::kCurrentLimit:
      return "current limit";
    case SetupStep::kPositionGain:
      return "position P gain";
    case SetupStep::kGoalCurrent:
      return "goal current";
    case SetupStep::kGoalPosition:
      return "goal position";
    case SetupStep::kBusWatchdog:
      return "bus watchdog";
    case SetupStep::kTorqueOn:
      return "torque on";
  }
  return "unknown";
}

struct SetupResult {
  bool ok = false;
  SetupStep failed_step = SetupStep::kNone;
  bool no_reply = false;         // the servo did not answer that step
  std::uint8_t servo_error = 0;  // or it answered with this ERR byte
  std::uint16_t model_number = 0;
};

template <hal::ServoBus Bus, hal::MonotonicClock Clock>
class ServoConfigurator {
 public:
  // reply_timeout_ns must cover the servo's Return Delay Time as it is before setup (factory: 500 us).
  ServoConfigurator(Bus& bus, Clock& clock, std::uint32_t reply_timeout_ns = 3'000'000)
      : bus_(bus), clock_(clock), timeout_ns_(reply_timeout_ns) {}

  SetupResult configure(const ServoSetup& s) {
    SetupResult r;
    std::array<std::uint8_t, 3> ping_reply{};
    if (!transact_ping(s.id, ping_reply, r)) return r;
    r.model_number = static_cast<std::uint16_t>(ping_reply[0] | (ping_reply[1] << 8));
    if (s.expected_model != 0 && r.model_number != s.expected_model)
      return fail(r, SetupStep::kModel, false, 0);
    if (!write(s.id, xm::kTorqueEnable, 0, SetupStep::kTorqueOff, r)) return r;
    if (!write(s.id, xm::kReturnDelayTime, s.return_delay_2us, SetupStep::kReturnDelay, r)) return r;
    // 0 before any goal value: it clears a watchdog that expired before (a servo whose bus went quiet while
    // it stayed powered), and only then does the servo accept goal values again; the Goal Current write below
    // would fail with a range error. After the Return Delay, so that its reply is already the fast one.
    if (!write(s.id, xm::kBusWatchdog, 0, SetupStep::kBusWatchdog, r)) return r;
    if (!write(s.id, xm::kOperatingMode, static_cast<std::uint32_t>(s.mode), SetupStep::kOperatingMode, r))
      return r;
    if (s.current_limit_lsb != 0 &&
        !write(s.id, xm::kCurrentLimit, s.current_limit_lsb, SetupStep::kCurrentLimit, r))
      return r;
    if (s.mode == xm::OperatingMode::kCurrentBasedPosition) {
      if (!write(s.id, xm::kPositionPGain, s.position_p_gain, SetupStep::kPositionGain, r)) return r;
      if (!write(s.id, xm::kGoalCurrent, static_cast<std::uint16_t>(s.goal_current_lsb),
                 SetupStep::kGoalCurrent, r))
        return r;
    } else {
      if (!write(s.id, xm::kGoalCurrent, 0, SetupStep::kGoalCurrent, r))
        return r;  // start limp, not at the limit
    }
    if (s.torque_on && !write(s.id, xm::kTorqueEnable, 1, SetupStep::kTorqueOn, r)) return r;
    if (s.mode == xm::OperatingMode::kCurrentBasedPosition &&
        !write(s.id, xm::kGoalPosition, static_cast<std::uint32_t>(s.goal_position_ticks),
               SetupStep::kGoalPosition, r))
      return r;
    if (s.bus_watchdog_20ms != 0 &&
        !write(s.id, xm::kBusWatchdog, s.bus_watchdog_20ms, SetupStep::kBusWatchdog, r))
      return r;
    r.ok = true;
    return r;
  }

 private:
  static SetupResult& fail(SetupResult& r, SetupStep step, bool no_reply, std::uint8_t error) {
    r.ok = false;
    r.failed_step = step;
    r.no_reply = no_reply;
    r.servo_error = error;
    return r;
  }

  // Sends a request and waits for the status of `id`; false (with r filled in) on silence or an error reply.
  bool exchange(std::span<const std::uint8_t> request, std::uint8_t id, SetupStep step, SetupResult& r,
                std::span<std::uint8_t> params_out) {
    rx_.reset();
    if (!bus_.send(request)) {
      fail(r, step, true, 0);
      return false;
    }
    const std::uint64_t deadline = clock_.now_ns() + timeout_ns_;
    std::array<std::uint8_t, 1> byte{};
    while (bus_.receive(byte, deadline) == 1) {
      for (RxEvent e = rx_.push_byte(byte[0]); e != RxEvent::kNone; e = rx_.poll()) {
        StatusPacket status;
        if (e != RxEvent::kPacketReady || decode_status(rx_.packet(), params_, status) != Result::kOk ||
            status.id != id)
          continue;
        if (error_number(status.error) != ErrorNumber::kNone) {
          fail(r, step, false, status.error);
          return false;
        }
        for (std::size_t i = 0; i < params_out.size() && i < status.params.size(); ++i)
          params_out[i] = status.params[i];
        return true;
      }
    }
    fail(r, step, true, 0);
    return false;
  }

  bool transact_ping(std::uint8_t id, std::span<std::uint8_t> reply, SetupResult& r) {
    const EncodeResult e = encode_ping(id, tx_);
    return e.ok() &&
           exchange(std::span<const std::uint8_t>(tx_.data(), e.size_bytes), id, SetupStep::kPing, r, reply);
  }

  bool write(std::uint8_t id, xm::Field field, std::uint32_t value, SetupStep step, SetupResult& r) {
    std::array<std::uint8_t, 4> data{};
    write_le(data, 0, field.size_bytes, value);
    const EncodeResult e =
        encode_write(id, field.address, std::span<const std::uint8_t>(data.data(), field.size_bytes), tx_);
    if (!e.ok()) {
      fail(r, step, false, 0);
      return false;
    }
    return exchange(std::span<const std::uint8_t>(tx_.data(), e.size_bytes), id, step, r, {});
  }

  Bus& bus_;
  Clock& clock_;
  std::uint32_t timeout_ns_;
  std::array<std::uint8_t, 32> tx_{};
  std::array<std::uint8_t, 64> params_{};
  Receiver rx_{};
};

}  // namespace airec::dxl
