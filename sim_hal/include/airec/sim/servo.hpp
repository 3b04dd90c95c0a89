// A simulated ROBOTIS Dynamixel XM430-W350 (model 1020) or XM540-W150 (model 1130): the control table as
// bytes with its EEPROM/RAM split and access rules, the instructions of Protocol 2.0 answered at the packet
// level, the current and position controllers of Operating Modes 0, 3, 4 and 5, Bus Watchdog, and the
// overload shutdown. What is and is not modelled, and every number chosen here, is in docs/sim_hal.md
// ("Simulated servos").
//
// Two sides:
//   - the bus side (servo_bus.hpp): hear() takes the bytes on the line; each whole instruction packet (framed
//     by airec::dxl::Receiver, decoded by airec::dxl::decode_instruction) is executed at once, and what the
//     servo would send back is left in answers() with when it goes out (after the request, or in its place of
//     a Sync/Bulk Read sequence). The bus puts those bytes on the wire.
//   - the world side (world.hpp): control_step() runs the servo's controller once per physics step from its
//     motor port and writes the port's torque; sense() samples the port after the step (the encoder).
// Allocation happens at construction only.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "airec/core/actuator.hpp"
#include "airec/dxl/control_table.hpp"
#include "airec/dxl/protocol.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/sim/arm_plant.hpp"

namespace airec::sim {

enum class ServoModel : std::uint8_t { kXm430W350, kXm540W150 };

const core::ActuatorSpec& actuator_spec(ServoModel model);

// Baud Rate (8) register value -> bits per second; 0 for a value outside 0..7.
std::uint32_t baud_rate_bps(std::uint8_t baud_rate_register);

// Addresses 0..661: the X430/X540 table ends with Indirect Data 56.
inline constexpr std::uint16_t kControlTableBytes = 662;
// EEPROM is 0..63 (written only with Torque Enable = 0), RAM from 64 on.
inline constexpr std::uint16_t kRamStartAddress = 64;

// Overload (Hardware Error Status bit 5): |Present Current| at or above this fraction of the model's largest
// Current Limit (1193 LSB on XM430-W350, 2047 on XM540-W150), without a break, for kOverloadTime_ns. ROBOTIS
// does not publish its criterion. Chosen 2026-12-12: 2 s at >= 90 % of the maximum current is a stall that
// heats a coreless motor, while acceleration transients at full current (tens to hundreds of ms) never trip
// it; and a test reaches it in 2000 physics steps.
inline constexpr double kOverloadCurrentFraction = 0.9;
inline constexpr std::uint64_t kOverloadTime_ns = 2'000'000'000;

// Fast Sync Read / Fast Bulk Read exist from X-series firmware 45 (e-manual); older firmware answers them
// with an ordinary status packet carrying an Instruction Error.
inline constexpr std::uint8_t kFirstFirmwareWithFastRead = 45;

struct SimServoConfig {
  ServoModel model = ServoModel::kXm430W350;
  // The EEPROM as the servo comes to the simulation. Factory Reset returns to the e-manual defaults (ID 1,
  // 57,600 bps, Return Delay 250), not to these.
  std::uint8_t id = 1;
  dxl::xm::BaudRate baud_rate = dxl::xm::BaudRate::k4M;  // factory default is 57,600; tests run at 4 Mbps
  std::uint8_t return_delay_time_2us = 250;              // factory default: 500 us
  dxl::xm::OperatingMode operating_mode = dxl::xm::OperatingMode::kPosition;
  std::uint8_t firmware_version = 48;
  // Constant readings: the supply and the temperature are not simulated.
  std::uint16_t input_voltage_dV = 120;  // 12.0 V, the e-manual's recommended supply
  std::uint8_t temperature_degC = 32;
  // Noise on the Present Current reading only (the motor's current, and so its torque, stay exact): a
  // Gaussian of this standard deviation in LSB (2.69 mA), drawn afresh each physics step from noise_seed,
  // then rounded. 0: none. A real XM430's reading scatters by a few LSB at rest (the gravity calibration's
  // noise floor, docs/calibration.md).
  double current_noise_std_lsb = 0.0;
  std::uint64_t noise_seed = 1;
  // How the servo is mounted on the joint it drives (the physical side; Drive Mode's reverse bit applies on
  // top). mount_zero_ticks: the servo's multi-turn encoder count when the joint is at 0 rad (2048 + 3 * 4096
  // for a servo several turns off, 1234 for a horn mounted off-centre). mount_direction -1: the servo counts
  // up when the joint angle goes down (a reversed mounting); it also turns its torque the other way round.
  // A constructed servo has been running since it was mounted: it keeps the multi-turn count until
  // power_cycle() or Reboot.
  std::int64_t mount_zero_ticks = 2048;
  std::int8_t mount_direction = 1;
};

// When the bus puts an answer on the wire.
enum class AnswerTiming : std::uint8_t {
  kAfterRequest,  // the request's end + this servo's Return Delay Time
  kInListOrder,   // Sync/Bulk Read: after the reply of the servo listed before it (sequence_position - 1)
  kInIdOrder,     // broadcast Ping: after the reply of the next lower ID that answers; gaps are normal
};

// One answer of one servo to one instruction packet.
struct ServoAnswer {
  AnswerTiming timing = AnswerTiming::kAfterRequest;
  // This servo's part of a Fast Sync/Bulk Read reply: bytes holds its data only (ERR and ID are below); the
  // bus joins the parts into the one combined packet with airec::dxl::encode_fast_read_reply.
  bool fast_read_segment = false;
  std::uint16_t sequence_position = 0;  // index in the request's list (kInListOrder), or the ID (kInIdOrder)
  std::uint8_t id = 0;
  std::uint8_t error = 0;  // the status ERR byte
  std::uint16_t size_bytes = 0;
  std::array<std::uint8_t, dxl::kMaxPacketBytes> bytes{};  // the status packet as sent, or segment data

  std::span<const std::uint8_t> view() const {
    return std::span<const std::uint8_t>(bytes.data(), size_bytes);
  }
};

struct SimServoStats {
  std::uint32_t packets_executed = 0;    // instruction packets addressed to this servo (or broadcast)
  std::uint32_t packets_not_for_me = 0;  // framed, decoded, other ID
  std::uint32_t undecodable_packets =
      0;                                 // framed with a good CRC but not an instruction (status echoes, ...)
  std::uint32_t answers_overflowed = 0;  // more answers to one hear() than answers() holds (not expected)
  std::uint32_t watchdog_expiries = 0;
  std::uint32_t overload_shutdowns = 0;
};

class SimServo {
 public:
  explicit SimServo(const SimServoConfig& config = {});

  SimServo(const SimServo&) = delete;
  SimServo& operator=(const SimServo&) = delete;

  // ---- bus side ----
  // Bytes heard on the line after quiet_before_us of silence; now_ns is when the last of them ended. Every
  // instruction packet they complete is executed at now_ns. Answers accumulate until clear_answers().
  void hear(std::span<const std::uint8_t> bytes, std::uint32_t quiet_before_us, std::uint64_t now_ns);
  // Executes one framed instruction packet (header to CRC), as hear() does for each packet it frames.
  void execute(std::span<const std::uint8_t> packet, std::uint64_t now_ns);
  std::span<const ServoAnswer> answers() const {
    return std::span<const ServoAnswer>(answers_.data(), answer_count_);
  }
  void clear_answers() { answer_count_ = 0; }

  std::uint8_t id() const { return table_[dxl::xm::kId.address]; }
  // What the servo's UART runs at: the Baud Rate register's speed.
  std::uint32_t baud_rate_bps() const;
  std::uint64_t return_delay_ns() const;

  // Supply cut and restored: EEPROM kept, RAM to its defaults (torque off, Hardware Error Status, Bus
  // Watchdog and a Reg Write cleared, Goal Position = Present Position), a half-received packet and pending
  // answers lost, and the multi-turn count lost: Present Position comes back within one turn (0..4095, plus
  // Homing Offset) from the absolute encoder and counts turns from there (e-manual, Operating Mode (11)).
  void power_cycle(std::uint64_t now_ns);

  // ---- world side ----
  // Samples the port after a physics step (and once at attach): the encoder and tachometer.
  void sense(const MotorPort& port, std::uint64_t now_ns);
  // Runs the controller for the step starting at step_start_ns and writes port.torque_command_Nm.
  void control_step(std::uint64_t step_start_ns, double dt_s, MotorPort& port);

  // ---- inspection (tests and tools; the host reads these over the bus) ----
  ServoModel model() const { return model_; }
  const core::ActuatorSpec& spec() const { return actuator_spec(model_); }
  // A register as stored, little-endian, zero- or sign-extended from its size. Present values are those of
  // the last sense() / control_step().
  std::uint32_t register_value(dxl::xm::Field field) const;
  std::int32_t register_signed(dxl::xm::Field field) const;
  bool torque_enabled() const { return table_[dxl::xm::kTorqueEnable.address] != 0; }
  std::uint8_t hardware_error_status() const { return table_[dxl::xm::kHardwareErrorStatus.address]; }
  bool bus_watchdog_expired() const { return watchdog_expired_; }
  std::int32_t present_current_lsb() const { return current_lsb_; }  // the motor's, without the reading noise
  double output_torque_Nm() const { return torque_Nm_; }
  const SimServoStats& stats() const { return stats_; }
  const dxl::Receiver& receiver() const { return receiver_; }

 private:
  struct Item {
    std::uint16_t address;
    std::uint8_t size_bytes;
    bool writable;
    bool is_signed;
    std::int64_t min;  // the fixed range; items whose range depends on other registers are checked in code
    std::int64_t max;
  };
  using Table = std::array<std::uint8_t, kControlTableBytes>;

  void load_factory_defaults(bool keep_id, bool keep_baud_rate);
  void load_ram_defaults();
  void reset_gains_and_profiles_for_mode(const std::array<bool, kControlTableBytes>* explicitly_written);

  const Item* item_at(std::uint16_t address) const;
  std::uint32_t load(const Table& table, std::uint16_t address, std::size_t size_bytes) const;
  void store(std::uint16_t address, std::size_t size_bytes, std::uint32_t value);
  std::int64_t item_value(const Table& table, const Item& item) const;

  // Validates a write of data at address against the access rules and ranges; on success the new table is in
  // staged_ and the bytes it changes are marked in written_. Nothing changes in table_.
  dxl::ErrorNumber stage_write(std::uint16_t address, std::span<const std::uint8_t> data);
  dxl::ErrorNumber check_range(const Item& item) const;
  // Stages and, if valid, commits with the side effects (mode change, torque, watchdog clear).
  dxl::ErrorNumber write(std::uint16_t address, std::span<const std::uint8_t> data, std::uint64_t now_ns);
  void commit(std::uint64_t now_ns);
  dxl::ErrorNumber read(std::uint16_t address, std::uint16_t length_bytes, std::span<std::uint8_t> out,
                        std::uint64_t now_ns);

  void execute_instruction(std::uint8_t packet_id, std::uint8_t instruction,
                           std::span<const std::uint8_t> params, std::uint64_t now_ns);
  void answer_status(AnswerTiming timing, std::uint16_t position, dxl::ErrorNumber error,
                     std::span<const std::uint8_t> params);
  void answer_fast_segment(std::uint16_t position, dxl::ErrorNumber error,
                           std::span<const std::uint8_t> data);
  ServoAnswer* next_answer();
  std::uint8_t status_error_byte(dxl::ErrorNumber error) const;
  bool status_allowed(std::uint8_t instruction) const;

  void update_watchdog(std::uint64_t now_ns);
  void refresh_present(std::uint64_t now_ns);
  std::int32_t present_position_ticks() const;
  std::int32_t drive_direction() const;
  std::int32_t mount_direction() const { return config_.mount_direction < 0 ? -1 : 1; }
  dxl::xm::OperatingMode operating_mode() const;
  void shut_down(std::uint8_t error_bit);
  double next_gaussian();
  void reboot(std::uint64_t now_ns);
  // The multi-turn count restarts within one turn from the absolute encoder (power-on, Reboot, a change to
  // Position Control Mode, torque on in it).
  void restart_turn_count();

  ServoModel model_;
  SimServoConfig config_;
  std::vector<Item> items_;
  std::array<std::int16_t, kControlTableBytes> item_index_{};  // -1: no item at that address
  Table table_{};
  Table staged_{};
  std::array<bool, kControlTableBytes> written_{};

  dxl::Receiver receiver_;
  std::array<std::uint8_t, dxl::kMaxPacketBytes> params_buffer_{};
  std::array<std::uint8_t, dxl::kMaxPacketBytes> read_buffer_{};
  std::array<ServoAnswer, 4> answers_{};
  std::size_t answer_count_ = 0;
  std::uint8_t reply_id_ = 0;  // the ID at the start of the packet being executed

  // Reg Write, held until Action.
  std::array<std::uint8_t, dxl::kMaxPacketBytes> registered_data_{};
  std::uint16_t registered_address_ = 0;
  std::uint16_t registered_size_ = 0;

  // Encoder side: the multi-turn tick count at the output shaft before Homing Offset, and the turns removed
  // by Clear.
  std::int64_t encoder_ticks_ = 0;
  std::int64_t cleared_turns_ticks_ = 0;
  double velocity_rad_s_ = 0.0;
  bool goal_position_from_present_ = true;  // after boot: Goal Position starts at Present Position

  // Controller state.
  double integral_tick_ms_ = 0.0;
  double previous_error_ticks_ = 0.0;
  bool have_previous_error_ = false;
  std::int32_t current_lsb_ = 0;
  std::int32_t reported_current_lsb_ = 0;  // current_lsb_ with the reading's noise: Present Current
  std::uint64_t noise_state_ = 1;
  double torque_Nm_ = 0.0;
  std::uint64_t overload_since_ns_ = 0;
  bool overload_running_ = false;

  // Bus Watchdog.
  std::uint64_t last_instruction_ns_ = 0;
  bool watchdog_expired_ = false;
  std::int32_t hold_position_ticks_ = 0;

  SimServoStats stats_{};
};

}  // namespace airec::sim
