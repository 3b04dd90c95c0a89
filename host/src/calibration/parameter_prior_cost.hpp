// The gravity fit's prior (`airec calib fit`, gravity_fit.hpp): the URDF's masses and first moments, each
// with a width, pull every parameter the data does not determine (a link whose centre of mass lies on every
// axis below it, a mass that only appears in a sum) toward the design value instead of leaving it anywhere
// along the regressor's null space. Residual i = (theta_i - prior_i) / width_i: in standard deviations, like
// the data term, so the widths say how much the URDF is trusted (docs/calibration.md, "The fit").
#pragma once

#include <ceres/ceres.h>

#include <vector>

namespace airec::host {

class ParameterPriorCost final : public ceres::CostFunction {
 public:
  // prior and width: one entry per parameter of the block; every width > 0.
  ParameterPriorCost(std::vector<double> prior, std::vector<double> width)
      : prior_(std::move(prior)), width_(std::move(width)) {
    set_num_residuals(static_cast<int>(prior_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(prior_.size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::size_t n = prior_.size();
    for (std::size_t i = 0; i < n; ++i) residuals[i] = (parameters[0][i] - prior_[i]) / width_[i];
    if (jacobians != nullptr && jacobians[0] != nullptr)
      for (std::size_t r = 0; r < n; ++r)
        for (std::size_t c = 0; c < n; ++c) jacobians[0][r * n + c] = r == c ? 1.0 / width_[r] : 0.0;
    return true;
  }

 private:
  std::vector<double> prior_;
  std::vector<double> width_;
};

}  // namespace airec::host
