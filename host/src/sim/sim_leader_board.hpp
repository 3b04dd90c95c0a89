// The simulated leader controller board: sim_hal's parts as firmware::LeaderBoard asks for them, so the host
// simulator runs the firmware's own boot and run sequence (firmware::LeaderMain,
// firmware/app/leader_main.hpp), not a copy of it. The servo bus is the caller's (sim::SimServoBus on a
// sim::World, servos attached); the board adds what a real board has besides: a watchdog that counts its
// kicks, the host link's CAN port on an in-memory bus of its own (leader_can(): a test adds the host's port
// there), the calibration blob's bytes and the settings, and the period's pacing in virtual time.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "airec/link/leader_link.hpp"
#include "airec/sim/can_bus.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "app/leader_main.hpp"

namespace airec::host {

struct CountingWatchdog {
  std::uint64_t kicks = 0;
  void kick() { ++kicks; }
};

class SimLeaderBoard {
 public:
  using Clock = sim::VirtualClock;
  using Watchdog = CountingWatchdog;
  using ServoBus = sim::SimServoBus;
  using HostCan = sim::CanBusPort;

  static constexpr std::uint64_t kPeriod_ns = 1'000'000;  // 1 kHz, as the boards' SysTick

  // host_bus: the CAN bus the host link's port goes on (the simulator's shared leader bus, which both
  // leaders and the bridge are on); nullptr: a bus of the board's own (leader_can()).
  SimLeaderBoard(sim::World& world, sim::SimServoBus& bus, std::vector<std::uint8_t> blob,
                 const firmware::LeaderBootSettings& settings, link::Arm arm = link::Arm::kLeft,
                 sim::CanBus* host_bus = nullptr)
      : world_(world),
        bus_(bus),
        blob_(std::move(blob)),
        settings_(settings),
        arm_(arm),
        host_port_((host_bus != nullptr ? *host_bus : leader_can_)
                       .add_port(256, arm == link::Arm::kLeft ? "left leader" : "right leader")) {}

  SimLeaderBoard(const SimLeaderBoard&) = delete;
  SimLeaderBoard& operator=(const SimLeaderBoard&) = delete;

  Clock& clock() { return world_.clock(); }
  Watchdog& watchdog() { return watchdog_; }
  const Watchdog& watchdog() const { return watchdog_; }
  ServoBus& servo_bus() { return bus_; }
  HostCan& host_can() { return host_port_; }
  std::span<const std::uint8_t> calibration_blob() { return blob_; }
  link::Arm arm_side() { return arm_; }
  firmware::LeaderBootSettings boot_settings() { return settings_; }
  void start_watchdog() {}  // it only counts
  // The loop's first period starts when the boot (the servo setup's bus traffic) has ended.
  void begin_loop() { next_tick_ns_ = world_.now_ns(); }
  bool host_link_ready() { return true; }
  // Each period starts at its scheduled time (or late, if the last one overran) and runs to its end; physics
  // advances with the bus traffic in between.
  void wait_for_next_tick() {
    next_tick_ns_ += kPeriod_ns;
    world_.advance_to(next_tick_ns_);
  }

  sim::CanBus& leader_can() { return leader_can_; }
  // When the current period started (its scheduled time): the servos are read from here on.
  std::uint64_t period_start_ns() const { return next_tick_ns_; }

 private:
  sim::World& world_;
  sim::SimServoBus& bus_;
  std::vector<std::uint8_t> blob_;
  firmware::LeaderBootSettings settings_;
  link::Arm arm_;
  CountingWatchdog watchdog_;
  sim::CanBus leader_can_;
  sim::CanBusPort& host_port_;
  std::uint64_t next_tick_ns_ = 0;
};
static_assert(firmware::LeaderBoard<SimLeaderBoard>);

}  // namespace airec::host
