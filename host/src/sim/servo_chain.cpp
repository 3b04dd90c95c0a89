#include "sim/servo_chain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "airec/sim/inertia_plant.hpp"
#include "airec/sim/mujoco_plant.hpp"

namespace airec::host {
namespace {

// A free servo's load: a light link on the horn, the servo tests' typical arm-link numbers (0.01 kg m^2 at
// the output shaft, 0.5 N m s/rad), so that a position step settles in a few hundred ms as on a bench.
constexpr double kFreeInertia_kg_m2 = 0.01;
constexpr double kFreeDamping_Nm_s_per_rad = 0.5;

dxl::xm::BaudRate baud_register(std::uint32_t bps) {
  for (std::uint8_t r = 0; r <= 7; ++r)
    if (sim::baud_rate_bps(r) == bps) return static_cast<dxl::xm::BaudRate>(r);
  throw std::invalid_argument("baud rate " + std::to_string(bps) +
                              " is not a Dynamixel rate (9600, 57600, 115200, 1000000, 2000000, 3000000, "
                              "4000000, 4500000)");
}

}  // namespace

std::vector<std::string> chain_actuator_names(ServoChainArm arm) {
  switch (arm) {
    case ServoChainArm::kNone:
      return {};
    case ServoChainArm::kLeader:
      return sim::leader_actuator_names();
    case ServoChainArm::kFollower:  // models/follower_arm.xml's motors: the tandem shoulder's two first
      return {"joint1_a", "joint1_b", "joint2", "joint3", "joint4",
              "joint5",   "joint6",   "joint7", "joint8", "gripper_finger"};
  }
  return {};
}

std::vector<sim::ServoModel> chain_default_models(ServoChainArm arm) {
  using sim::ServoModel;
  if (arm == ServoChainArm::kFollower) {  // as on the robot (models/follower_arm.xml's comments)
    std::vector<ServoModel> m(10, ServoModel::kXm430W350);
    std::fill(m.begin(), m.begin() + 5, ServoModel::kXm540W150);
    return m;
  }
  return std::vector<ServoModel>(arm == ServoChainArm::kLeader ? 9 : 0, ServoModel::kXm430W350);
}

const char* to_string(sim::ServoModel model) {
  return model == sim::ServoModel::kXm540W150 ? "XM540-W150" : "XM430-W350";
}

// The plant with a hand on it: after every physics step the held joints are set back to the pose, at rest,
// whatever the motors did during the step (the hand is far stiffer than any servo); the servos then sense
// exactly the pose.
class ServoChain::HandHeldPlant final : public sim::ArmPlant {
 public:
  explicit HandHeldPlant(std::unique_ptr<sim::InertiaPlant> free)
      : free_(std::move(free)), inner_(free_.get()) {}
  explicit HandHeldPlant(std::unique_ptr<sim::MujocoArmPlant> arm)
      : arm_(std::move(arm)), inner_(arm_.get()) {}

  std::span<sim::MotorPort> motors() override { return inner_->motors(); }
  double timestep_s() const override { return inner_->timestep_s(); }
  double time_s() const override { return inner_->time_s(); }
  void step() override {
    inner_->step();
    if (!held_.empty()) pin(held_);
  }

  void hold(std::span<const double> joint_rad) {
    const std::size_t ports = inner_->motors().size();
    if (joint_rad.size() != ports)
      throw std::invalid_argument("a pose has one angle per actuator: " + std::to_string(ports) + ", not " +
                                  std::to_string(joint_rad.size()));
    pin(joint_rad);  // validates (and throws) before anything is held
    held_.assign(joint_rad.begin(), joint_rad.end());
  }
  void release() { held_.clear(); }
  bool held() const { return !held_.empty(); }
  const sim::MujocoArmPlant* arm() const { return arm_.get(); }

 private:
  void pin(std::span<const double> joint_rad) {
    if (arm_) return arm_->set_port_joints(joint_rad);
    for (const double q : joint_rad)
      if (!std::isfinite(q)) throw std::out_of_range("a pose angle is not a finite number");
    const std::span<sim::MotorPort> ports = free_->motors();
    for (std::size_t i = 0; i < ports.size(); ++i) {
      ports[i].position_rad = joint_rad[i];
      ports[i].velocity_rad_s = 0.0;
    }
  }

  std::unique_ptr<sim::InertiaPlant> free_;
  std::unique_ptr<sim::MujocoArmPlant> arm_;
  sim::ArmPlant* inner_;
  std::vector<double> held_;
};

ServoChain::ServoChain(const ServoChainOptions& o) : names_(chain_actuator_names(o.arm)) {
  // Every servo's EEPROM as it comes to the simulation, and the port it drives.
  std::vector<sim::SimServoConfig> configs;
  std::size_t ports = names_.size();
  const std::vector<sim::ServoModel> robot_models = chain_default_models(o.arm);
  if (!o.bench.empty()) {
    std::size_t next = 0;
    for (const BenchServo& b : o.bench) {
      if (b.id > 252) throw std::invalid_argument("ID " + std::to_string(b.id) + " is outside 0..252");
      if (b.mount_direction != 1 && b.mount_direction != -1)
        throw std::invalid_argument("a mounting direction is 1 or -1, not " +
                                    std::to_string(b.mount_direction));
      const std::size_t port = b.actuator >= 0 ? static_cast<std::size_t>(b.actuator) : next;
      next = port + 1;
      if (o.arm != ServoChainArm::kNone && port >= names_.size())
        throw std::invalid_argument("actuator " + std::to_string(port) + ": the arm has " +
                                    std::to_string(names_.size()) + " actuators (0.." +
                                    std::to_string(names_.size() - 1) + ")");
      if (std::find(ports_.begin(), ports_.end(), port) != ports_.end())
        throw std::invalid_argument("two servos on actuator " + std::to_string(port));
      sim::SimServoConfig c;
      c.model = b.model;
      c.id = b.id;
      c.baud_rate = baud_register(b.baud_bps);
      c.return_delay_time_2us = o.return_delay_2us;
      c.mount_zero_ticks = b.mount_zero_ticks;
      c.mount_direction = b.mount_direction;
      configs.push_back(c);
      ports_.push_back(port);
      models_.push_back(b.model);
      connected_.push_back(b.connected);
    }
    if (o.arm == ServoChainArm::kNone) ports = *std::max_element(ports_.begin(), ports_.end()) + 1;
  } else {
    std::vector<std::uint8_t> ids = o.ids;
    if (o.arm == ServoChainArm::kNone) ports = std::max<std::size_t>(ids.size(), 1);
    if (ids.empty())
      for (std::size_t i = 0; i < ports; ++i) ids.push_back(static_cast<std::uint8_t>(i + 1));
    if (ids.size() > ports)
      throw std::invalid_argument(std::to_string(ids.size()) + " servos, but the arm has " +
                                  std::to_string(ports) + " actuators");
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] > 252) throw std::invalid_argument("ID " + std::to_string(ids[i]) + " is outside 0..252");
      if (std::count(ids.begin(), ids.end(), ids[i]) > 1)
        throw std::invalid_argument("ID " + std::to_string(ids[i]) + " is given twice");
    }
    models_ = o.models.empty() ? robot_models : o.models;
    models_.resize(ids.size(), models_.empty() ? sim::ServoModel::kXm430W350 : models_.back());
    const dxl::xm::BaudRate baud = baud_register(o.baud_bps);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      sim::SimServoConfig c;
      c.model = models_[i];
      c.id = ids[i];
      c.baud_rate = baud;
      c.return_delay_time_2us = o.return_delay_2us;
      configs.push_back(c);
      ports_.push_back(i);
      connected_.push_back(true);
    }
  }

  if (o.arm == ServoChainArm::kNone) {
    plant_ = std::make_unique<HandHeldPlant>(
        std::make_unique<sim::InertiaPlant>(ports, kFreeInertia_kg_m2, kFreeDamping_Nm_s_per_rad));
    for (std::size_t i = 0; i < ports; ++i) names_.push_back("free" + std::to_string(i + 1));
  } else {
    sim::MujocoPlantConfig c;
    c.mjcf_path = std::string(AIREC_MODELS_DIR) +
                  (o.arm == ServoChainArm::kLeader ? "/leader_arm.xml" : "/follower_arm.xml");
    c.actuator_names = names_;
    c.mass_perturbation = o.mass_perturbation;
    plant_ = std::make_unique<HandHeldPlant>(std::make_unique<sim::MujocoArmPlant>(c));
  }
  world_ = std::make_unique<sim::World>(*plant_);
  sim::SimServoBusConfig bus;
  bus.baud_rate_bps = o.bench.empty() ? o.baud_bps : o.bench.front().baud_bps;
  // Whether a real chain's later servos answer a Sync Read after a silent one is not documented
  // (docs/sim_hal.md): the conservative reading, as everywhere in the simulation.
  bus.silent_servo = sim::SilentServoPolicy::kStopAtSilentServo;
  bus_ = std::make_unique<sim::SimServoBus>(*world_, bus);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    configs[i].current_noise_std_lsb = o.current_noise_std_lsb;
    configs[i].noise_seed = (o.mass_perturbation.seed + 1) * 1000 + i;
    servos_.push_back(std::make_unique<sim::SimServo>(configs[i]));
    if (!world_->attach(*servos_.back(), ports_[i]))
      throw std::invalid_argument("cannot attach servo " + std::to_string(i));
    sim::FaultConfig line;
    line.vanished = !connected_[i];
    bus_->attach(*servos_.back(), line);
  }
}

std::size_t ServoChain::actuator_count() const {
  return plant_->motors().size();
}

void ServoChain::set_connected(std::size_t servo, bool connected) {
  if (servo >= servos_.size())
    throw std::out_of_range("servo " + std::to_string(servo + 1) + ": the chain has " +
                            std::to_string(servos_.size()));
  if (connected_[servo] == connected) return;
  connected_[servo] = connected;
  // Unplugged: the supply goes with the data (torque off, RAM lost); plugged in: power-on.
  servos_[servo]->power_cycle(world_->now_ns());
  sim::FaultConfig line;
  line.vanished = !connected;
  bus_->set_faults(servo, line);
}

void ServoChain::power_cycle(std::size_t servo) {
  if (servo >= servos_.size())
    throw std::out_of_range("servo " + std::to_string(servo + 1) + ": the chain has " +
                            std::to_string(servos_.size()));
  servos_[servo]->power_cycle(world_->now_ns());
}

void ServoChain::power_cycle_all() {
  for (std::size_t i = 0; i < servos_.size(); ++i) power_cycle(i);
}

void ServoChain::hold_pose(std::span<const double> joint_rad) {
  plant_->hold(joint_rad);
  world_->sense_now();
}

void ServoChain::release_pose() {
  plant_->release();
}

bool ServoChain::pose_held() const {
  return plant_->held();
}

ServoChain::~ServoChain() = default;

std::uint64_t ServoChain::exchange(std::span<const std::uint8_t> request, std::vector<std::uint8_t>& answer) {
  bus_->send(request);
  // Everything the servos scheduled, in arrival order; the world moves to the last byte's arrival (receive()
  // returns when its buffer is full), the physics with it.
  const std::size_t pending = bus_->pending_bytes();
  if (pending == 0) return world_->now_ns();
  const std::size_t start = answer.size();
  answer.resize(start + pending);
  // The deadline only bounds a chain that scheduled bytes it never delivers (none does): 1 s is far beyond
  // any answer (a Sync Read of 253 servos at 9600 bps with 508 us delays is ~0.4 s).
  const std::size_t got = bus_->receive(std::span(answer).subspan(start), world_->now_ns() + 1'000'000'000);
  answer.resize(start + got);
  return world_->now_ns();
}

const sim::MujocoArmPlant* ServoChain::arm_plant() const {
  return plant_->arm();
}

}  // namespace airec::host
