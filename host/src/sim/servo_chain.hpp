// A chain of simulated Dynamixel servos for `airec sim servos`: sim_hal's SimServos on a SimServoBus, on the
// MuJoCo leader or follower arm (one servo per actuator, as on the robot) or free (each on its own damped
// inertia: servos on a bench). Bytes in, the chain's answer bytes out, every byte answered by SimServo itself
// (Protocol 2.0 status packets, CRC, Sync/Fast Sync/Bulk reads) at the time the bus says. No OS code here:
// the caller owns the clock and the pty (servo_pty.hpp); the chain's virtual time is what it is given.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "airec/sim/arm_plant.hpp"
#include "airec/sim/mujoco_plant.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"

namespace airec::host {

enum class ServoChainArm : std::uint8_t { kNone, kLeader, kFollower };

// One servo of a bench chain: as it comes out of its box (or as a previous session left it), mounted on one
// of the arm's actuators (or on its own free shaft), plugged in or not.
struct BenchServo {
  std::uint8_t id = 1;              // the factory's
  std::uint32_t baud_bps = 57'600;  // the factory's
  sim::ServoModel model = sim::ServoModel::kXm430W350;
  std::int64_t mount_zero_ticks = 2048;  // its multi-turn encoder count at joint 0 (sim::SimServoConfig)
  std::int8_t mount_direction = 1;       // -1: counts up as the joint angle goes down
  bool connected = true;                 // its cable plugged into the bus (power and data)
  int actuator = -1;  // the arm actuator (or free shaft) it drives; -1: the previous one's + 1
};

struct ServoChainOptions {
  ServoChainArm arm = ServoChainArm::kNone;
  // Empty: one servo per actuator of the arm (9 on the leader, 10 on the follower), IDs 1..n; 1 servo (ID 1)
  // with no arm. Otherwise the IDs, servo i on the arm's actuator i.
  std::vector<std::uint8_t> ids;
  // Empty: the robot's per actuator (XM540-W150 on the follower's shoulder and elbow, XM430-W350 elsewhere);
  // with no arm XM430-W350.
  std::vector<sim::ServoModel> models;
  std::uint32_t baud_bps = 57'600;      // the factory default; every servo's Baud Rate register
  std::uint8_t return_delay_2us = 250;  // the factory 500 us
  // Non-empty: a bench chain, replacing ids/models/baud_bps: these servos, each with its own ID and baud
  // rate (repeated IDs and mixed rates allowed: that is what a bench of new servos is), Operating Mode 3.
  // With no arm, one free shaft per actuator index used (at least one per servo).
  std::vector<BenchServo> bench;
  // The arm as built (sim::MassPerturbation; seed 0: as drawn) and the Present Current reading's noise
  // (sim::SimServoConfig::current_noise_std_lsb, each servo its own stream): the gravity calibration's
  // simulated arm (docs/calibration.md).
  sim::MassPerturbation mass_perturbation{};
  double current_noise_std_lsb = 0.0;
};

// What the options mean for an arm: its actuators' names and the robot's servo models, in port order.
std::vector<std::string> chain_actuator_names(ServoChainArm arm);
std::vector<sim::ServoModel> chain_default_models(ServoChainArm arm);
const char* to_string(sim::ServoModel model);

class ServoChain {
 public:
  // Throws std::invalid_argument for options that cannot be built (more IDs than the arm has actuators, a
  // repeated or out-of-range ID outside a bench, a baud rate that is no Dynamixel rate, two bench servos on
  // one actuator) and sim::PlantLoadError for a model that does not load.
  explicit ServoChain(const ServoChainOptions& options);
  ~ServoChain();

  // Physics and servos up to t_ns (virtual time; a time in the past does nothing).
  void advance_to(std::uint64_t t_ns) { world_->advance_to(t_ns); }
  // Bytes from the host, starting now (after their wire time at the bus's rate); whatever the servos answer
  // is appended to `answer`. Returns the virtual time the last answer byte arrives (now, when none).
  std::uint64_t exchange(std::span<const std::uint8_t> request, std::vector<std::uint8_t>& answer);
  // The host side's rate (the client's serial settings): the servos hear only at their own.
  void set_host_baud(std::uint32_t bps) { bus_->set_baud_rate(bps); }
  std::uint32_t host_baud() const { return bus_->baud_rate(); }

  std::uint64_t now_ns() const { return world_->now_ns(); }
  std::size_t servo_count() const { return servos_.size(); }
  const sim::SimServo& servo(std::size_t i) const { return *servos_[i]; }
  sim::ServoModel model(std::size_t i) const { return models_[i]; }
  const std::vector<std::string>& actuator_names() const { return names_; }
  const sim::SimServoBusStats& bus_stats() const { return bus_->stats(); }
  // The actuator (port) servo i drives.
  std::size_t actuator_of(std::size_t i) const { return ports_[i]; }
  std::size_t actuator_count() const;

  // ---- the bench: what a person does to the servos (servo = index in the chain's servo order) ----
  // Plugs the servo's cable in or out. Its cable carries the supply too: unplugged it hears and sends
  // nothing and is unpowered (torque off); plugging it in powers it on (SimServo::power_cycle: RAM defaults,
  // the turn count restarted within one turn). Its EEPROM and its shaft stay as they are. Throws
  // std::out_of_range for a servo that does not exist.
  void set_connected(std::size_t servo, bool connected);
  bool connected(std::size_t servo) const { return connected_.at(servo); }
  // Supply cut and restored (SimServo::power_cycle); a disconnected servo is unpowered already.
  void power_cycle(std::size_t servo);
  void power_cycle_all();
  // A hand holds the arm's actuated joints at joint_rad (one per actuator, in actuator order; a port with
  // gear -1 reads -joint_rad) from now until release_pose(), whatever the motors do: each physics step ends
  // with the joints set there at rest, so the servos' encoders read exactly the pose (at once, and after
  // every step). Free shafts are set the same way. Throws std::invalid_argument for a wrong count and
  // std::out_of_range for an angle outside a joint's range.
  void hold_pose(std::span<const double> joint_rad);
  void release_pose();
  bool pose_held() const;
  // The MuJoCo arm (the truth the tests compare with: its gravity_torque_Nm() at the present posture, with
  // the perturbed masses); nullptr for free servos.
  const sim::MujocoArmPlant* arm_plant() const;

 private:
  class HandHeldPlant;
  void build_bench(const ServoChainOptions& options);

  std::unique_ptr<HandHeldPlant> plant_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::SimServoBus> bus_;
  std::vector<std::unique_ptr<sim::SimServo>> servos_;
  std::vector<sim::ServoModel> models_;
  std::vector<std::string> names_;
  std::vector<std::size_t> ports_;  // servo i drives ports_[i]
  std::vector<bool> connected_;
};

}  // namespace airec::host
