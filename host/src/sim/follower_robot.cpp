#include "sim/follower_robot.hpp"

#include <numbers>
#include <stdexcept>

#include "airec/core/actuator.hpp"
#include "airec/dxl/control_table.hpp"
#include "airec/dxl/servo_setup.hpp"

namespace airec::host {
namespace {

constexpr const char* kSides[2] = {"left", "right"};
// An arm's servos in port and ID order (ID = index + 1), and which are XM540-W150s: the shoulder's two, the
// shoulder roll, upper-arm yaw and elbow (docs/models.md).
constexpr const char* kArmActuators[SimFollowerRobot::kArmServos] = {
    "joint1_a", "joint1_b", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7", "joint8", "gripper"};
constexpr int kXm540Servos = 5;

// Present Velocity: 0.229 rpm per LSB (e-manual).
constexpr double kVelocityLsb_rad_s = 0.229 * 2.0 * std::numbers::pi / 60.0;

double servo_angle_rad(const sim::SimServo& s) {
  return core::ticks_to_rad<double>(core::ServoAngleMap{}, s.register_signed(dxl::xm::kPresentPosition));
}
double servo_torque_Nm(const sim::SimServo& s) {
  const core::ActuatorSpec& spec = s.spec();
  return s.register_signed(dxl::xm::kPresentCurrent) * (static_cast<double>(spec.current_lsb_mA) * 1e-3) *
         static_cast<double>(spec.torque_constant_Nm_per_A);
}

}  // namespace

double SimFollowerRobot::torso_lever_m_per_rad() {
  // Ball screw of 30 mm lead turned twice per servo turn (models/follower_robot.py).
  return 0.03 / 0.5 / (2.0 * std::numbers::pi);
}

std::vector<std::string> SimFollowerRobot::actuator_names() {
  std::vector<std::string> names{"torso_lift"};
  for (const char* side : kSides)
    for (const char* a : kArmActuators) names.push_back(std::string(side) + "_" + a);
  names.push_back("head_pan");
  names.push_back("head_tilt");
  return names;
}

namespace {
sim::MujocoPlantConfig robot_plant_config(const FollowerRobotOptions& o) {
  sim::MujocoPlantConfig c;
  c.mjcf_path = o.mjcf_path;
  c.actuator_names = SimFollowerRobot::actuator_names();
  c.end_effector_site = "left_ee_site";
  return c;
}
}  // namespace

SimFollowerRobot::SimFollowerRobot(const FollowerRobotOptions& options)
    : options_(options), plant_(robot_plant_config(options)), world_(plant_) {
  if (!options.start_posture.empty()) plant_.set_posture(options.start_posture);
  for (std::size_t b = 0; b < 2; ++b) {
    sim::SimServoBusConfig c;
    c.fault_seed = options.fault_seed + b;
    arm_buses_[b] = std::make_unique<sim::SimServoBus>(world_, c);
  }
  sim::SimServoBusConfig body;
  body.fault_seed = options.fault_seed + 2;
  body_bus_ = std::make_unique<sim::SimServoBus>(world_, body);

  const std::vector<std::string> ports = actuator_names();
  auto add_servo = [&](sim::SimServoBus& bus, std::uint8_t id, sim::ServoModel model) -> sim::SimServo& {
    sim::SimServoConfig c;
    c.id = id;
    c.model = model;
    servos_.push_back(std::make_unique<sim::SimServo>(c));  // factory Return Delay until set up
    sim::SimServo& s = *servos_.back();
    if (!world_.attach(s, servos_.size() - 1))
      throw std::runtime_error("follower robot: cannot attach the servo of " + ports[servos_.size() - 1]);
    bus.attach(s);
    return s;
  };
  const sim::SimServo& torso = add_servo(*body_bus_, kTorsoId, sim::ServoModel::kXm540W150);
  for (std::size_t b = 0; b < 2; ++b)
    for (int k = 0; k < kArmServos; ++k)
      arm_servos_[b][static_cast<std::size_t>(k)] =
          &add_servo(*arm_buses_[b], static_cast<std::uint8_t>(k + 1),
                     k < kXm540Servos ? sim::ServoModel::kXm540W150 : sim::ServoModel::kXm430W350);
  const sim::SimServo& pan = add_servo(*body_bus_, kHeadPanId, sim::ServoModel::kXm430W350);
  const sim::SimServo& tilt = add_servo(*body_bus_, kHeadTiltId, sim::ServoModel::kXm430W350);

  for (std::size_t b = 0; b < 2; ++b) {
    const auto& arm = arm_servos_[b];
    for (int j = 0; j < kArmChannels; ++j) {
      Channel& c = channels_[b * kArmChannels + static_cast<std::size_t>(j)];
      // joint1 is the tandem pair (servos 0 and 1); joint j > 1 and the gripper are servo j + 1.
      c.servo = arm[j == 0 ? 0 : static_cast<std::size_t>(j + 1)];
      if (j == 0) c.second = arm[1];
    }
  }
  channels_[2 * kArmChannels] = Channel{&torso, nullptr, torso_lever_m_per_rad()};
  channels_[2 * kArmChannels + 1] = Channel{&pan, nullptr, 1.0};
  channels_[2 * kArmChannels + 2] = Channel{&tilt, nullptr, 1.0};
}

const sim::SimServo& SimFollowerRobot::arm_servo(link::Arm arm, int id) const {
  if (id < 1 || id > kArmServos)
    throw std::out_of_range("follower robot: no arm servo id " + std::to_string(id));
  return *arm_servos_[static_cast<std::size_t>(arm)][static_cast<std::size_t>(id - 1)];
}

void SimFollowerRobot::hold_body() {
  dxl::ServoConfigurator<sim::SimServoBus, sim::VirtualClock> setup(*body_bus_, world_.clock());
  for (const std::uint8_t id : {kTorsoId, kHeadPanId, kHeadTiltId}) {
    dxl::ServoSetup s;
    s.id = id;
    s.return_delay_2us = 0;
    s.mode = dxl::xm::OperatingMode::kExtendedPosition;  // the torso lift turns six times over its travel
    s.bus_watchdog_20ms = 0;
    s.torque_on = true;  // Goal Position is still the Present Position of boot: it holds there
    const dxl::SetupResult r = setup.configure(s);
    if (!r.ok)
      throw std::runtime_error("follower robot: body servo id " + std::to_string(id) + " failed at " +
                               dxl::to_string(r.failed_step));
  }
}

void SimFollowerRobot::measure(std::span<double> qpos, std::span<double> qvel,
                               std::span<double> effort) const {
  if (qpos.size() != kChannels || qvel.size() != kChannels || effort.size() != kChannels)
    throw std::invalid_argument("follower robot: measure() needs spans of 21 channels");
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const Channel& c = channels_[i];
    qpos[i] = servo_angle_rad(*c.servo) * c.scale;
    qvel[i] = c.servo->register_signed(dxl::xm::kPresentVelocity) * kVelocityLsb_rad_s * c.scale;
    double torque = servo_torque_Nm(*c.servo);
    if (c.second != nullptr) torque -= servo_torque_Nm(*c.second);  // mounted mirrored: sign -1
    effort[i] = torque / c.scale;
  }
}

}  // namespace airec::host
