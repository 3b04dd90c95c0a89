#include "airec/sim/servo.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "splitmix64.hpp"

namespace airec::sim {

namespace xm = dxl::xm;
using dxl::ErrorNumber;
using dxl::Instruction;

namespace {

constexpr bool kR = false;
constexpr bool kRW = true;
constexpr std::int64_t kU8 = 0xFF;
constexpr std::int64_t kU16 = 0xFFFF;
constexpr std::int64_t kGainMax = 16383;
constexpr std::int64_t kExtendedPositionMax = 1'048'575;  // +-256 turns (e-manual, modes 4 and 5)

constexpr std::uint16_t kIndirectAddress29 = 578;
constexpr std::uint16_t kIndirectData29 = 634;
constexpr std::uint16_t kIndirectBlock = 28;

// Velocity Limit (44) defaults as the stored e-manual pages give them.
constexpr std::uint32_t kXm430VelocityLimitDefault = 350;
constexpr std::uint32_t kXm540VelocityLimitDefault = 230;

// Shutdown (63) default 52 = overheating | electrical shock | overload.
constexpr std::uint8_t kShutdownDefault = 52;
constexpr std::uint8_t kClearMultiTurnOption = 0x01;
constexpr std::array<std::uint8_t, 4> kClearKey{0x44, 0x58, 0x4C, 0x22};

// The output shaft: tick 2048 is 0 rad, 4096 ticks per turn (docs/shc.md, core::ServoAngleMap).
constexpr std::int32_t kZeroTicks = 2048;
constexpr double kRpmPerRadPerS = 60.0 / (2.0 * std::numbers::pi);

bool is_indirect_data(std::uint16_t address) {
  return (address >= xm::kIndirectData1.address && address < xm::kIndirectData1.address + kIndirectBlock) ||
         (address >= kIndirectData29 && address < kIndirectData29 + kIndirectBlock);
}

// The Indirect Address item that maps an Indirect Data byte.
std::uint16_t indirect_address_of(std::uint16_t data_address) {
  if (data_address < kIndirectData29) {
    return static_cast<std::uint16_t>(xm::kIndirectAddress1.address +
                                      2 * (data_address - xm::kIndirectData1.address));
  }
  return static_cast<std::uint16_t>(kIndirectAddress29 + 2 * (data_address - kIndirectData29));
}

bool is_goal_value(std::uint16_t address) {
  return address == xm::kGoalPwm.address || address == xm::kGoalCurrent.address ||
         address == xm::kGoalVelocity.address || address == xm::kGoalPosition.address;
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}

}  // namespace

const core::ActuatorSpec& actuator_spec(ServoModel model) {
  return model == ServoModel::kXm540W150 ? core::kXm540W150 : core::kXm430W350;
}

std::uint32_t baud_rate_bps(std::uint8_t baud_rate_register) {
  return baud_rate_register < std::size(xm::kBaudRates_bps) ? xm::kBaudRates_bps[baud_rate_register] : 0;
}

SimServo::SimServo(const SimServoConfig& config) : model_(config.model), config_(config) {
  noise_state_ = config.noise_seed * 0x9E3779B97F4A7C15ull + 1u;
  const bool xm540 = model_ == ServoModel::kXm540W150;
  const auto current_limit_max = static_cast<std::int64_t>(actuator_spec(model_).current_limit_lsb);
  items_ = {
      // EEPROM
      {0, 2, kR, false, 0, kU16},  // Model Number
      {2, 4, kR, false, 0, 0},     // Model Information
      {6, 1, kR, false, 0, kU8},   // Firmware Version
      {7, 1, kRW, false, 0, dxl::kMaxServoId},
      {8, 1, kRW, false, 0, 7},                   // Baud Rate
      {9, 1, kRW, false, 0, 254},                 // Return Delay Time
      {10, 1, kRW, false, 0, 13},                 // Drive Mode: bits 0, 2, 3 (checked in code)
      {11, 1, kRW, false, 0, 5},                  // Operating Mode: 0, 3, 4, 5 (checked in code)
      {12, 1, kRW, false, 0, kU8},                // Secondary ID; 253..255 disable it
      {13, 1, kRW, false, 2, 2},                  // Protocol Type: only 2.0 is simulated
      {20, 4, kRW, true, -1'044'479, 1'044'479},  // Homing Offset
      {24, 4, kRW, false, 0, 1023},               // Moving Threshold
      {31, 1, kRW, false, 0, 100},                // Temperature Limit
      {32, 2, kRW, false, 95, 160},               // Max Voltage Limit
      {34, 2, kRW, false, 95, 160},               // Min Voltage Limit
      {36, 2, kRW, false, 0, 885},                // PWM Limit
      {38, 2, kRW, false, 0, current_limit_max},  // Current Limit
      {44, 4, kRW, false, 0, 1023},               // Velocity Limit
      {48, 4, kRW, false, 0, 4095},               // Max Position Limit
      {52, 4, kRW, false, 0, 4095},               // Min Position Limit
      {63, 1, kRW, false, 0, kU8},                // Shutdown
      // RAM
      {64, 1, kRW, false, 0, 1},         // Torque Enable
      {65, 1, kRW, false, 0, 1},         // LED
      {68, 1, kRW, false, 0, 2},         // Status Return Level
      {69, 1, kR, false, 0, 1},          // Registered Instruction
      {70, 1, kR, false, 0, kU8},        // Hardware Error Status
      {76, 2, kRW, false, 0, kGainMax},  // Velocity I Gain
      {78, 2, kRW, false, 0, kGainMax},  // Velocity P Gain
      {80, 2, kRW, false, 0, kGainMax},  // Position D Gain
      {82, 2, kRW, false, 0, kGainMax},  // Position I Gain
      {84, 2, kRW, false, 0, kGainMax},  // Position P Gain
      {88, 2, kRW, false, 0, kGainMax},  // Feedforward 2nd Gain
      {90, 2, kRW, false, 0, kGainMax},  // Feedforward 1st Gain
      {98, 1, kRW, false, 0, 127},       // Bus Watchdog; reads 0xFF (-1) after expiry
      {100, 2, kRW, true, -885, 885},    // Goal PWM: +-PWM Limit (checked in code)
      {102, 2, kRW, true, -2047, 2047},  // Goal Current: +-Current Limit (checked in code)
      {104, 4, kRW, true, -1023, 1023},  // Goal Velocity: +-Velocity Limit (checked in code)
      {108, 4, kRW, false, 0, 32767},    // Profile Acceleration
      {112, 4, kRW, false, 0, 32767},    // Profile Velocity
      {116, 4, kRW, true, -kExtendedPositionMax, kExtendedPositionMax},  // Goal Position (mode 3 in code)
      {120, 2, kR, false, 0, 0},
      {122, 1, kR, false, 0, 0},
      {123, 1, kR, false, 0, 0},
      {124, 2, kR, true, 0, 0},
      {126, 2, kR, true, 0, 0},
      {128, 4, kR, true, 0, 0},
      {132, 4, kR, true, 0, 0},
      {136, 4, kR, true, 0, 0},
      {140, 4, kR, true, 0, 0},
      {144, 2, kR, false, 0, 0},
      {146, 1, kR, false, 0, 0},
  };
  if (xm540) {
    for (std::uint16_t a = 56; a <= 58; ++a)
      items_.push_back({a, 1, kRW, false, 0, 3});  // External Port Mode
    for (std::uint16_t a = 152; a <= 156; a += 2) items_.push_back({a, 2, kRW, false, 0, kU16});  // Port Data
  }
  for (std::uint16_t k = 0; k < kIndirectBlock; ++k) {
    items_.push_back({static_cast<std::uint16_t>(xm::kIndirectAddress1.address + 2 * k), 2, kRW, false,
                      kRamStartAddress, kControlTableBytes - 1});
    items_.push_back({static_cast<std::uint16_t>(xm::kIndirectData1.address + k), 1, kRW, false, 0, kU8});
    items_.push_back({static_cast<std::uint16_t>(kIndirectAddress29 + 2 * k), 2, kRW, false, kRamStartAddress,
                      kControlTableBytes - 1});
    items_.push_back({static_cast<std::uint16_t>(kIndirectData29 + k), 1, kRW, false, 0, kU8});
  }
  std::sort(items_.begin(), items_.end(), [](const Item& a, const Item& b) { return a.address < b.address; });
  item_index_.fill(-1);
  for (std::size_t i = 0; i < items_.size(); ++i) {
    for (std::uint16_t b = 0; b < items_[i].size_bytes; ++b)
      item_index_[items_[i].address + b] = static_cast<std::int16_t>(i);
  }

  load_factory_defaults(false, false);
  table_[xm::kId.address] = config.id;
  table_[xm::kBaudRate.address] = static_cast<std::uint8_t>(config.baud_rate);
  table_[xm::kReturnDelayTime.address] = config.return_delay_time_2us;
  table_[xm::kOperatingMode.address] = static_cast<std::uint8_t>(config.operating_mode);
  load_ram_defaults();
}

// ---------------------------------------------------------------- control table

const SimServo::Item* SimServo::item_at(std::uint16_t address) const {
  if (address >= kControlTableBytes || item_index_[address] < 0) return nullptr;
  return &items_[static_cast<std::size_t>(item_index_[address])];
}

std::uint32_t SimServo::load(const Table& table, std::uint16_t address, std::size_t size_bytes) const {
  std::uint32_t value = 0;
  dxl::read_le(table, address, size_bytes, value);
  return value;
}

void SimServo::store(std::uint16_t address, std::size_t size_bytes, std::uint32_t value) {
  dxl::write_le(table_, address, size_bytes, value);
}

std::int64_t SimServo::item_value(const Table& table, const Item& item) const {
  const std::uint32_t raw = load(table, item.address, item.size_bytes);
  return item.is_signed ? dxl::sign_extend(raw, item.size_bytes) : static_cast<std::int64_t>(raw);
}

std::uint32_t SimServo::register_value(xm::Field field) const {
  return load(table_, field.address, field.size_bytes);
}

std::int32_t SimServo::register_signed(xm::Field field) const {
  return dxl::sign_extend(register_value(field), field.size_bytes);
}

void SimServo::load_factory_defaults(bool keep_id, bool keep_baud_rate) {
  const std::uint8_t id_kept = table_[xm::kId.address];
  const std::uint8_t baud_kept = table_[xm::kBaudRate.address];
  table_.fill(0);
  const core::ActuatorSpec& s = spec();
  store(xm::kModelNumber.address, 2, s.model_number);
  store(xm::kFirmwareVersion.address, 1, config_.firmware_version);
  store(xm::kId.address, 1, keep_id ? id_kept : 1);
  store(xm::kBaudRate.address, 1,
        keep_baud_rate ? baud_kept : static_cast<std::uint8_t>(xm::BaudRate::k57600));
  store(xm::kReturnDelayTime.address, 1, 250);
  store(xm::kOperatingMode.address, 1, static_cast<std::uint8_t>(xm::OperatingMode::kPosition));
  store(12, 1, 255);  // Secondary ID: off
  store(13, 1, 2);    // Protocol Type 2.0
  store(24, 4, 10);   // Moving Threshold
  store(xm::kTemperatureLimit.address, 1, 80);
  store(xm::kMaxVoltageLimit.address, 2, 160);
  store(xm::kMinVoltageLimit.address, 2, 95);
  store(xm::kPwmLimit.address, 2, 885);
  store(xm::kCurrentLimit.address, 2, static_cast<std::uint32_t>(s.current_limit_lsb));
  store(xm::kVelocityLimit.address, 4,
        model_ == ServoModel::kXm540W150 ? kXm540VelocityLimitDefault : kXm430VelocityLimitDefault);
  store(xm::kMaxPositionLimit.address, 4, 4095);
  store(xm::kMinPositionLimit.address, 4, 0);
  if (model_ == ServoModel::kXm540W150) {
    for (std::uint16_t a = 56; a <= 58; ++a) store(a, 1, 3);
  }
  store(xm::kShutdown.address, 1, kShutdownDefault);
}

// The RAM area as after power-on or Reboot. Goal Position is set from Present Position at the next sense().
void SimServo::load_ram_defaults() {
  std::fill(table_.begin() + kRamStartAddress, table_.end(), std::uint8_t{0});
  store(xm::kStatusReturnLevel.address, 1, 2);
  for (std::uint16_t k = 0; k < kIndirectBlock; ++k) {
    store(static_cast<std::uint16_t>(xm::kIndirectAddress1.address + 2 * k), 2,
          static_cast<std::uint32_t>(xm::kIndirectData1.address + k));
    store(static_cast<std::uint16_t>(kIndirectAddress29 + 2 * k), 2,
          static_cast<std::uint32_t>(kIndirectData29 + k));
  }
  reset_gains_and_profiles_for_mode(nullptr);
  goal_position_from_present_ = true;
  watchdog_expired_ = false;
  registered_size_ = 0;
  integral_tick_ms_ = 0.0;
  have_previous_error_ = false;
  current_lsb_ = 0;
  reported_current_lsb_ = 0;
  torque_Nm_ = 0.0;
  overload_running_ = false;
}

// e-manual, Operating Mode: switching resets the gains to the mode's defaults, the profile to 0, and Goal PWM
// / Goal Current to PWM Limit / Current Limit. The X430/X540 tables give one set of defaults for every mode.
// Items the same Write set explicitly keep the value written.
void SimServo::reset_gains_and_profiles_for_mode(
    const std::array<bool, kControlTableBytes>* explicitly_written) {
  const auto set = [&](xm::Field f, std::uint32_t value) {
    if (explicitly_written == nullptr || !(*explicitly_written)[f.address])
      store(f.address, f.size_bytes, value);
  };
  set(xm::kVelocityIGain, 1920);
  set(xm::kVelocityPGain, 100);
  set(xm::kPositionDGain, 0);
  set(xm::kPositionIGain, 0);
  set(xm::kPositionPGain, 800);
  set(xm::Field{88, 2}, 0);  // Feedforward 2nd Gain
  set(xm::Field{90, 2}, 0);  // Feedforward 1st Gain
  set(xm::kProfileAcceleration, 0);
  set(xm::kProfileVelocity, 0);
  set(xm::kGoalPwm, register_value(xm::kPwmLimit));
  set(xm::kGoalCurrent, register_value(xm::kCurrentLimit));
}

ErrorNumber SimServo::stage_write(std::uint16_t address, std::span<const std::uint8_t> data) {
  staged_ = table_;
  written_.fill(false);
  if (data.empty()) return ErrorNumber::kDataLength;
  if (address >= kControlTableBytes || data.size() > static_cast<std::size_t>(kControlTableBytes - address))
    return ErrorNumber::kAccess;
  const bool torque_on = torque_enabled();
  for (std::size_t i = 0; i < data.size(); ++i) {
    const auto a = static_cast<std::uint16_t>(address + i);
    const Item* item = item_at(a);
    if (item == nullptr || !item->writable) return ErrorNumber::kAccess;
    std::uint16_t target = a;
    if (is_indirect_data(a)) {
      // One level of indirection: the byte lands where its Indirect Address points, under that item's rules.
      target = static_cast<std::uint16_t>(load(table_, indirect_address_of(a), 2));
      item = item_at(target);
      if (item == nullptr || !item->writable || is_indirect_data(target)) return ErrorNumber::kAccess;
    }
    if (item->address < kRamStartAddress && torque_on) return ErrorNumber::kAccess;  // EEPROM is locked
    staged_[target] = data[i];
    written_[target] = true;
  }
  // Access first (a read-only item is refused whatever the length), then: "Data Length Error: an attempt to
  // write fewer bytes than the item has."
  const auto end = static_cast<std::uint16_t>(address + data.size());
  const Item* first = item_at(address);
  const Item* last = item_at(static_cast<std::uint16_t>(end - 1));
  if (first->address != address || last->address + last->size_bytes != end) return ErrorNumber::kDataLength;

  for (const Item& item : items_) {
    bool touched = false;
    for (std::uint16_t b = 0; b < item.size_bytes; ++b) touched = touched || written_[item.address + b];
    if (!touched) continue;
    // e-manual, Bus Watchdog: after expiry the goal values are read-only, answered with a Data Range Error.
    if (watchdog_expired_ && is_goal_value(item.address)) return ErrorNumber::kDataRange;
    const ErrorNumber range = check_range(item);
    if (range != ErrorNumber::kNone) return range;
  }
  return ErrorNumber::kNone;
}

// Data Range: outside the item's own range. Data Limit: outside a limit set by another register (Goal Current
// vs Current Limit, Goal Position vs the Position Limits), as the Protocol 2.0 error table distinguishes.
ErrorNumber SimServo::check_range(const Item& item) const {
  const std::int64_t v = item_value(staged_, item);
  const auto staged_unsigned = [&](xm::Field f) {
    return static_cast<std::int64_t>(load(staged_, f.address, f.size_bytes));
  };
  switch (item.address) {
    case xm::kOperatingMode.address:
      // Velocity (1) and PWM (16) are real modes but not simulated: refused loudly rather than run wrongly.
      return (v == 0 || v == 3 || v == 4 || v == 5) ? ErrorNumber::kNone : ErrorNumber::kDataRange;
    case xm::kDriveMode.address:
      return (v & ~std::int64_t{0x0D}) == 0 ? ErrorNumber::kNone : ErrorNumber::kDataRange;
    case xm::kTorqueEnable.address:
      if (v > 1) return ErrorNumber::kDataRange;
      // e-manual, Shutdown: after a hardware error only a reboot turns the torque back on. Which error the
      // servo answers is not documented; Result Fail is our choice.
      return (v == 1 && hardware_error_status() != 0) ? ErrorNumber::kResultFail : ErrorNumber::kNone;
    case xm::kBusWatchdog.address:
      if (watchdog_expired_ && v != 0) return ErrorNumber::kDataRange;  // only 0 clears the error
      return v <= 127 ? ErrorNumber::kNone : ErrorNumber::kDataRange;
    case xm::kGoalPwm.address:
      return std::llabs(v) <= staged_unsigned(xm::kPwmLimit) ? ErrorNumber::kNone : ErrorNumber::kDataLimit;
    case xm::kGoalCurrent.address:
      return std::llabs(v) <= staged_unsigned(xm::kCurrentLimit) ? ErrorNumber::kNone
                                                                 : ErrorNumber::kDataLimit;
    case xm::kGoalVelocity.address:
      return std::llabs(v) <= staged_unsigned(xm::kVelocityLimit) ? ErrorNumber::kNone
                                                                  : ErrorNumber::kDataLimit;
    case xm::kGoalPosition.address:
      if (staged_[xm::kOperatingMode.address] == static_cast<std::uint8_t>(xm::OperatingMode::kPosition)) {
        const bool inside =
            v >= staged_unsigned(xm::kMinPositionLimit) && v <= staged_unsigned(xm::kMaxPositionLimit);
        return inside ? ErrorNumber::kNone : ErrorNumber::kDataLimit;
      }
      break;
    default:
      break;
  }
  return (v >= item.min && v <= item.max) ? ErrorNumber::kNone : ErrorNumber::kDataRange;
}

ErrorNumber SimServo::write(std::uint16_t address, std::span<const std::uint8_t> data, std::uint64_t now_ns) {
  const ErrorNumber error = stage_write(address, data);
  if (error == ErrorNumber::kNone) commit(now_ns);
  return error;
}

void SimServo::commit(std::uint64_t now_ns) {
  const std::uint8_t old_mode = table_[xm::kOperatingMode.address];
  const bool old_torque = torque_enabled();
  table_ = staged_;
  const bool mode_changed = table_[xm::kOperatingMode.address] != old_mode;
  if (mode_changed) reset_gains_and_profiles_for_mode(&written_);
  if (mode_changed || (torque_enabled() && !old_torque)) {
    integral_tick_ms_ = 0.0;
    have_previous_error_ = false;
    // e-manual, Operating Mode (11): mode 3 chosen or torque on in it restart the turn count.
    if (operating_mode() == xm::OperatingMode::kPosition) restart_turn_count();
  }
  if (!torque_enabled()) {
    current_lsb_ = 0;
    reported_current_lsb_ = 0;
    torque_Nm_ = 0.0;
  }
  if (written_[xm::kBusWatchdog.address] && table_[xm::kBusWatchdog.address] == 0) watchdog_expired_ = false;
  if (written_[xm::kGoalPosition.address]) goal_position_from_present_ = false;
  last_instruction_ns_ = now_ns;
}

ErrorNumber SimServo::read(std::uint16_t address, std::uint16_t length_bytes, std::span<std::uint8_t> out,
                           std::uint64_t now_ns) {
  if (length_bytes == 0) return ErrorNumber::kDataLength;
  if (address >= kControlTableBytes || length_bytes > kControlTableBytes - address ||
      length_bytes > out.size())
    return ErrorNumber::kAccess;
  // A read starts at an item; reserved bytes inside the block read as 0 (so one Read can span 64..147).
  if (item_at(address) == nullptr) return ErrorNumber::kAccess;
  refresh_present(now_ns);
  for (std::uint16_t i = 0; i < length_bytes; ++i) {
    const auto a = static_cast<std::uint16_t>(address + i);
    std::uint16_t source = a;
    if (is_indirect_data(a)) {
      source = static_cast<std::uint16_t>(load(table_, indirect_address_of(a), 2));
      if (source >= kControlTableBytes) source = a;
    }
    out[i] = table_[source];
  }
  return ErrorNumber::kNone;
}

// ---------------------------------------------------------------- instructions

std::uint32_t SimServo::baud_rate_bps() const {
  return sim::baud_rate_bps(table_[xm::kBaudRate.address]);
}

std::uint64_t SimServo::return_delay_ns() const {
  return static_cast<std::uint64_t>(table_[xm::kReturnDelayTime.address]) * xm::kReturnDelayPerLsb_us * 1000u;
}

void SimServo::hear(std::span<const std::uint8_t> bytes, std::uint32_t quiet_before_us,
                    std::uint64_t now_ns) {
  const auto on_event = [this, now_ns](dxl::RxEvent event, const dxl::Receiver& rx) {
    if (event == dxl::RxEvent::kPacketReady) execute(rx.packet(), now_ns);
  };
  if (quiet_before_us > 0) receiver_.idle(quiet_before_us, on_event);
  receiver_.feed(bytes, on_event);
}

void SimServo::execute(std::span<const std::uint8_t> packet, std::uint64_t now_ns) {
  dxl::InstructionPacket instruction;
  if (dxl::decode_instruction(packet, params_buffer_, instruction) != dxl::Result::kOk) {
    ++stats_.undecodable_packets;  // a status packet of another servo, or an echo
    return;
  }
  execute_instruction(instruction.id, instruction.instruction, instruction.params, now_ns);
}

std::uint8_t SimServo::status_error_byte(ErrorNumber error) const {
  return static_cast<std::uint8_t>((hardware_error_status() != 0 ? dxl::kHardwareAlertBit : 0) |
                                   static_cast<std::uint8_t>(error));
}

// Status Return Level (68): 0 answers Ping only, 1 also the reads, 2 everything.
bool SimServo::status_allowed(std::uint8_t instruction) const {
  const std::uint8_t level = table_[xm::kStatusReturnLevel.address];
  switch (static_cast<Instruction>(instruction)) {
    case Instruction::kPing:
      return true;
    case Instruction::kRead:
    case Instruction::kSyncRead:
    case Instruction::kFastSyncRead:
    case Instruction::kBulkRead:
    case Instruction::kFastBulkRead:
      return level >= 1;
    default:
      return level >= 2;
  }
}

ServoAnswer* SimServo::next_answer() {
  if (answer_count_ >= answers_.size()) {
    ++stats_.answers_overflowed;
    return nullptr;
  }
  ServoAnswer* answer = &answers_[answer_count_++];
  *answer = ServoAnswer{};
  return answer;
}

void SimServo::answer_status(AnswerTiming timing, std::uint16_t position, ErrorNumber error,
                             std::span<const std::uint8_t> params) {
  ServoAnswer* answer = next_answer();
  if (answer == nullptr) return;
  answer->timing = timing;
  answer->sequence_position = position;
  answer->id = reply_id_;
  answer->error = status_error_byte(error);
  const dxl::EncodeResult encoded = dxl::encode_status(answer->id, answer->error, params, answer->bytes);
  answer->size_bytes = static_cast<std::uint16_t>(encoded.size_bytes);
  if (!encoded.ok()) answer_count_--;  // cannot happen with reads bounded by the table; never send garbage
}

void SimServo::answer_fast_segment(std::uint16_t position, ErrorNumber error,
                                   std::span<const std::uint8_t> data) {
  ServoAnswer* answer = next_answer();
  if (answer == nullptr) return;
  answer->timing = AnswerTiming::kInListOrder;
  answer->fast_read_segment = true;
  answer->sequence_position = position;
  answer->id = reply_id_;
  answer->error = status_error_byte(error);
  answer->size_bytes = static_cast<std::uint16_t>(data.size());
  std::copy(data.begin(), data.end(), answer->bytes.begin());
}

void SimServo::execute_instruction(std::uint8_t packet_id, std::uint8_t instruction,
                                   std::span<const std::uint8_t> params, std::uint64_t now_ns) {
  const std::uint8_t own_id = id();
  const std::uint8_t secondary_id = table_[12];
  const bool broadcast = packet_id == dxl::kBroadcastId;
  const bool unicast = packet_id == own_id;
  // Secondary (Shadow) ID: the servo executes but never answers, so several servos can share one.
  const bool shadow = !unicast && secondary_id <= dxl::kMaxServoId && packet_id == secondary_id;
  if (!broadcast && !unicast && !shadow) {
    ++stats_.packets_not_for_me;
    return;
  }
  ++stats_.packets_executed;
  reply_id_ = own_id;       // a Write that changes the ID still answers from the ID the host addressed
  update_watchdog(now_ns);  // an expiry due before this packet takes effect first
  last_instruction_ns_ = now_ns;
  const bool may_answer = unicast && status_allowed(instruction);
  const auto reply = [&](ErrorNumber error, std::span<const std::uint8_t> data = {}) {
    if (may_answer) answer_status(AnswerTiming::kAfterRequest, 0, error, data);
  };
  const auto u16_at = [&](std::size_t offset) { return dxl::load_u16_le(params.subspan(offset).first<2>()); };
  const bool sequenced_reads_allowed = status_allowed(instruction);

  switch (static_cast<Instruction>(instruction)) {
    case Instruction::kPing: {
      const std::array<std::uint8_t, 3> info{table_[0], table_[1], table_[xm::kFirmwareVersion.address]};
      if (unicast) answer_status(AnswerTiming::kAfterRequest, 0, ErrorNumber::kNone, info);
      if (broadcast) answer_status(AnswerTiming::kInIdOrder, own_id, ErrorNumber::kNone, info);
      return;
    }
    case Instruction::kRead: {
      if (params.size() != 4) return reply(ErrorNumber::kDataLength);
      const ErrorNumber error = read(u16_at(0), u16_at(2), read_buffer_, now_ns);
      return reply(error, error == ErrorNumber::kNone
                              ? std::span<const std::uint8_t>(read_buffer_.data(), u16_at(2))
                              : std::span<const std::uint8_t>{});
    }
    case Instruction::kWrite:
      if (params.size() < 3) return reply(ErrorNumber::kDataLength);
      return reply(write(u16_at(0), params.subspan(2), now_ns));
    case Instruction::kRegWrite: {
      if (params.size() < 3) return reply(ErrorNumber::kDataLength);
      const ErrorNumber error = stage_write(u16_at(0), params.subspan(2));
      if (error == ErrorNumber::kNone) {
        registered_address_ = u16_at(0);
        registered_size_ = static_cast<std::uint16_t>(params.size() - 2);
        std::copy(params.begin() + 2, params.end(), registered_data_.begin());
        table_[xm::kRegisteredInstruction.address] = 1;
      }
      return reply(error);
    }
    case Instruction::kAction: {
      if (table_[xm::kRegisteredInstruction.address] == 0) return reply(ErrorNumber::kInstruction);
      table_[xm::kRegisteredInstruction.address] = 0;
      return reply(write(registered_address_,
                         std::span<const std::uint8_t>(registered_data_.data(), registered_size_), now_ns));
    }
    case Instruction::kFactoryReset: {
      if (params.size() != 1) return reply(ErrorNumber::kDataLength);
      const std::uint8_t option = params[0];
      // Firmware 42 and later ignore Reset All sent to broadcast (every servo would become ID 1).
      if (broadcast && option == static_cast<std::uint8_t>(dxl::FactoryReset::kAll)) return;
      if (option != 0xFF && option != 0x01 && option != 0x02) return reply(ErrorNumber::kDataRange);
      reply(ErrorNumber::kNone);  // the status goes out with the ID and baud rate the host addressed
      load_factory_defaults(option != 0xFF, option == 0x02);
      load_ram_defaults();
      restart_turn_count();  // the servo reboots after a Factory Reset
      return;
    }
    case Instruction::kReboot:
      reply(ErrorNumber::kNone);
      reboot(now_ns);
      return;
    case Instruction::kClear: {
      if (params.size() != 5 || params[0] != kClearMultiTurnOption ||
          !std::equal(kClearKey.begin(), kClearKey.end(), params.begin() + 1))
        return reply(ErrorNumber::kDataRange);
      // e-manual: only while stopped; Result Fail while moving.
      if (table_[xm::kMoving.address] != 0) return reply(ErrorNumber::kResultFail);
      const std::int64_t present =
          encoder_ticks_ + dxl::sign_extend(register_value(xm::kHomingOffset), 4) - cleared_turns_ticks_;
      cleared_turns_ticks_ += floor_div(present, xm::kPulsesPerRevolution) * xm::kPulsesPerRevolution;
      refresh_present(now_ns);
      return reply(ErrorNumber::kNone);
    }
    case Instruction::kSyncRead:
    case Instruction::kFastSyncRead: {
      if (!broadcast || params.size() < 5) return;
      const std::uint16_t address = u16_at(0);
      const std::uint16_t length = u16_at(2);
      const std::span<const std::uint8_t> ids = params.subspan(4);
      const auto it = std::find(ids.begin(), ids.end(), own_id);
      if (it == ids.end() || !sequenced_reads_allowed) return;
      const auto position = static_cast<std::uint16_t>(it - ids.begin());
      const ErrorNumber error = read(address, length, read_buffer_, now_ns);
      const bool fast = instruction == static_cast<std::uint8_t>(Instruction::kFastSyncRead);
      if (fast && config_.firmware_version < kFirstFirmwareWithFastRead)
        return answer_status(AnswerTiming::kInListOrder, position, ErrorNumber::kInstruction, {});
      if (fast) {
        // The combined reply has a fixed layout: a failed read still fills its data with zeros.
        if (error != ErrorNumber::kNone)
          std::fill_n(read_buffer_.begin(), std::min<std::size_t>(length, read_buffer_.size()), 0);
        return answer_fast_segment(position, error,
                                   std::span<const std::uint8_t>(read_buffer_.data(), length));
      }
      return answer_status(AnswerTiming::kInListOrder, position, error,
                           error == ErrorNumber::kNone
                               ? std::span<const std::uint8_t>(read_buffer_.data(), length)
                               : std::span<const std::uint8_t>{});
    }
    case Instruction::kSyncWrite: {
      if (!broadcast || params.size() < 5) return;
      const std::uint16_t length = u16_at(2);
      const std::size_t stride = 1u + length;
      if (length == 0 || (params.size() - 4) % stride != 0) return;
      for (std::size_t offset = 4; offset < params.size(); offset += stride) {
        if (params[offset] == own_id) {
          write(u16_at(0), params.subspan(offset + 1, length), now_ns);
          return;
        }
      }
      return;
    }
    case Instruction::kBulkRead:
    case Instruction::kFastBulkRead: {
      if (!broadcast || params.size() % 5 != 0 || params.empty() || !sequenced_reads_allowed) return;
      const bool fast = instruction == static_cast<std::uint8_t>(Instruction::kFastBulkRead);
      for (std::size_t offset = 0; offset < params.size(); offset += 5) {
        if (params[offset] != own_id) continue;
        const auto position = static_cast<std::uint16_t>(offset / 5);
        const std::uint16_t length = u16_at(offset + 3);
        const ErrorNumber error = read(u16_at(offset + 1), length, read_buffer_, now_ns);
        if (fast && config_.firmware_version < kFirstFirmwareWithFastRead)
          return answer_status(AnswerTiming::kInListOrder, position, ErrorNumber::kInstruction, {});
        if (fast) {
          if (error != ErrorNumber::kNone)
            std::fill_n(read_buffer_.begin(), std::min<std::size_t>(length, read_buffer_.size()), 0);
          return answer_fast_segment(position, error,
                                     std::span<const std::uint8_t>(read_buffer_.data(), length));
        }
        return answer_status(AnswerTiming::kInListOrder, position, error,
                             error == ErrorNumber::kNone
                                 ? std::span<const std::uint8_t>(read_buffer_.data(), length)
                                 : std::span<const std::uint8_t>{});
      }
      return;
    }
    case Instruction::kBulkWrite: {
      if (!broadcast) return;
      for (std::size_t offset = 0; offset + 5 <= params.size();) {
        const std::uint16_t length = u16_at(offset + 3);
        if (length == 0 || offset + 5 + length > params.size()) return;  // malformed: ignore the rest
        if (params[offset] == own_id) {
          write(u16_at(offset + 1), params.subspan(offset + 5, length), now_ns);
          return;
        }
        offset += 5u + length;
      }
      return;
    }
    default:
      // Control Table Backup and anything else we do not simulate.
      return reply(ErrorNumber::kInstruction);
  }
}

void SimServo::reboot(std::uint64_t now_ns) {
  load_ram_defaults();   // clears Hardware Error Status, Torque Enable and the Bus Watchdog error
  restart_turn_count();  // e-manual, Operating Mode (11): "when rebooted using a Reboot Instruction"
  goal_position_from_present_ = true;
  store(xm::kGoalPosition.address, 4, static_cast<std::uint32_t>(present_position_ticks()));
  goal_position_from_present_ = false;
  last_instruction_ns_ = now_ns;
  refresh_present(now_ns);  // the RAM's Present values, before the next physics step
}

void SimServo::power_cycle(std::uint64_t now_ns) {
  receiver_.reset(true);
  clear_answers();
  reboot(now_ns);  // RAM and turn count as after power-on; the EEPROM is untouched
}

// The absolute encoder knows the shaft within one turn; the turns are counted in RAM (plus Homing Offset
// later).
void SimServo::restart_turn_count() {
  cleared_turns_ticks_ = floor_div(encoder_ticks_, xm::kPulsesPerRevolution) * xm::kPulsesPerRevolution;
}

// ---------------------------------------------------------------- sensing and control

xm::OperatingMode SimServo::operating_mode() const {
  return static_cast<xm::OperatingMode>(table_[xm::kOperatingMode.address]);
}

// Drive Mode (10) bit 0: reverse mode, the positive direction is CW.
std::int32_t SimServo::drive_direction() const {
  return (table_[xm::kDriveMode.address] & 0x01) != 0 ? -1 : 1;
}

std::int32_t SimServo::present_position_ticks() const {
  const std::int64_t multi_turn =
      encoder_ticks_ + dxl::sign_extend(register_value(xm::kHomingOffset), 4) - cleared_turns_ticks_;
  if (operating_mode() == xm::OperatingMode::kPosition) {
    // Position mode reports within one turn, 0..4095 (e-manual); the other modes count turns.
    return static_cast<std::int32_t>(multi_turn - floor_div(multi_turn, xm::kPulsesPerRevolution) *
                                                      xm::kPulsesPerRevolution);
  }
  return static_cast<std::int32_t>(multi_turn);
}

void SimServo::sense(const MotorPort& port, std::uint64_t now_ns) {
  // As mounted, then Drive Mode's reverse bit mirroring the servo's reading about tick 2048
  // (docs/sim_hal.md).
  const core::ServoAngleMap map{0, static_cast<std::int8_t>(mount_direction()), xm::kPulsesPerRevolution};
  const std::int64_t mounted_ticks = config_.mount_zero_ticks + core::rad_to_ticks(map, port.position_rad);
  encoder_ticks_ = kZeroTicks + drive_direction() * (mounted_ticks - kZeroTicks);
  velocity_rad_s_ = static_cast<double>(drive_direction() * mount_direction()) * port.velocity_rad_s;
  if (goal_position_from_present_) {
    store(xm::kGoalPosition.address, 4, static_cast<std::uint32_t>(present_position_ticks()));
    goal_position_from_present_ = false;
  }
  refresh_present(now_ns);
}

void SimServo::refresh_present(std::uint64_t now_ns) {
  const double rpm = velocity_rad_s_ * kRpmPerRadPerS;
  const auto velocity_lsb =
      static_cast<std::int32_t>(std::lround(rpm / static_cast<double>(xm::kVelocityPerLsb_rpm)));
  store(xm::kPresentPosition.address, 4, static_cast<std::uint32_t>(present_position_ticks()));
  store(xm::kPresentVelocity.address, 4, static_cast<std::uint32_t>(velocity_lsb));
  store(xm::kPresentCurrent.address, 2, static_cast<std::uint32_t>(reported_current_lsb_) & 0xFFFFu);
  store(xm::kRealtimeTick.address, 2, static_cast<std::uint32_t>((now_ns / 1'000'000u) % 32768u));
  const auto moving_threshold = static_cast<std::int32_t>(register_value(xm::Field{24, 4}));
  table_[xm::kMoving.address] = std::abs(velocity_lsb) > moving_threshold ? 1 : 0;
  // No profile is simulated: the trajectory is the goal itself.
  store(xm::kPositionTrajectory.address, 4, register_value(xm::kGoalPosition));
  store(xm::kPresentInputVoltage.address, 2, config_.input_voltage_dV);
  store(xm::kPresentTemperature.address, 1, config_.temperature_degC);
}

// e-manual, Bus Watchdog: with Torque Enable = 1, an interval between instruction packets longer than the set
// value stops the servo and the register reads -1.
void SimServo::update_watchdog(std::uint64_t now_ns) {
  const std::uint8_t setting = table_[xm::kBusWatchdog.address];
  if (watchdog_expired_ || !torque_enabled() || setting == 0 || setting > 127) return;
  const std::uint64_t limit_ns = static_cast<std::uint64_t>(setting) * xm::kBusWatchdogPerLsb_ms * 1'000'000u;
  if (now_ns <= last_instruction_ns_ + limit_ns) return;
  watchdog_expired_ = true;
  table_[xm::kBusWatchdog.address] = 0xFF;
  hold_position_ticks_ = present_position_ticks();
  ++stats_.watchdog_expiries;
}

void SimServo::shut_down(std::uint8_t error_bit) {
  table_[xm::kHardwareErrorStatus.address] |= error_bit;
  table_[xm::kTorqueEnable.address] = 0;
  current_lsb_ = 0;
  reported_current_lsb_ = 0;
  torque_Nm_ = 0.0;
}

void SimServo::control_step(std::uint64_t step_start_ns, double dt_s, MotorPort& port) {
  update_watchdog(step_start_ns);
  const double dt_ms = dt_s * 1e3;
  const xm::OperatingMode mode = operating_mode();
  double current_lsb = 0.0;
  if (torque_enabled()) {
    const auto current_limit = static_cast<double>(register_value(xm::kCurrentLimit));
    const auto goal_current = static_cast<double>(register_signed(xm::kGoalCurrent));
    if (mode == xm::OperatingMode::kCurrent) {
      // A stopped servo (Bus Watchdog) drives no current.
      if (!watchdog_expired_) current_lsb = std::clamp(goal_current, -current_limit, current_limit);
    } else {
      // docs/shc.md: current_lsb = (P/128) e + (I/65536) sum(e dt_ms) + (D/16) de/dt_ms, clamped by Current
      // Limit and, in mode 5, by |Goal Current|. A stopped servo holds where it stopped.
      const double limit = mode == xm::OperatingMode::kCurrentBasedPosition
                               ? std::min(current_limit, std::fabs(goal_current))
                               : current_limit;
      const std::int32_t goal = watchdog_expired_ ? hold_position_ticks_ : register_signed(xm::kGoalPosition);
      const double error = static_cast<double>(goal) - static_cast<double>(present_position_ticks());
      const double kp = static_cast<double>(register_value(xm::kPositionPGain)) / 128.0;
      const double ki = static_cast<double>(register_value(xm::kPositionIGain)) / 65536.0;
      const double kd = static_cast<double>(register_value(xm::kPositionDGain)) / 16.0;
      const double d_error_per_ms = have_previous_error_ ? (error - previous_error_ticks_) / dt_ms : 0.0;
      double integral = integral_tick_ms_ + error * dt_ms;
      double u = kp * error + ki * integral + kd * d_error_per_ms;
      // Anti-windup by conditional integration: no integrating further into a saturated output.
      if ((u > limit && error > 0.0) || (u < -limit && error < 0.0)) {
        integral = integral_tick_ms_;
        u = kp * error + ki * integral + kd * d_error_per_ms;
      }
      integral_tick_ms_ = integral;
      previous_error_ticks_ = error;
      have_previous_error_ = true;
      current_lsb = std::clamp(u, -limit, limit);
    }
  }
  current_lsb_ = static_cast<std::int32_t>(std::lround(current_lsb));
  const double current_A = current_lsb * static_cast<double>(xm::kCurrentPerLsb_mA) * 1e-3;
  torque_Nm_ = static_cast<double>(drive_direction() * mount_direction()) * current_A *
               static_cast<double>(spec().torque_constant_Nm_per_A);

  // Overload: see kOverloadCurrentFraction. Only detected when Shutdown (63) selects it, as the e-manual
  // says.
  const double overload_lsb = kOverloadCurrentFraction * static_cast<double>(spec().current_limit_lsb);
  if (std::fabs(current_lsb) >= overload_lsb) {
    if (!overload_running_) {
      overload_running_ = true;
      overload_since_ns_ = step_start_ns;
    }
    const auto step_end_ns = step_start_ns + static_cast<std::uint64_t>(std::llround(dt_s * 1e9));
    if (step_end_ns - overload_since_ns_ >= kOverloadTime_ns &&
        (table_[xm::kShutdown.address] & xm::kOverloadErrorBit) != 0) {
      shut_down(xm::kOverloadErrorBit);
      ++stats_.overload_shutdowns;
      overload_running_ = false;
    }
  } else {
    overload_running_ = false;
  }
  port.torque_command_Nm = torque_Nm_;
  reported_current_lsb_ = current_lsb_;
  if (config_.current_noise_std_lsb > 0.0)
    reported_current_lsb_ +=
        static_cast<std::int32_t>(std::lround(config_.current_noise_std_lsb * next_gaussian()));
  store(xm::kPresentCurrent.address, 2, static_cast<std::uint32_t>(reported_current_lsb_) & 0xFFFFu);
}

// A standard normal draw (Box-Muller over splitmix64): deterministic per servo, no allocation.
double SimServo::next_gaussian() {
  // In (0, 1): half a step off 0, so the logarithm is finite.
  auto next_unit = [this] { return unit_interval(splitmix64(noise_state_)) + 0x1.0p-54; };
  const double u1 = next_unit();
  const double u2 = next_unit();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

}  // namespace airec::sim
