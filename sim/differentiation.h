#pragma once
// Numerical differentiation of TRUE trajectories (the simulator's own, independent
// route to accelerations and angular rates; never the a₀ + W r formula of SPEC §3).
//
// Given world_from_helmet(t) = (R(t), o(t)) as an analytic function of time, at each
// frame time t the pose is evaluated at t + m·h, m = −4 … 4, and
//   ω_H(t + m h)  = axial(Rᵀ Ṙ),  Ṙ by the 5-point first-derivative stencil
//                   f'(t) ≈ [f(t−2h) − 8 f(t−h) + 8 f(t+h) − f(t+2h)] / (12 h)
//                   (m = −2 … 2; this is the absolute angular velocity in {H}, since
//                   Ṙ = R F(ω_H));
//   ω̇_H(t)        = the same stencil applied to ω_H(t + m h) — d/dt(Rᵀ ω₀) = Rᵀ ω̇₀
//                   because Ṙᵀ ω₀ = −Rᵀ F(ω₀) ω₀ = 0, so this IS ω̇ expressed in {H};
//   p̈(t)          = the 5-point second-derivative stencil
//                   f''(t) ≈ [−f(t−2h) + 16 f(t−h) − 30 f(t) + 16 f(t+h) − f(t+2h)] / (12
//                   h²) applied to the WORLD position p(t) = R(t) r + o(t) of each point
//                   r (accelerometer element, or the {H} origin for a₀).
//
// Error bound (per component; h = TruthOptions::diff_step_s = 1e-3 s by default,
// ε = 2.2e-16, positions |p| ≤ P ≈ 3000 mm in {0}):
//   f'':  truncation h⁴ |f⁽⁶⁾| / 90, round-off ≈ (64/12) ε P / h².
//         For a point at distance ρ from an axis turning with θ(t) = A sin(2π f t),
//         |p⁽ⁿ⁾| ≲ ρ (2π f (1 + A))ⁿ; the fastest default component (≈ 3 Hz, ρ ≤ 1000 mm,
//         2πf(1+A) ≲ 30 rad/s) gives h⁴·1000·30⁶/90 ≈ 8e-3 mm/s²; round-off
//         5.3·2.2e-16·3000/1e-6 ≈ 3.5e-6 mm/s². Accelerometer noise is 0.4 mV /
//         2.04e-6 V/(mm/s²) ≈ 200 mm/s²: the differentiation error is ≥ 10⁴ times
//         smaller (≲ 2e-8 V).
//   f':   truncation h⁴ |f⁽⁵⁾| / 30 ≲ 1e-12·30⁵/30 ≈ 1e-6 rad/s (R entries are ≤ 1),
//         round-off ≈ (18/12) ε / h ≈ 3e-13 rad/s, vs gyro noise 0.3 mV / 0.076 V/(rad/s)
//         ≈ 4e-3 rad/s.
//   ω̇:   nested first derivatives: truncation ≲ 2e-5 rad/s², round-off ≈ (18/12)² ε / h²
//         ≈ 5e-10 rad/s².
// tests/sim checks these against closed forms (constant rate, single-axis sinusoid).

#include <Eigen/Core>
#include <array>
#include <vector>

#include "models/geometry.h"
#include "sim/motions.h"

namespace shct::sim {

// The motion of the helmet at one instant, from the pose at t + m h, m = −4 … 4.
struct MotionSample {
  double t = 0.0;                    // s
  RigidTransform world_from_helmet;  // at t
  Eigen::Vector3d w_h;               // ω in {H}, rad/s
  Eigen::Vector3d wdot_h;            // ω̇ in {H}, rad/s²
  Eigen::Vector3d a0_world;          // acceleration of the {H} origin in {0}, mm/s²
  std::array<RigidTransform, 5>
      near;        // poses at t + m h, m = −2 … 2 (for PointAcceleration)
  double h = 0.0;  // s
};

// 5-point first derivative from samples at t−2h, t−h, t+h, t+2h (the centre sample
// has weight 0). Works for any Eigen type or double. Differences are formed first, so
// a constant input gives exactly 0 (a still pose has exactly ω = 0).
template <typename T>
T FirstDerivative5(const T& fm2, const T& fm1, const T& fp1, const T& fp2, double h) {
  return T(8.0 * (fp1 - fm1) - (fp2 - fm2)) / (12.0 * h);
}
// 5-point second derivative from samples at t−2h … t+2h, as differences from the
// centre sample (exactly 0 for a constant input).
template <typename T>
T SecondDerivative5(
    const T& fm2, const T& fm1, const T& f0, const T& fp1, const T& fp2, double h) {
  const T d1 = (fm1 - f0) + (fp1 - f0);
  const T d2 = (fm2 - f0) + (fp2 - f0);
  return T(16.0 * d1 - d2) / (12.0 * h * h);
}

MotionSample DifferentiateMotion(const PoseFunction& world_from_helmet,
                                 double t,
                                 double h);

// World acceleration (mm/s², {0}) of the point fixed in the helmet at r_h (mm, {H}):
// the 5-point second derivative of its world position R(t + m h) r_h + o(t + m h).
Eigen::Vector3d PointAccelerationWorld(const MotionSample& sample,
                                       const Eigen::Vector3d& r_h);

}  // namespace shct::sim
