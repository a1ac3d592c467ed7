#pragma once
// Rig kinematics (SPEC §4.2; the encoder-only reference of seed script VII and the
// motion that MP/DP calibrations regress on, SPEC §4).
//
// Chain. Joint k = 1..N has a unit axis uₖ and a point pₖ, both in the frame of link
// k−1 (link 0 = world {0}; at zero angles every link frame coincides with {0}). Its angle
// is θₖ = rad(encₖ − zeroₖ), right-handed about uₖ, and it maps link-k coordinates to
// link-(k−1) coordinates by x ↦ pₖ + Rot(uₖ, θₖ)(x − pₖ). The helmet frame is fixed in
// link N: x_N = R_mount x_H + o_mount. Hence, with
//       Jₖ = (Rot(uₖ, θₖ), pₖ − Rot(uₖ, θₖ) pₖ),
//       world_from_helmet = J₁ J₂ ⋯ J_N · (R_mount, o_mount) = (R, o),  x₀ = R x_H + o.
//
// Rates (all in {0} first, then expressed in {H}). Rₖ = Rot(u₁,θ₁)⋯Rot(uₖ,θₖ), R₀ = I;
// world axis aₖ = Rₖ₋₁ uₖ; world point qₖ = J₁⋯Jₖ₋₁ pₖ (on axis k, fixed in links k−1
// and k). Link angular velocity and acceleration (ȧₖ = ωₖ₋₁ × aₖ):
//       ωₖ = ωₖ₋₁ + aₖ θ̇ₖ,
//       ω̇ₖ = ω̇ₖ₋₁ + aₖ θ̈ₖ + ωₖ₋₁ × (aₖ θ̇ₖ)          (the Coriolis term),
// so ω = Σ aₖ θ̇ₖ. Point accelerations, from q₁ (fixed in {0}: v = a = 0) out:
//       a_{qₖ₊₁} = a_{qₖ} + ω̇ₖ × (qₖ₊₁ − qₖ) + ωₖ × (ωₖ × (qₖ₊₁ − qₖ)),
//       a₀ = a_{q_N} + ω̇_N × (o − q_N) + ω_N × (ω_N × (o − q_N))
// (tangential and centripetal terms of every link; the Coriolis part enters through ω̇ₖ).
// Outputs in {H} (SPEC §1, §3): ω_H = Rᵀ ω, ω̇_H = Rᵀ ω̇, (a₀ − g)_H = Rᵀ(a₀ − g) with
// g = (0, 0, −g₀) in {0}, g₀ = RigDescription::gravity_mm_s2.
// Note: ω̇_H, the absolute angular acceleration expressed in {H}, equals d/dt of ω_H,
// because d/dt(Rᵀ ω) = Rᵀ ω̇ + Ṙᵀ ω = Rᵀ ω̇ − Rᵀ (ω × ω) = Rᵀ ω̇.
// Units: mm, s, rad; ω rad/s, ω̇ rad/s², accelerations mm/s².

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "core/rig.h"
#include "core/status.h"
#include "core/trial.h"
#include "models/filters.h"
#include "models/geometry.h"

namespace shct {

struct RigState {
  RigidTransform world_from_helmet;  // x₀ = R x_H + o (o in mm)
  // ω, absolute angular velocity expressed in {H}, rad/s.
  Eigen::Vector3d omega_in_helmet = Eigen::Vector3d::Zero();
  // ω̇, absolute angular acceleration expressed in {H} (= d/dt ω_H), rad/s².
  Eigen::Vector3d omegadot_in_helmet = Eigen::Vector3d::Zero();
  // (a₀ − g) of the helmet origin in {H}, mm/s², g = (0, 0, −g₀) in {0}.
  Eigen::Vector3d a0_minus_g_in_helmet = Eigen::Vector3d::Zero();
};

class RigKinematics {
 public:
  // The joint axes are normalised here (CHECK: each must be finite and non-zero); the
  // mount rotation is taken as given (a proper rotation, validated by the reader).
  explicit RigKinematics(const RigDescription& rig);

  size_t joints() const { return joints_.size(); }

  // θ, θ̇, θ̈ in rad, rad/s, rad/s², joints() values each (any may be null when
  // joints() == 0). Equations in the header comment.
  RigState Evaluate(const double* theta,
                    const double* theta_dot,
                    const double* theta_ddot) const;
  // world_from_helmet at angles θ (rad).
  RigidTransform Pose(const double* theta) const;
  // Encoder degrees → joint angle, rad: θₖ = (enc − zeroₖ) π/180 (SPEC §4.2).
  double JointAngle(size_t k, double encoder_deg) const;

 private:
  std::vector<RevoluteJoint> joints_;  // unit axes
  RigidTransform link_from_helmet_;    // (R_mount, o_mount)
  double gravity_mm_s2_;
};

// Rig states per frame of a trial holding the rig's encoder columns: θ from the
// encoders (unfiltered: encoders are precise and the pose of a resting rig must not be
// smoothed), θ̇ = Derivative(θ) and θ̈ = SecondDerivative(θ) by filtered differentiation
// (filters.h, with its edge behaviour: θ̇, θ̈ are biased in the first/last ≈ 2 f_s/f_c
// frames of a moving rig), then RigKinematics::Evaluate.
// Errors (messages name the trial file): the rig has no joints, an encoder column is
// missing, the sample rate is unknown (≤ 0), fewer than 3 frames, an encoder value is not
// finite, or `options` is invalid for the sample rate.
StatusOr<std::vector<RigState>> RigStatesFromTrial(const RigDescription& rig,
                                                   const Trial& trial,
                                                   const LowPassOptions& options);

// ω_H per frame of a trial (as RigStatesFromTrial, same errors), with θ̇ from
// RateDerivative (flat in the motion's band) instead of Derivative: the angular velocity
// the gyro regressions compare the raw gyro voltages with. θ is the encoders' own (as
// RigStatesFromTrial): ω_H = Rᵀ Σ aₖ(θ) θ̇ₖ is nonlinear in θ, so no filter may act on
// the rates after this map unless it acts on the voltages too.
StatusOr<std::vector<Eigen::Vector3d>> RigRatesFromTrial(const RigDescription& rig,
                                                         const Trial& trial,
                                                         const LowPassOptions& options);

}  // namespace shct
