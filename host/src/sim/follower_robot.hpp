// The simulated follower robot (models/follower_robot.xml) with its servos as the real robot has them: one
// MuJoCo plant, one World, and sim_hal's byte-level Dynamixel servos on three buses at 4 Mbit/s — each arm's
// ten (IDs 1..10: the tandem shoulder joint1_a/joint1_b, joint2..joint8, the gripper; XM540-W150 for the
// shoulder and elbow, XM430-W350 from the forearm on, as on the robot) and the body's three (torso lift ID 1,
// XM540-W150; head pan ID 2 and tilt ID 3, XM430-W350). The bridge's Dynamixel follower sinks drive the arm
// buses (arm_bus()); hold_body() puts the body servos in Extended Position mode holding where they are.
//
// measure() reads what the servos' control tables say (in recording::robot_channel_names()'s order) (Present
// Position, Velocity, Current, as a Sync Read would return them) in the recorder's channel order
// (docs/dataset.md): each arm's joints 1..8 and gripper, then the torso lift and the head's pan and tilt.
// Joints and grippers in the servo's rad (a tandem joint from its first servo, the mirrored one's sign
// undone), the torso lift in m through its ball screw; effort is the torque from Present Current and the
// servo's torque constant (N.m; the torso lift's force in N).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "airec/link/leader_link.hpp"
#include "airec/sim/mujoco_plant.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"

namespace airec::host {

struct FollowerRobotOptions {
  std::string mjcf_path = std::string(AIREC_MODELS_DIR) + "/follower_robot.xml";
  std::uint64_t fault_seed = 1;
  // The posture the robot starts in (joint names of the MJCF; others stay at 0). The arms' servos start
  // unpowered at the factory Return Delay; the bridge's follower sink sets them up.
  std::vector<sim::JointAngle> start_posture;
};

class SimFollowerRobot {
 public:
  static constexpr int kArmServos = 10;                   // IDs 1..10
  static constexpr int kArmChannels = 9;                  // joints 1..8, the gripper
  static constexpr int kChannels = 2 * kArmChannels + 3;  // + torso lift, head pan, head tilt
  static constexpr std::uint8_t kTorsoId = 1, kHeadPanId = 2, kHeadTiltId = 3;
  // m of lift per servo rad: models/follower_robot.py's TORSO_LEVER_M_PER_RAD (its <motor> gear is 1 / it).
  static double torso_lever_m_per_rad();

  explicit SimFollowerRobot(const FollowerRobotOptions& options = {});
  SimFollowerRobot(const SimFollowerRobot&) = delete;
  SimFollowerRobot& operator=(const SimFollowerRobot&) = delete;

  // The MJCF's actuators in the plant's port order (servo i on port i).
  static std::vector<std::string> actuator_names();

  sim::World& world() { return world_; }
  sim::MujocoArmPlant& plant() { return plant_; }
  const sim::MujocoArmPlant& plant() const { return plant_; }
  sim::SimServoBus& arm_bus(link::Arm arm) { return *arm_buses_[static_cast<std::size_t>(arm)]; }
  sim::SimServoBus& body_bus() { return *body_bus_; }
  // The servo with `id` on an arm's bus (1..10).
  const sim::SimServo& arm_servo(link::Arm arm, int id) const;

  // Sets the body servos up over their bus: Return Delay 0, Extended Position mode, torque on holding where
  // they are. Throws std::runtime_error naming the servo and the step.
  void hold_body();

  // Present Position / Velocity / Current of every channel, as above; each span holds kChannels.
  void measure(std::span<double> qpos, std::span<double> qvel, std::span<double> effort) const;

 private:
  struct Channel {
    const sim::SimServo* servo = nullptr;   // the channel's (first) servo
    const sim::SimServo* second = nullptr;  // a tandem joint's mirrored servo (its torque adds, sign -1)
    double scale = 1.0;                     // servo rad -> channel unit (the torso's lever)
  };

  FollowerRobotOptions options_;
  sim::MujocoArmPlant plant_;
  sim::World world_;
  std::array<std::unique_ptr<sim::SimServoBus>, 2> arm_buses_;
  std::unique_ptr<sim::SimServoBus> body_bus_;
  std::vector<std::unique_ptr<sim::SimServo>> servos_;  // by port
  std::array<std::array<const sim::SimServo*, kArmServos>, 2> arm_servos_{};
  std::array<Channel, kChannels> channels_{};
};

}  // namespace airec::host
