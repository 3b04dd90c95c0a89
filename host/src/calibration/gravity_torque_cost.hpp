// The gravity fit's data term (`airec calib fit`, gravity_fit.hpp): one joint of one sample. The servos
// report a torque tau_m (Present Current times the torque constant); what the joint really applies is k
// tau_m, with k the joint's current->torque scale (1 for a correct torque constant). Held still after
// approaching from direction d
// (+1 from below, -1 from above), that torque carries gravity, the joint's offset o and its Coulomb (static)
// friction F, which stays loaded the way the last motion pushed it:
//
//     k tau_m = y(q) . theta + o + d F
//
// with y(q) the joint's row of the core's gravity regressor (linear in theta = [m_1, h_1, ..., m_n, h_n]).
// The residual is that equation's error divided by sigma, the torque noise, so that every term of the problem
// is in standard deviations and the solution's covariance is the parameters' (ceres::Covariance). Linear in
// every parameter: the Jacobian is exact and analytic.
#pragma once

#include <ceres/ceres.h>

#include <vector>

namespace airec::host {

class GravityTorqueCost final : public ceres::CostFunction {
 public:
  // regressor_row: y(q), one entry per gravity parameter (4 per link). Parameter blocks, in this order:
  // theta (regressor_row.size()), o (1), F (1), k (1).
  GravityTorqueCost(std::vector<double> regressor_row, double measured_torque_Nm, int direction,
                    double sigma_Nm)
      : y_(std::move(regressor_row)), tau_m_(measured_torque_Nm), d_(direction), inv_sigma_(1.0 / sigma_Nm) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(y_.size()));
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* theta = parameters[0];
    const double offset = parameters[1][0];
    const double friction = parameters[2][0];
    const double scale = parameters[3][0];
    double gravity = 0.0;
    for (std::size_t i = 0; i < y_.size(); ++i) gravity += y_[i] * theta[i];
    residuals[0] = (scale * tau_m_ - gravity - offset - d_ * friction) * inv_sigma_;
    if (jacobians == nullptr) return true;
    if (jacobians[0] != nullptr)
      for (std::size_t i = 0; i < y_.size(); ++i) jacobians[0][i] = -y_[i] * inv_sigma_;
    if (jacobians[1] != nullptr) jacobians[1][0] = -inv_sigma_;
    if (jacobians[2] != nullptr) jacobians[2][0] = -d_ * inv_sigma_;
    if (jacobians[3] != nullptr) jacobians[3][0] = tau_m_ * inv_sigma_;
    return true;
  }

 private:
  std::vector<double> y_;
  double tau_m_;
  double d_;
  double inv_sigma_;
};

}  // namespace airec::host
