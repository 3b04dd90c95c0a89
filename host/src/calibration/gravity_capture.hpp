// `airec calib capture`'s measuring (docs/calibration.md, "Capturing gravity samples"): an arm driven over
// its servo bus through a pose set (gravity_pose_set.hpp), each pose approached from below and from above,
// held until still, its Present Current and Position averaged over a window: one GravitySample per pose and
// direction. Bytes only through a ServoTransport (a real adapter or the simulated servos), encoded and
// decoded by the project's Dynamixel code (dxl::ServoConfigurator, dxl::ArmBus, the packet encoders).
//
// The servos run in Extended Position mode (4) while capturing: each holds its Goal Position with its own
// loop, so the current it draws at rest is the torque that holds the joint against gravity and against the
// friction of the last approach (tau(+1) - tau(-1) ~ twice the Coulomb friction). Bring-up, per servo: ping
// (its model gives the torque constant), torque off, Return Delay 0, Bus Watchdog 0 (off: a leader arm must
// not go limp when the host stops), mode 4; then every joint's reading is checked against the URDF's limits,
// Goal Position := Present Position and torque on, so that switching torque on moves nothing. The gripper /
// trigger servo (joint kCalibrationGripper) is held where it is and not measured.
//
// Moves: a cosine profile whose peak joint speed is speed_rad_s, goals streamed every command period;
// every goal is inside the URDF's limits (a via point beyond a limit is clamped to it). Stopping (the stop
// flag, or max_rows): no new move starts, a move under way stops where its goal is, the arm holds there with
// torque on; rows already measured have been handed to on_row.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "airec/core/actuator.hpp"
#include "calibration/gravity_samples.hpp"
#include "calibration/joint_calibration.hpp"
#include "dxl/servo_transport.hpp"

namespace airec::host {

// A failure with the exit status the README's rule gives it: 1 at run time (a servo silent or reporting a
// hardware error, a joint that does not settle), 2 for input that does not fit (a layout, a joint outside the
// URDF's limits, an unknown servo model).
class CaptureError : public std::runtime_error {
 public:
  CaptureError(const std::string& what, int exit_status) : std::runtime_error(what), status_(exit_status) {}
  int exit_status() const { return status_; }

 private:
  int status_;
};

struct CaptureServo {
  std::uint8_t id = 1;
  int joint = 0;              // index in the URDF chain, or kCalibrationGripper (held, not measured)
  core::ServoAngleMap map{};  // joint angle = map(ticks); torque in the joint's sense = direction * current
};

// The joints (URDF chain order) and the servos that drive them (a tandem joint has two).
struct CaptureArm {
  std::vector<std::string> joint_names;
  std::vector<double> lower_rad;
  std::vector<double> upper_rad;
  std::vector<CaptureServo> servos;
};

// The simulated arm's own layout (servo_chain.hpp): IDs 1.., one servo per actuator, each at its factory
// mounting (2048 ticks at 0 rad), the follower's second shoulder servo mirrored, the gripper's held.
std::vector<CaptureServo> sim_capture_servos(bool follower);
// From a joint calibration (`airec calib joints`): throws CaptureError (2) if a joint of the chain has no
// servo or a servo names a joint the chain does not have.
std::vector<CaptureServo> capture_servos_from_calibration(const JointCalibration& calibration,
                                                          int joint_count);

struct CaptureSettings {
  double delta_rad = 0.1;    // the approach: via q - delta (direction +1) or q + delta (-1) on every joint
  double speed_rad_s = 0.5;  // the largest joint speed of a move
  // The last stretch, via point to pose: slow, so that the joint arrives without overshoot (an overshoot
  // would leave it held from the other side) and moving the approach's way. 2026-12-22, the simulated
  // leader (--perturb-seed 3, 12 poses): 0.5 rad/s overshoots and the two directions' torques differ by
  // -0.01 N.m on average; 0.1 gives +0.04..+0.09 (twice the 0.08 N.m friction, less what creeps away
  // during the window), 0.05 no better and slower.
  double approach_speed_rad_s = 0.1;
  double window_s = 0.5;           // Present Current and Position averaged over this, at rest
  double read_period_s = 0.01;     // readings in the window and while settling
  double command_period_s = 0.01;  // goals streamed during a move
  // Still: over settle_window_s, every measured servo's position within settle_spread_ticks and its
  // velocity within settle_velocity_lsb (0.229 rpm); not still within settle_timeout_s is an error.
  double settle_window_s = 0.3;
  int settle_spread_ticks = 2;
  int settle_velocity_lsb = 2;
  double settle_timeout_s = 10.0;
  std::uint32_t reply_timeout_ns = 20'000'000;  // generous: a USB adapter's latency
  int max_rows = -1;                            // stop after this many new rows (-1: no limit)
};

struct CaptureProgress {
  int rows_done = 0;  // in the whole set, earlier runs' included
  int rows_total = 0;
  int rows_this_run = 0;
};

struct CaptureOutcome {
  int rows_measured = 0;
  bool stopped = false;  // by the stop flag or max_rows, before the set was complete
};

class GravityCapture {
 public:
  GravityCapture(ServoTransport& transport, CaptureArm arm, CaptureSettings settings);
  ~GravityCapture();

  // Throws CaptureError (see the header comment). After it the arm holds its present posture.
  void bring_up();

  // Measures every (pose, direction) not in `done`, in pose order, +1 before -1; on_row gets each sample
  // as soon as it is measured (while the arm is still there), on_progress after each. Returns when the set
  // is complete or on a stop. Throws CaptureError.
  CaptureOutcome run(const std::vector<std::vector<double>>& poses, const std::set<std::pair<int, int>>& done,
                     const std::function<void(const GravitySample&)>& on_row,
                     const std::function<void(const CaptureProgress&)>& on_progress,
                     const std::atomic<bool>* stop);

  // A move at the bounded speed (interrupted by *stop: the arm holds where its goal is), then the arm holds.
  void move_to(const std::vector<double>& q_rad, const std::atomic<bool>* stop);
  // Every servo's torque off: a leader arm falls.
  void torque_off();
  bool brought_up() const { return brought_up_; }
  // The joint angles the goals last asked for.
  const std::vector<double>& commanded_rad() const { return commanded_; }

 private:
  class Bus;
  struct Reading;
  Reading read_once(const char* during);
  void settle(const std::atomic<bool>* stop);
  void move_at(const std::vector<double>& q_rad, double speed_rad_s, const std::atomic<bool>* stop);
  GravitySample measure();
  void write_goals(const std::vector<double>& q_rad);
  std::vector<double> clamped(std::vector<double> q_rad) const;

  ServoTransport& transport_;
  CaptureArm arm_;
  CaptureSettings settings_;
  std::unique_ptr<Bus> bus_;
  std::vector<const core::ActuatorSpec*> specs_;  // per servo, from its Model Number
  std::vector<std::int32_t> held_ticks_;          // per servo: the gripper's hold position
  std::vector<double> commanded_;                 // per joint
  bool brought_up_ = false;                       // torque on, goals written from here
};

}  // namespace airec::host
