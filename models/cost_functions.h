#pragma once
// The sensor models of SPEC §3 (models/sensor_model.h) as Ceres cost functions (the
// joint refinement of refine/refine.h; SPEC §1 "every sensor model is also a Ceres cost
// function"). Every functor here evaluates the model through models/sensor_model.h.
//
// The models, their units and frames: models/sensor_model.h (M1–M4), e.g.
//     V = S nᵀ f + O,   f = (a₀ − g) + W r   (accelerometer),   V = S nᵀ ω + O (gyro).
// The kinematic input of one frame, (a₀ − g) and W, is precomputed per trial kind by
// refine/refine.h (rig encoders, marker-fitted pose, or a known attitude at rest: W = 0).
//
// Residual (one per frame and channel, 1-D, dimensionless): the model minus the
// measured voltage, whitened by the channel's white-noise σ (V),
//     e = (S nᵀ f + O − V) / σ,
// so that Σ e² is a χ² and ceres::Covariance returns covariances in physical units.
//
// Parameter blocks, in this order:
//   accelerometer: s (1), n (3, on ceres::SphereManifold<3>: 2 tangent dimensions),
//                  O (1, V), r (3, mm);
//   gyroscope:     s (1), n (3, SphereManifold<3>), O (1, V);
// with the sensitivity S = s · sensitivity_unit (V/(mm/s²) or V/(rad/s)). The unit is
// there for conditioning, not physics: with S in V/(mm/s²) (≈ 2e-6) the Jacobian
// column of S is ~10⁹ times that of r, beyond the rank tolerance of a sparse QR
// (ceres::Covariance) and squared in the normal equations; with sensitivity_unit = 1e-6
// (s in µV per mm/s², ≈ 2) the columns of s, n, O, r stay within ~10⁴ of each other.
// (S, n) and (−S, −n) give the same model: the refinement starts from a linear estimate
// with S > 0 and the solution stays in that branch (a sign flip would need S to cross 0,
// where the residual is blind to n).
//
// Rig-parameter variants (refine/rig_parameters.h, the --refine_encoder_zeros/…
// flags of `shct refine`). The kinematic input of a rig frame depends on the rig
// description p (encoder zeros, mount); the refinement linearises it about the current
// p₀ and adds the correction δp as one more parameter block (kMaxRigParameters values,
// the slot layout of refine/rig_parameters.h):
//     (a₀ − g)(p₀ + δp) ≈ (a₀ − g)(p₀) + J_a δp,   vec(W)(p₀ + δp) ≈ vec(W)(p₀) + J_W δp,
//     ω(p₀ + δp) ≈ ω(p₀) + J_ω δp,
// with J per frame (AccelerometerFrameJacobian, GyroFrameJacobian; vec row-major). The
// residual is then the one above with these inputs (exact at δp = 0; the refinement
// re-linearises until δp is negligible). Parameter blocks: those of the plain cost
// function, then δp. These two have analytic Jacobians (the model is bilinear in the
// blocks; autodiff over 18 dimensions per residual slowed the rig solve 2.5×).
//
// The autodiff templates (and the analytic rig variants) live in cost_functions.cc
// only (one slow-to-compile translation unit, the only one that instantiates the
// models/sensor_model.h templates with ceres::Jet); this header includes no Ceres.
//
// Example usage:
//   AccelerometerFrame frame{a0_minus_g, W};         // must outlive the cost function
//   problem.AddResidualBlock(NewAccelerometerCost(&frame, volts, sigma_v, 1e-6),
//                            loss, &s, n.data(), &O, r.data());
//   problem.SetManifold(n.data(), NewAxisManifold());

#include <Eigen/Core>

#include "models/sensor_model.h"

namespace ceres {
class CostFunction;
class Manifold;
}  // namespace ceres

namespace shct {

// Slots of the rig-parameter block δp (refine/rig_parameters.h RigSlot).
constexpr int kMaxRigParameters = 9;

// ∂(kinematic input)/∂δp of one frame: (a₀ − g) (mm/s² per unit of the slot) and
// row-major vec(W) (s⁻² per unit). Unused slots have zero columns.
struct AccelerometerFrameJacobian {
  Eigen::Matrix<double, 3, kMaxRigParameters> a0_minus_g =
      Eigen::Matrix<double, 3, kMaxRigParameters>::Zero();
  Eigen::Matrix<double, 9, kMaxRigParameters> W =
      Eigen::Matrix<double, 9, kMaxRigParameters>::Zero();
};
// ∂ω/∂δp of one frame (rad/s per unit of the slot).
using GyroFrameJacobian = Eigen::Matrix<double, 3, kMaxRigParameters>;

// AccelerometerFrame, the model itself (PredictAccelerometerVoltage,
// PredictGyroscopeVoltage) and its plain forms (SpecificForceAt, AccelerometerModel,
// GyroscopeModel, AngularAccelerationMatrix): models/sensor_model.h.

// Cost functions (owned by the caller, or by the ceres::Problem they are added to).
// `frame` / `omega_rad_s` (3 doubles) are referenced, not copied: they must outlive the
// cost function (the refinement keeps one table per trial, shared by all channels).
// sigma_v > 0 (CHECK).
// sensitivity_unit > 0 (CHECK).
ceres::CostFunction* NewAccelerometerCost(const AccelerometerFrame* frame,
                                          double volts,
                                          double sigma_v,
                                          double sensitivity_unit = 1.0);
ceres::CostFunction* NewGyroscopeCost(const Eigen::Vector3d* omega_rad_s,
                                      double volts,
                                      double sigma_v,
                                      double sensitivity_unit = 1.0);

// The rig-parameter variants (header): blocks s, n, O, r, δp (accelerometer) and
// s, n, O, δp (gyroscope). `jacobian` is referenced like `frame` and must outlive the
// cost function. At δp = 0 they equal NewAccelerometerCost / NewGyroscopeCost.
ceres::CostFunction* NewAccelerometerRigCost(const AccelerometerFrame* frame,
                                             const AccelerometerFrameJacobian* jacobian,
                                             double volts,
                                             double sigma_v,
                                             double sensitivity_unit = 1.0);
ceres::CostFunction* NewGyroscopeRigCost(const Eigen::Vector3d* omega_rad_s,
                                         const GyroFrameJacobian* jacobian,
                                         double volts,
                                         double sigma_v,
                                         double sensitivity_unit = 1.0);

// The manifold of a sensitive axis: ceres::SphereManifold<3> (new object, caller or
// Problem owns it).
ceres::Manifold* NewAxisManifold();

}  // namespace shct
