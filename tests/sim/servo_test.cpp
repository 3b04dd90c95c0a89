// The simulated XM430-W350 / XM540-W150 at the packet level (no bus timing here: servo_bus_test.cpp does
// that): control-table access rules and error codes, Operating Mode side effects, the position controller of
// docs/shc.md on a small test plant, the mode-5 current clamp, Bus Watchdog, overload shutdown.
#include "airec/sim/servo.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <span>
#include <vector>

#include "airec/dxl/control_table.hpp"
#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/sim/arm_plant.hpp"
#include "airec/sim/world.hpp"
#include "inertia_plant.hpp"

namespace airec::sim {
namespace {

namespace xm = dxl::xm;
using dxl::ErrorNumber;
constexpr double kPi = std::numbers::pi;

using testing::InertiaPlant;

struct Status {
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  std::vector<std::uint8_t> params;
  ErrorNumber number() const { return dxl::error_number(error); }
  std::uint32_t value() const {
    std::uint32_t v = 0;
    dxl::read_le(params, 0, params.size(), v);
    return v;
  }
};

using Bytes = std::vector<std::uint8_t>;

// One servo on one port of a test plant, driven with encoded packets straight into hear(). Typical arm-link
// numbers: 0.01 kg m^2 at the output shaft, 0.5 N m s/rad.
struct Bench {
  explicit Bench(const SimServoConfig& config = {}, double inertia = 0.01, double damping = 0.5)
      : plant(1, inertia, damping), world(plant), servo(config) {
    EXPECT_TRUE(world.attach(servo, 0));
  }

  std::optional<Status> transact(std::span<const std::uint8_t> packet) {
    servo.clear_answers();
    servo.hear(packet, 0, world.now_ns());
    if (servo.answers().empty()) return std::nullopt;
    std::array<std::uint8_t, dxl::kMaxPacketBytes> params{};
    dxl::StatusPacket status;
    EXPECT_EQ(dxl::decode_status(servo.answers()[0].view(), params, status), dxl::Result::kOk);
    return Status{status.id, status.error, Bytes(status.params.begin(), status.params.end())};
  }
  std::optional<Status> write(std::uint16_t address, std::uint32_t value, std::size_t size,
                              std::uint8_t id = 0) {
    std::array<std::uint8_t, 4> data{};
    dxl::write_le(data, 0, size, value);
    std::array<std::uint8_t, 64> out{};
    const auto r = dxl::encode_write(id == 0 ? servo.id() : id, address, std::span(data).first(size), out);
    EXPECT_TRUE(r.ok());
    return transact(std::span(out).first(r.size_bytes));
  }
  ErrorNumber write_field(xm::Field field, std::int64_t value) {
    const auto status = write(field.address, static_cast<std::uint32_t>(value), field.size_bytes);
    return status ? status->number() : ErrorNumber::kResultFail;
  }
  std::optional<Status> read(std::uint16_t address, std::uint16_t length) {
    std::array<std::uint8_t, 32> out{};
    const auto r = dxl::encode_read(servo.id(), address, length, out);
    EXPECT_TRUE(r.ok());
    return transact(std::span(out).first(r.size_bytes));
  }
  std::optional<Status> ping(std::uint8_t id) {
    std::array<std::uint8_t, 16> out{};
    const auto r = dxl::encode_ping(id, out);
    return transact(std::span(out).first(r.size_bytes));
  }
  void run_ms(std::uint64_t ms) { world.advance_by(ms * 1'000'000u); }

  InertiaPlant plant;
  World world;
  SimServo servo;
};

SimServoConfig xm430() {
  return SimServoConfig{};
}
SimServoConfig xm540() {
  SimServoConfig c;
  c.model = ServoModel::kXm540W150;
  return c;
}
SimServoConfig in_mode(xm::OperatingMode mode, SimServoConfig c = {}) {
  c.operating_mode = mode;
  return c;
}

// ---------------------------------------------------------------- identity and defaults

TEST(SimServo, PingAnswersModelNumberAndFirmware) {
  Bench a(xm430());
  const auto s = a.ping(1);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->id, 1);
  ASSERT_EQ(s->params.size(), 3u);
  EXPECT_EQ(dxl::load_u16_le(std::span<const std::uint8_t, 2>(s->params.data(), 2)), 1020);
  EXPECT_EQ(s->params[2], 48);
  Bench b(xm540());
  EXPECT_EQ(b.read(xm::kModelNumber.address, 2)->value(), 1130u);
  EXPECT_FALSE(b.ping(2)) << "another ID gets no answer";
}

TEST(SimServo, DefaultsFollowTheModel) {
  Bench a(xm430());
  Bench b(xm540());
  EXPECT_EQ(a.read(xm::kCurrentLimit.address, 2)->value(), 1193u);
  EXPECT_EQ(b.read(xm::kCurrentLimit.address, 2)->value(), 2047u);
  EXPECT_EQ(a.read(xm::kGoalCurrent.address, 2)->value(), 1193u);
  EXPECT_EQ(a.read(xm::kReturnDelayTime.address, 1)->value(), 250u);
  EXPECT_EQ(a.servo.return_delay_ns(), 500'000u);
  EXPECT_EQ(a.servo.baud_rate_bps(), 4'000'000u);
  EXPECT_EQ(a.read(xm::kPositionPGain.address, 2)->value(), 800u);
  EXPECT_EQ(a.read(xm::kOperatingMode.address, 1)->value(), 3u);
  EXPECT_EQ(a.read(xm::kPresentInputVoltage.address, 2)->value(), 120u);
  EXPECT_EQ(a.read(xm::kPresentTemperature.address, 1)->value(), 32u);
  // 0 rad at the output shaft is tick 2048, and Goal Position starts at Present Position.
  EXPECT_EQ(a.read(xm::kPresentPosition.address, 4)->value(), 2048u);
  EXPECT_EQ(a.read(xm::kGoalPosition.address, 4)->value(), 2048u);
}

// ---------------------------------------------------------------- access rules and errors

TEST(SimServo, ReadOnlyItemsAnswerAccessError) {
  Bench a;
  EXPECT_EQ(a.write_field(xm::kModelNumber, 1), ErrorNumber::kAccess);
  EXPECT_EQ(a.write_field(xm::kPresentPosition, 100), ErrorNumber::kAccess);
  EXPECT_EQ(a.write_field(xm::kHardwareErrorStatus, 0), ErrorNumber::kAccess);
  EXPECT_EQ(a.write_field(xm::kRegisteredInstruction, 1), ErrorNumber::kAccess);
  EXPECT_EQ(a.write(66, 0, 1)->number(), ErrorNumber::kAccess) << "66 is no item";
  EXPECT_EQ(a.read(xm::kModelNumber.address, 2)->value(), 1020u);
  EXPECT_EQ(a.read(700, 1)->number(), ErrorNumber::kAccess) << "beyond the table";
}

TEST(SimServo, EepromIsWritableOnlyWithTorqueOff) {
  Bench a;
  EXPECT_EQ(a.write_field(xm::kReturnDelayTime, 0), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  EXPECT_EQ(a.write_field(xm::kReturnDelayTime, 10), ErrorNumber::kAccess);
  EXPECT_EQ(a.write_field(xm::kOperatingMode, 0), ErrorNumber::kAccess);
  EXPECT_EQ(a.write_field(xm::kCurrentLimit, 500), ErrorNumber::kAccess);
  EXPECT_EQ(a.read(xm::kReturnDelayTime.address, 1)->value(), 0u) << "the refused write changed nothing";
  EXPECT_EQ(a.write_field(xm::kPositionPGain, 900), ErrorNumber::kNone) << "RAM stays writable";
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 0), ErrorNumber::kNone);
  EXPECT_EQ(a.write_field(xm::kReturnDelayTime, 10), ErrorNumber::kNone);
}

TEST(SimServo, OutOfRangeValuesAnswerDataRangeOrDataLimit) {
  Bench a;
  EXPECT_EQ(a.write_field(xm::kOperatingMode, 2), ErrorNumber::kDataRange);
  EXPECT_EQ(a.write_field(xm::kOperatingMode, 1), ErrorNumber::kDataRange) << "velocity mode: not simulated";
  EXPECT_EQ(a.write_field(xm::kBaudRate, 8), ErrorNumber::kDataRange);
  EXPECT_EQ(a.write_field(xm::kReturnDelayTime, 255), ErrorNumber::kDataRange);
  EXPECT_EQ(a.write_field(xm::kCurrentLimit, 1194), ErrorNumber::kDataRange) << "XM430-W350 maximum 1193";
  EXPECT_EQ(a.write_field(xm::kTorqueEnable, 2), ErrorNumber::kDataRange);
  EXPECT_EQ(a.write_field(xm::kPositionPGain, 16384), ErrorNumber::kDataRange);
  EXPECT_EQ(a.write_field(xm::kBusWatchdog, 128), ErrorNumber::kDataRange);
  // Limits set by other registers: Data Limit.
  ASSERT_EQ(a.write_field(xm::kCurrentLimit, 500), ErrorNumber::kNone);
  EXPECT_EQ(a.write_field(xm::kGoalCurrent, 501), ErrorNumber::kDataLimit);
  EXPECT_EQ(a.write_field(xm::kGoalCurrent, -501), ErrorNumber::kDataLimit);
  EXPECT_EQ(a.write_field(xm::kGoalCurrent, -500), ErrorNumber::kNone);
  EXPECT_EQ(a.write_field(xm::kGoalPosition, 4096), ErrorNumber::kDataLimit) << "mode 3: within the limits";
  ASSERT_EQ(a.write_field(xm::kOperatingMode, 4), ErrorNumber::kNone);
  EXPECT_EQ(a.write_field(xm::kGoalPosition, 3 * 4096), ErrorNumber::kNone) << "mode 4: multi-turn";
  EXPECT_EQ(a.write_field(xm::kGoalPosition, 1'048'576), ErrorNumber::kDataRange);
  Bench b(xm540());
  EXPECT_EQ(b.write_field(xm::kCurrentLimit, 2047), ErrorNumber::kNone);
}

TEST(SimServo, PartialItemWritesAnswerDataLength) {
  Bench a;
  EXPECT_EQ(a.write(xm::kGoalPosition.address, 5, 2)->number(), ErrorNumber::kDataLength);
  EXPECT_EQ(a.write(xm::kGoalPosition.address + 1, 5, 1)->number(), ErrorNumber::kDataLength);
  EXPECT_EQ(a.read(xm::kGoalPosition.address, 4)->value(), 2048u);
}

TEST(SimServo, IdChangeAnswersFromTheOldIdThenListensOnTheNew) {
  Bench a;
  const auto s = a.write(xm::kId.address, 5, 1);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->id, 1);
  EXPECT_FALSE(a.ping(1));
  EXPECT_EQ(a.ping(5)->id, 5);
}

TEST(SimServo, StatusReturnLevelAndBroadcast) {
  Bench a;
  ASSERT_EQ(a.write_field(xm::kStatusReturnLevel, 1), ErrorNumber::kNone);
  EXPECT_FALSE(a.write(xm::kLed.address, 1, 1)) << "level 1: no status to a write";
  EXPECT_EQ(a.read(xm::kLed.address, 1)->value(), 1u) << "...but the write was done, and reads answer";
  EXPECT_FALSE(a.write(xm::kStatusReturnLevel.address, 0, 1));
  EXPECT_FALSE(a.read(xm::kLed.address, 1)) << "level 0: reads are silent";
  EXPECT_TRUE(a.ping(1)) << "Ping always answers";
  ASSERT_FALSE(a.write(xm::kStatusReturnLevel.address, 2, 1));
  EXPECT_FALSE(a.write(xm::kLed.address, 0, 1, dxl::kBroadcastId)) << "broadcast: no status";
  EXPECT_EQ(a.read(xm::kLed.address, 1)->value(), 0u);
}

TEST(SimServo, RegWriteWaitsForAction) {
  Bench a;
  std::array<std::uint8_t, 4> data{};
  dxl::write_le(data, 0, 4, 3000);
  std::array<std::uint8_t, 32> out{};
  auto r = dxl::encode_reg_write(1, xm::kGoalPosition.address, data, out);
  EXPECT_EQ(a.transact(std::span(out).first(r.size_bytes))->number(), ErrorNumber::kNone);
  EXPECT_EQ(a.read(xm::kGoalPosition.address, 4)->value(), 2048u);
  EXPECT_EQ(a.read(xm::kRegisteredInstruction.address, 1)->value(), 1u);
  r = dxl::encode_action(1, out);
  EXPECT_EQ(a.transact(std::span(out).first(r.size_bytes))->number(), ErrorNumber::kNone);
  EXPECT_EQ(a.read(xm::kGoalPosition.address, 4)->value(), 3000u);
  EXPECT_EQ(a.transact(std::span(out).first(r.size_bytes))->number(), ErrorNumber::kInstruction)
      << "Action without Reg Write";
}

TEST(SimServo, IndirectDataReadsWhereItsAddressPoints) {
  Bench a;
  for (std::uint16_t k = 0; k < 4; ++k)
    ASSERT_EQ(
        a.write(static_cast<std::uint16_t>(xm::kIndirectAddress1.address + 2 * k), 132u + k, 2)->number(),
        ErrorNumber::kNone);
  a.plant.motors()[0].position_rad = 1.0;
  a.run_ms(1);
  EXPECT_EQ(a.read(xm::kIndirectData1.address, 4)->value(), a.read(xm::kPresentPosition.address, 4)->value());
  EXPECT_NE(a.read(xm::kIndirectData1.address, 4)->value(), 2048u);
}

TEST(SimServo, FactoryResetAndReboot) {
  SimServoConfig c;
  c.id = 7;
  Bench a(c);
  ASSERT_EQ(a.write_field(xm::kReturnDelayTime, 0), ErrorNumber::kNone);
  std::array<std::uint8_t, 16> out{};
  auto r = dxl::encode_factory_reset(7, dxl::FactoryReset::kAllExceptIdAndBaudRate, out);
  EXPECT_EQ(a.transact(std::span(out).first(r.size_bytes))->id, 7);
  EXPECT_EQ(a.servo.id(), 7);
  EXPECT_EQ(a.servo.baud_rate_bps(), 4'000'000u);
  EXPECT_EQ(a.servo.register_value(xm::kReturnDelayTime), 250u);
  r = dxl::encode_factory_reset(7, dxl::FactoryReset::kAll, out);
  EXPECT_TRUE(a.transact(std::span(out).first(r.size_bytes)));
  EXPECT_EQ(a.servo.id(), 1);
  EXPECT_EQ(a.servo.baud_rate_bps(), 57'600u) << "the e-manual's factory default";
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  r = dxl::encode_reboot(1, out);
  EXPECT_TRUE(a.transact(std::span(out).first(r.size_bytes)));
  EXPECT_FALSE(a.servo.torque_enabled());
}

// ---------------------------------------------------------------- Operating Mode side effects

TEST(SimServo, ModeChangeResetsGainsProfilesAndGoalCurrent) {
  Bench a;
  ASSERT_EQ(a.write_field(xm::kCurrentLimit, 600), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kPositionPGain, 1000), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kPositionIGain, 30), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kPositionDGain, 40), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kProfileVelocity, 50), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kProfileAcceleration, 5), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kGoalCurrent, 100), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kOperatingMode, 3), ErrorNumber::kNone);
  EXPECT_EQ(a.servo.register_value(xm::kPositionPGain), 1000u) << "the same mode again is no switch";
  ASSERT_EQ(a.write_field(xm::kOperatingMode, 5), ErrorNumber::kNone);
  EXPECT_EQ(a.servo.register_value(xm::kPositionPGain), 800u);
  EXPECT_EQ(a.servo.register_value(xm::kPositionIGain), 0u);
  EXPECT_EQ(a.servo.register_value(xm::kPositionDGain), 0u);
  EXPECT_EQ(a.servo.register_value(xm::kProfileVelocity), 0u);
  EXPECT_EQ(a.servo.register_value(xm::kProfileAcceleration), 0u);
  EXPECT_EQ(a.servo.register_value(xm::kGoalCurrent), 600u) << "Goal Current resets to Current Limit";
  EXPECT_EQ(a.servo.register_value(xm::kGoalPwm), 885u) << "Goal PWM to PWM Limit";
}

// ---------------------------------------------------------------- controllers

TEST(SimServo, CurrentModeDrivesGoalCurrentThroughTheTorqueConstant) {
  for (const SimServoConfig& model : {xm430(), xm540()}) {
    Bench a(in_mode(xm::OperatingMode::kCurrent, model));
    ASSERT_EQ(a.write_field(xm::kGoalCurrent, -120), ErrorNumber::kNone);
    ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
    a.run_ms(5);
    const double expected_Nm = -120 * static_cast<double>(xm::kCurrentPerLsb_mA) * 1e-3 *
                               static_cast<double>(a.servo.spec().torque_constant_Nm_per_A);
    EXPECT_NEAR(a.plant.motors()[0].torque_command_Nm, expected_Nm, 1e-12);
    EXPECT_EQ(static_cast<std::int16_t>(a.read(xm::kPresentCurrent.address, 2)->value()), -120);
    EXPECT_LT(a.servo.register_signed(xm::kPresentVelocity), 0) << "the shaft turns the way it is pushed";
  }
}

TEST(SimServo, PositionPidConvergesOnTheTestPlant) {
  Bench a;
  ASSERT_EQ(a.write_field(xm::kGoalPosition, 2048 + 600), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  a.run_ms(20);
  EXPECT_GT(std::abs(a.servo.present_current_lsb()), 0);
  a.run_ms(1980);
  const auto present = static_cast<std::int32_t>(a.read(xm::kPresentPosition.address, 4)->value());
  EXPECT_NEAR(present, 2048 + 600, 2);
  EXPECT_NEAR(a.plant.motors()[0].position_rad, 600 * 2 * kPi / 4096, 2 * 2 * kPi / 4096);
  EXPECT_EQ(a.read(xm::kMoving.address, 1)->value(), 0u);
}

TEST(SimServo, IntegralGainRemovesTheSteadyStateErrorOfALoad) {
  const auto settle = [](std::uint16_t i_gain) {
    Bench a;
    a.plant.set_load_Nm(0, -0.5);
    EXPECT_EQ(a.write_field(xm::kPositionIGain, i_gain), ErrorNumber::kNone);
    EXPECT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
    a.run_ms(4000);
    return 2048 - a.servo.register_signed(xm::kPresentPosition);
  };
  // P alone: 0.5 N m / (800/128 LSB/tick * 2.69 mA * 1.78 N m/A) ~ 17 ticks of droop.
  EXPECT_GT(settle(0), 10);
  EXPECT_LE(std::abs(settle(2000)), 1);
}

TEST(SimServo, PresentPositionIsOneTurnInMode3AndMultiTurnInMode4) {
  Bench a;
  a.plant.motors()[0].position_rad = 2.5 * 2 * kPi;  // two and a half turns past zero
  a.run_ms(1);
  EXPECT_EQ(a.servo.register_signed(xm::kPresentPosition), (2048 + 2 * 4096 + 2048) % 4096);
  ASSERT_EQ(a.write_field(xm::kOperatingMode, 4), ErrorNumber::kNone);
  a.run_ms(1);
  EXPECT_EQ(a.servo.register_signed(xm::kPresentPosition), 2048 + 2 * 4096 + 2048);
  ASSERT_EQ(a.write_field(xm::kGoalPosition, 2048 + 4096 + 100), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  a.run_ms(3000);
  EXPECT_NEAR(a.servo.register_signed(xm::kPresentPosition), 2048 + 4096 + 100, 2)
      << "extended mode goes back turns";
  // Clear drops the whole turns (only while stopped).
  std::array<std::uint8_t, 16> out{};
  const auto r = dxl::encode_clear_multi_turn(1, out);
  EXPECT_EQ(a.transact(std::span(out).first(r.size_bytes))->number(), ErrorNumber::kNone);
  EXPECT_NEAR(a.servo.register_signed(xm::kPresentPosition), 2048 + 100, 2);
}

TEST(SimServo, ReverseDriveModeMirrorsTorqueAndPosition) {
  Bench a(in_mode(xm::OperatingMode::kCurrent));
  ASSERT_EQ(a.write_field(xm::kDriveMode, 1), ErrorNumber::kNone);
  a.plant.motors()[0].position_rad = 0.1;
  a.run_ms(1);
  EXPECT_LT(a.servo.register_signed(xm::kPresentPosition), 2048);
  ASSERT_EQ(a.write_field(xm::kGoalCurrent, 100), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  a.run_ms(1);
  EXPECT_LT(a.plant.motors()[0].torque_command_Nm, 0.0);
}

TEST(SimServo, Mode5CurrentNeverExceedsGoalCurrent) {
  Bench a(in_mode(xm::OperatingMode::kCurrentBasedPosition));
  ASSERT_EQ(a.write_field(xm::kGoalCurrent, 43), ErrorNumber::kNone);  // the SHC band of docs/shc.md
  ASSERT_EQ(a.write_field(xm::kGoalPosition, 2048 + 3000), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  int saturated_steps = 0;
  for (int step = 0; step < 500; ++step) {
    a.run_ms(1);
    const auto present = static_cast<std::int16_t>(a.read(xm::kPresentCurrent.address, 2)->value());
    ASSERT_LE(std::abs(present), 43) << "step " << step;
    saturated_steps += present == 43 ? 1 : 0;
  }
  EXPECT_GT(saturated_steps, 400) << "a 3000-tick error wants far more than 43 LSB";
  EXPECT_NEAR(a.servo.output_torque_Nm(),
              43 * static_cast<double>(xm::kCurrentPerLsb_mA) * 1e-3 *
                  static_cast<double>(core::kXm430W350.torque_constant_Nm_per_A),
              1e-12);
  // The same error in mode 3 is clamped only by Current Limit.
  Bench b;
  ASSERT_EQ(b.write_field(xm::kGoalPosition, 2048 + 1000), ErrorNumber::kNone);
  ASSERT_EQ(b.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  b.run_ms(1);
  EXPECT_GT(b.servo.present_current_lsb(), 43);
}

// ---------------------------------------------------------------- Bus Watchdog

TEST(SimServo, BusWatchdogExpiryStopsTheServoUntilCleared) {
  Bench a(in_mode(xm::OperatingMode::kCurrent));
  ASSERT_EQ(a.write_field(xm::kGoalCurrent, 200), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kBusWatchdog, 5), ErrorNumber::kNone);  // 100 ms
  for (int i = 0; i < 10; ++i) {                                      // talking every 90 ms keeps it alive
    a.run_ms(90);
    ASSERT_TRUE(a.ping(1));
  }
  EXPECT_FALSE(a.servo.bus_watchdog_expired());
  EXPECT_EQ(a.servo.present_current_lsb(), 200);
  a.run_ms(99);
  EXPECT_FALSE(a.servo.bus_watchdog_expired());
  a.run_ms(3);
  EXPECT_TRUE(a.servo.bus_watchdog_expired());
  EXPECT_EQ(a.servo.present_current_lsb(), 0) << "stopped";
  EXPECT_EQ(a.plant.motors()[0].torque_command_Nm, 0.0);
  EXPECT_EQ(a.read(xm::kBusWatchdog.address, 1)->value(), 0xFFu) << "reads -1";
  EXPECT_TRUE(a.servo.torque_enabled());
  EXPECT_EQ(a.write_field(xm::kGoalCurrent, 100), ErrorNumber::kDataRange) << "goal values are read-only";
  EXPECT_EQ(a.write_field(xm::kBusWatchdog, 5), ErrorNumber::kDataRange) << "only 0 clears";
  EXPECT_EQ(a.write_field(xm::kBusWatchdog, 0), ErrorNumber::kNone);
  EXPECT_FALSE(a.servo.bus_watchdog_expired());
  EXPECT_EQ(a.write_field(xm::kGoalCurrent, 100), ErrorNumber::kNone);
  a.run_ms(1);
  EXPECT_EQ(a.servo.present_current_lsb(), 100);
}

TEST(SimServo, BusWatchdogHoldsPositionInPositionModes) {
  Bench a;
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kBusWatchdog, 1), ErrorNumber::kNone);  // 20 ms
  ASSERT_EQ(a.write_field(xm::kGoalPosition, 2048 + 1500), ErrorNumber::kNone);
  a.run_ms(40);
  ASSERT_TRUE(a.servo.bus_watchdog_expired());
  const std::int32_t stopped_at = a.servo.register_signed(xm::kPresentPosition);
  a.run_ms(2000);
  EXPECT_LT(a.servo.register_signed(xm::kPresentPosition), 2048 + 1400) << "it did not go on to the goal";
  EXPECT_NEAR(a.servo.register_signed(xm::kPresentPosition), stopped_at, 150);
}

TEST(SimServo, BusWatchdogDoesNotRunWithTorqueOff) {
  Bench a;
  ASSERT_EQ(a.write_field(xm::kBusWatchdog, 1), ErrorNumber::kNone);
  a.run_ms(500);
  EXPECT_FALSE(a.servo.bus_watchdog_expired());
}

// ---------------------------------------------------------------- overload

TEST(SimServo, SustainedCurrentNearTheLimitTripsOverloadAndTorqueOff) {
  Bench a(in_mode(xm::OperatingMode::kCurrent), 0.01, 50.0);  // heavily damped: a stall, near enough
  ASSERT_EQ(a.write_field(xm::kGoalCurrent, 1193), ErrorNumber::kNone);
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  a.run_ms(1990);
  EXPECT_EQ(a.servo.hardware_error_status(), 0) << "not yet: the threshold is 2 s";
  EXPECT_EQ(a.servo.present_current_lsb(), 1193);
  a.run_ms(20);
  EXPECT_EQ(a.servo.hardware_error_status(), xm::kOverloadErrorBit);
  EXPECT_FALSE(a.servo.torque_enabled());
  EXPECT_EQ(a.servo.present_current_lsb(), 0);
  EXPECT_EQ(a.plant.motors()[0].torque_command_Nm, 0.0);
  const auto ping = a.ping(1);
  ASSERT_TRUE(ping);
  EXPECT_TRUE(dxl::hardware_alert(ping->error)) << "every status carries the alert bit";
  EXPECT_EQ(a.read(xm::kHardwareErrorStatus.address, 1)->value(), 0x20u);
  EXPECT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kResultFail) << "only a reboot re-enables";
  std::array<std::uint8_t, 16> out{};
  const auto r = dxl::encode_reboot(1, out);
  ASSERT_TRUE(a.transact(std::span(out).first(r.size_bytes)));
  EXPECT_EQ(a.servo.hardware_error_status(), 0);
  EXPECT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
}

TEST(SimServo, CurrentBelowTheOverloadThresholdOrWithOverloadNotSelectedNeverTrips) {
  Bench a(in_mode(xm::OperatingMode::kCurrent), 0.01, 50.0);
  ASSERT_EQ(a.write_field(xm::kGoalCurrent, 1050), ErrorNumber::kNone);  // 88 % of 1193
  ASSERT_EQ(a.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  a.run_ms(5000);
  EXPECT_EQ(a.servo.hardware_error_status(), 0);
  Bench b(in_mode(xm::OperatingMode::kCurrent), 0.01, 50.0);
  ASSERT_EQ(b.write_field(xm::kShutdown, 0x14), ErrorNumber::kNone);  // overheating | electrical shock only
  ASSERT_EQ(b.write_field(xm::kGoalCurrent, 1193), ErrorNumber::kNone);
  ASSERT_EQ(b.write_field(xm::kTorqueEnable, 1), ErrorNumber::kNone);
  b.run_ms(5000);
  EXPECT_EQ(b.servo.hardware_error_status(), 0);
  EXPECT_TRUE(b.servo.torque_enabled());
}

}  // namespace
}  // namespace airec::sim
