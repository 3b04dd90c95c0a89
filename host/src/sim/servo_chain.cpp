#include "sim/servo_chain.hpp"

#include <algorithm>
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

ServoChain::ServoChain(const ServoChainOptions& o) : names_(chain_actuator_names(o.arm)) {
  std::vector<std::uint8_t> ids = o.ids;
  const std::size_t ports =
      o.arm == ServoChainArm::kNone ? std::max<std::size_t>(ids.size(), 1) : names_.size();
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
  models_ = o.models.empty() ? chain_default_models(o.arm) : o.models;
  models_.resize(ids.size(), models_.empty() ? sim::ServoModel::kXm430W350 : models_.back());
  if (o.arm == ServoChainArm::kNone) {
    plant_ = std::make_unique<sim::InertiaPlant>(ids.size(), kFreeInertia_kg_m2, kFreeDamping_Nm_s_per_rad);
    for (std::size_t i = 0; i < ids.size(); ++i) names_.push_back("free" + std::to_string(i + 1));
  } else {
    sim::MujocoPlantConfig c;
    c.mjcf_path = std::string(AIREC_MODELS_DIR) +
                  (o.arm == ServoChainArm::kLeader ? "/leader_arm.xml" : "/follower_arm.xml");
    c.actuator_names = names_;
    plant_ = std::make_unique<sim::MujocoArmPlant>(c);
  }
  world_ = std::make_unique<sim::World>(*plant_);
  sim::SimServoBusConfig bus;
  bus.baud_rate_bps = o.baud_bps;
  // Whether a real chain's later servos answer a Sync Read after a silent one is not documented
  // (docs/sim_hal.md): the conservative reading, as everywhere in the simulation.
  bus.silent_servo = sim::SilentServoPolicy::kStopAtSilentServo;
  bus_ = std::make_unique<sim::SimServoBus>(*world_, bus);
  const dxl::xm::BaudRate baud = baud_register(o.baud_bps);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    sim::SimServoConfig c;
    c.model = models_[i];
    c.id = ids[i];
    c.baud_rate = baud;
    c.return_delay_time_2us = o.return_delay_2us;
    servos_.push_back(std::make_unique<sim::SimServo>(c));
    if (!world_->attach(*servos_.back(), i))
      throw std::invalid_argument("cannot attach servo " + std::to_string(i));
    bus_->attach(*servos_.back());
  }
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

}  // namespace airec::host
