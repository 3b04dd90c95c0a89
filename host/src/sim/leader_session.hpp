// A simulated leader session (the HAL-in-the-loop rig): the leader application of firmware/app (LeaderApp
// over DxlJointBus, i.e. the core and the Dynamixel codec) runs at 1 kHz of virtual time against sim_hal
// through the HAL only: simulated XM430 servos answering real protocol bytes on a half-duplex bus with wire
// time, moving the MuJoCo leader arm, held by a simulated operator. Deterministic: the same seeds give
// bit-identical traces.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "airec/dxl/servo_setup.hpp"
#include "airec/sim/mujoco_plant.hpp"
#include "airec/sim/operator.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "app/dxl_joint_bus.hpp"
#include "app/leader_app.hpp"
#include "app/leader_arm_table.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec::host {

// The leader's working posture (upper arm forward, elbow bent, wrist off its straight line): the neutral
// posture of these tests. Not gravity-neutral, so the core's gravity feed-forward or the operator carries
// the arm's weight.
inline const std::array<double, 8> kWorkPosture_rad = {-0.5, 0.15, 0.3, -1.2, 0.2, -0.4, 0.15, 0.1};

struct CountingWatchdog {
  std::uint64_t kicks = 0;
  void kick() { ++kicks; }
};

struct LeaderSessionOptions {
  std::uint8_t return_delay_2us = 0;
  dxl::ReadMode read_mode = dxl::ReadMode::kFastSyncRead;          // the leader firmware's default read
  dxl::xm::OperatingMode mode = dxl::xm::OperatingMode::kCurrent;  // kCurrentBasedPosition: servo-native SHC
  bool gravity_feedforward = true;
  bool shc_enabled = true;
  std::array<double, 8> start_rad = kWorkPosture_rad;
  std::uint64_t fault_seed = 1;
  // The ninth servo is on the MuJoCo arm's gripper trigger; true reads it for the host link (the
  // LeaderState's last slot), as the firmware does. false: a leader without a trigger (the servo stays on the
  // bus, unread as a trigger; the link sends NaN there).
  bool has_trigger = true;
  // What a trigger reading may be: the firmware's bounds unless a test narrows them.
  firmware::TriggerBounds trigger_bounds = firmware::leader_trigger_bounds(
      firmware::AppSettings{}.reach_margin_rad, firmware::AppSettings{}.velocity_bound_factor);
};

class LeaderSession {
 public:
  static constexpr int kJoints = 8;
  static constexpr std::size_t kServos = 9;  // 8 joints + the gripper trigger, IDs 1..9
  static_assert(firmware::kLeaderTrigger.servo_id == kServos, "the trigger's servo is the last");

  explicit LeaderSession(const LeaderSessionOptions& options = {})
      : options_(options),
        world_(plant_),
        bus_(world_, bus_config(options)),
        joint_bus_(bus_, world_.clock()),
        app_(world_.clock(), watchdog_, joint_bus_) {
    std::vector<sim::JointAngle> start;
    for (int i = 0; i < kJoints; ++i)
      start.push_back({"joint" + std::to_string(i + 1), options.start_rad[static_cast<std::size_t>(i)]});
    plant_.set_posture(start);
    for (std::size_t i = 0; i < kServos; ++i) {
      sim::SimServoConfig c;
      c.id = static_cast<std::uint8_t>(i + 1);
      servos_[i] = std::make_unique<sim::SimServo>(c);  // factory Return Delay (500 us) until set up
      if (!world_.attach(*servos_[i], i)) throw std::runtime_error("cannot attach servo");
      bus_.attach(*servos_[i]);
    }
    load_model();
    setup_servos();
    configure_app();
  }

  // The loop: each tick starts at its scheduled time (or late, if the last one overran) and runs to its end;
  // physics advances with the bus traffic in between.
  void run_ticks(int ticks) {
    for (int k = 0; k < ticks; ++k) {
      next_tick_ns_ += 1'000'000;
      world_.advance_to(next_tick_ns_);
      app_.tick();
      if (on_tick_) on_tick_();
    }
  }

  void attach_operator(const sim::OperatorConfig& config, sim::TaskPath path) {
    operator_ = std::make_unique<sim::SimulatedOperator>(plant_, config);
    plant_.set_operator(operator_.get());
    operator_->grab(plant_, std::move(path));
  }

  void set_on_tick(std::function<void()> f) { on_tick_ = std::move(f); }

  std::array<double, 8> joint_positions_rad() const {
    std::array<double, 8> q{};
    const auto p = plant_.joint_positions_rad();
    for (std::size_t i = 0; i < 8; ++i)
      q[i] = p[static_cast<std::size_t>(plant_.dof_of_joint("joint" + std::to_string(i + 1)))];
    return q;
  }
  // The trigger's angle in the plant (rad, 0 released .. 0.6 squeezed).
  double trigger_position_rad() const {
    return plant_
        .joint_positions_rad()[static_cast<std::size_t>(plant_.dof_of_joint(firmware::kLeaderTrigger.name))];
  }
  float limit_Nm(int joint) const { return config_.shc.joints[static_cast<std::size_t>(joint)].limit_Nm; }

  sim::MujocoArmPlant& plant() { return plant_; }
  sim::World& world() { return world_; }
  sim::SimServoBus& bus() { return bus_; }
  sim::SimServo& servo(std::size_t i) { return *servos_[i]; }
  sim::SimulatedOperator* hand() { return operator_.get(); }
  auto& app() { return app_; }
  const LeaderSessionOptions& options() const { return options_; }
  auto& joint_bus() { return joint_bus_; }
  const core::LeaderCoreConfig<float>& core_config() const { return config_; }
  const core::ArmModel<float>& model() const { return model_; }
  const CountingWatchdog& watchdog() const { return watchdog_; }

 private:
  static sim::SimServoBusConfig bus_config(const LeaderSessionOptions& o) {
    sim::SimServoBusConfig c;
    c.fault_seed = o.fault_seed;
    return c;
  }

  void load_model() {
    const auto r = host::load_urdf_arm_file(AIREC_MODELS_DIR "/leader_arm.urdf");
    if (!r.ok) throw std::runtime_error(r.error);
    model_ = r.arm.model.cast<float>();
    config_.actuators.fill(core::kXm430W350);
    core::JointVec<float> neutral = core::JointVec<float>::Zero();
    for (int i = 0; i < kJoints; ++i)
      neutral[i] = static_cast<float>(kWorkPosture_rad[static_cast<std::size_t>(i)]);
    config_.shc = core::default_shc_config<float>(kJoints, config_.actuators, neutral);
    config_.shc.gravity_feedforward = options_.gravity_feedforward;
  }

  void setup_servos() {
    dxl::ServoConfigurator<sim::SimServoBus, sim::VirtualClock> setup(bus_, world_.clock());
    for (std::size_t i = 0; i < kServos; ++i) {
      dxl::ServoSetup s;
      s.id = static_cast<std::uint8_t>(i + 1);
      s.expected_model = dxl::xm::kModelXm430W350;
      s.return_delay_2us = options_.return_delay_2us;
      s.mode = i < static_cast<std::size_t>(kJoints) ? options_.mode : dxl::xm::OperatingMode::kCurrent;
      s.bus_watchdog_20ms = 0;  // the tests stop and start the loop; the watchdog has its own test
      if (s.mode == dxl::xm::OperatingMode::kCurrentBasedPosition) {
        const auto k = i;
        const auto native =
            core::native_shc_settings<float>(core::kXm430W350, core::ServoAngleMap{}, config_.shc.joints[k],
                                             config_.shc.neutral_rad[static_cast<int>(k)], 0.0f, false);
        s.position_p_gain = native.position_p_gain;
        s.goal_current_lsb = native.goal_current_lsb;
        s.goal_position_ticks = native.goal_position_ticks;
      }
      const dxl::SetupResult r = setup.configure(s);
      if (!r.ok)
        throw std::runtime_error("servo " + std::to_string(i + 1) + " setup failed at " +
                                 dxl::to_string(r.failed_step));
    }
    next_tick_ns_ = world_.now_ns();
  }

  void configure_app() {
    firmware::DxlJointBusConfig jb;
    jb.joint_count = kJoints;
    for (std::size_t i = 0; i < kServos; ++i) ids_[i] = static_cast<std::uint8_t>(i + 1);
    jb.ids = ids_;
    jb.read_mode = options_.read_mode;
    jb.return_delay_us = 2u * options_.return_delay_2us;
    jb.has_trigger = options_.has_trigger;
    jb.angle_maps[static_cast<std::size_t>(kJoints)] = firmware::kLeaderTrigger.angle_map;
    jb.trigger_bounds = options_.trigger_bounds;
    if (joint_bus_.configure(jb) != dxl::Result::kOk) throw std::runtime_error("joint bus configure");
    if (app_.configure(model_, config_) != core::Status::kOk) throw std::runtime_error("app configure");
    app_.set_shc_enabled(options_.shc_enabled);
  }

  using JointBus = firmware::DxlJointBus<sim::SimServoBus, sim::VirtualClock>;

  LeaderSessionOptions options_;
  sim::MujocoArmPlant plant_;
  sim::World world_;
  sim::SimServoBus bus_;
  std::array<std::unique_ptr<sim::SimServo>, kServos> servos_{};
  std::array<std::uint8_t, kServos> ids_{};
  core::ArmModel<float> model_{};
  core::LeaderCoreConfig<float> config_{};
  CountingWatchdog watchdog_;
  JointBus joint_bus_;
  firmware::LeaderApp<sim::VirtualClock, CountingWatchdog, JointBus> app_;
  std::unique_ptr<sim::SimulatedOperator> operator_;
  std::function<void()> on_tick_;
  std::uint64_t next_tick_ns_ = 0;
};

}  // namespace airec::host
