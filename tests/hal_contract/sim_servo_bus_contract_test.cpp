// The ServoBus contract on sim_hal's simulated bus: three SimServos (IDs 1..3, Return Delay 0) on an inertia
// plant, virtual time, so every duration is asserted exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "inertia_plant.hpp"
#include "servo_bus_contract.hpp"

namespace airec::hal_contract {
namespace {

// The Baud Rate register value of a rate the suite uses (the servos must listen at the bus's rate).
bool baud_register(std::uint32_t bps, dxl::xm::BaudRate& out) {
  for (std::uint8_t r = 0; r <= static_cast<std::uint8_t>(dxl::xm::BaudRate::k4M5); ++r) {
    if (sim::baud_rate_bps(r) == bps) {
      out = static_cast<dxl::xm::BaudRate>(r);
      return true;
    }
  }
  return false;
}

class SimServoBusBackend {
 public:
  using Bus = sim::SimServoBus;
  static constexpr bool kVirtualTime = true;
  static constexpr std::uint64_t kRealTimeSlack_ns = 0;
  // A held answer starts kHoldBack_ns late (the bus's late fault), well after this wait.
  static constexpr std::uint64_t kShortWait_ns = 100'000;
  static constexpr bool kSendDropsStaleInput = false;  // flush_input() is the caller's (docs/sim_hal.md)
  static constexpr bool kWireTimeObservable = true;
  static constexpr bool kPassesLineEcho = false;  // the bus models no adapter, so no echo
  static constexpr std::array<const char*, 1> kFailures{
      "no line rate (baud 0): the transmitter cannot clock"};

  explicit SimServoBusBackend(std::uint32_t baud_bps)
      : plant_(kPeerIds.size(), 0.01, 0.5), world_(plant_), bus_(world_, sim::SimServoBusConfig{baud_bps}) {
    dxl::xm::BaudRate reg{};
    if (!baud_register(baud_bps, reg)) {
      why_not_ = "no Baud Rate register value for " + std::to_string(baud_bps) + " bps";
      return;
    }
    for (std::size_t i = 0; i < kPeerIds.size(); ++i) {
      sim::SimServoConfig c;
      c.id = kPeerIds[i];
      c.baud_rate = reg;
      c.return_delay_time_2us = 0;
      c.firmware_version = kPeerFirmware;
      servos_.push_back(std::make_unique<sim::SimServo>(c));
      if (!world_.attach(*servos_.back(), i)) why_not_ = "servo " + std::to_string(c.id) + " not attached";
      bus_.attach(*servos_.back());
    }
  }

  Bus& bus() { return bus_; }
  bool ready() { return why_not_.empty(); }
  std::string why_not() const { return why_not_; }
  std::uint64_t now_ns() { return world_.now_ns(); }

  void hold_replies() {
    sim::FaultConfig late;
    late.late_probability = 1.0;
    late.late_extra_ns = kHoldBack_ns;
    for (std::size_t i = 0; i < servos_.size(); ++i) bus_.set_faults(i, late);
  }
  void release_replies() {
    for (std::size_t i = 0; i < servos_.size(); ++i) bus_.set_faults(i, sim::FaultConfig{});
  }
  bool wait_until_arrived(std::size_t n) {
    // Byte time by byte time, so the clock stops where the n-th byte arrives (give or take one byte).
    const std::uint64_t step_ns = std::max<std::uint64_t>(1, bus_.wire_time_ns(1));
    const std::uint64_t give_up_ns = world_.now_ns() + 100'000'000;
    while (bus_.arrived_bytes() < n) {
      if (world_.now_ns() >= give_up_ns) return false;
      world_.advance_by(step_ns);
    }
    return true;
  }
  void fail(std::size_t) { bus_.set_baud_rate(0); }

 private:
  static constexpr std::uint64_t kHoldBack_ns = 1'000'000;
  static_assert(kHoldBack_ns > kShortWait_ns);

  sim::testing::InertiaPlant plant_;
  sim::World world_;
  sim::SimServoBus bus_;
  std::vector<std::unique_ptr<sim::SimServo>> servos_;
  std::string why_not_;
};

static_assert(ServoBusBackend<SimServoBusBackend>);

INSTANTIATE_TYPED_TEST_SUITE_P(ServoBusOnSimServoBus, ServoBusContract, SimServoBusBackend);

}  // namespace
}  // namespace airec::hal_contract
