#pragma once
// From a linear regression of one channel to its calibration parameters, with the
// regression's predicted uncertainties propagated (SPEC §4, §5.4).
//
// The standard methods estimate the row p = S nᵀ (3) and the offset O of a channel from
// V = pᵀ x + O. Then S = |p|, n = p / S, and to first order
//     σ²_S = nᵀ Σ_p n,
//     Σ_n = J Σ_p Jᵀ,  J = (I − n nᵀ) / S   (tangent to the sphere at n),
//     std.axis_deg = sqrt(trace Σ_n) in degrees (SPEC §5.4),
// with Σ_p the 3×3 block of the regression covariance.

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/calibration.h"
#include "core/uncertainty_budget.h"

namespace shct {

// `x` = (p_x, p_y, p_z, O) and `covariance` its 4×4 covariance, in V/(unit) and V.
// Sensitivity units follow x's (V/(mm/s²) for accelerometers, V/(rad/s) for gyros).
struct AxisFit {
  double sensitivity = 0.0;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double offset = 0.0;
  double sensitivity_std = 0.0;
  double axis_std_deg = 0.0;
  double offset_std = 0.0;
};
AxisFit AxisFitFromRegression(const Eigen::Vector4d& x,
                              const Eigen::Matrix4d& covariance);

// The std block of an accelerometer channel from its axis fit (no position).
AccelerometerStd StdFromAxisFit(const AxisFit& fit);
// The fit's σ of S, axis and offset added to `budget` as its `component`
// (core/uncertainty_budget.h).
void AddAxisFitToBudget(const AxisFit& fit,
                        const std::string& component,
                        ChannelBudget* budget);

// How well the attitudes of a gravity fit (SO, DP static) excite the axes: for unit
// directions u (gravity in {H}, one per frame), sqrt(λ_min) of their 3×3 covariance
// (dimensionless: 1/√3 for directions uniform over the sphere, 0 for coplanar ones)
// and its unit eigenvector, the least excited direction of {H}.
std::pair<double, Eigen::Vector3d> DirectionSpread(const std::vector<Eigen::Vector3d>& u);

}  // namespace shct
