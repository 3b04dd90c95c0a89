// The simplest plant for the simulated servos: each port an inertia with viscous damping and an optional
// constant load, explicit Euler — enough physics for a position loop to converge or not, nothing more. The
// servo tests' plant, and the free servos of `airec sim servos --arm none` (servos on a bench, no arm).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "airec/sim/arm_plant.hpp"

namespace airec::sim {

class InertiaPlant final : public ArmPlant {
 public:
  InertiaPlant(std::size_t ports, double inertia_kg_m2, double damping_Nm_s_per_rad, double dt_s = 0.001)
      : ports_(ports),
        load_Nm_(ports, 0.0),
        inertia_(inertia_kg_m2),
        damping_(damping_Nm_s_per_rad),
        dt_(dt_s) {}
  std::span<MotorPort> motors() override { return ports_; }
  double timestep_s() const override { return dt_; }
  void step() override {
    for (std::size_t i = 0; i < ports_.size(); ++i) {
      MotorPort& p = ports_[i];
      const double acceleration =
          (p.torque_command_Nm + load_Nm_[i] - damping_ * p.velocity_rad_s) / inertia_;
      p.position_rad += p.velocity_rad_s * dt_;
      p.velocity_rad_s += acceleration * dt_;
    }
    time_s_ += dt_;
  }
  double time_s() const override { return time_s_; }
  void set_load_Nm(std::size_t port, double load_Nm) { load_Nm_[port] = load_Nm; }

 private:
  std::vector<MotorPort> ports_;
  std::vector<double> load_Nm_;
  double inertia_;
  double damping_;
  double dt_;
  double time_s_ = 0.0;
};

}  // namespace airec::sim
