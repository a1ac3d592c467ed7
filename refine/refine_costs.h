#pragma once
// The refinement's residual blocks (refine/refine.h "Structure and solver", "Robust
// loss"): one block per channel and run of up to kRefineChunkBins consecutive entries
// of one trial, the robust loss applied to EACH residual inside the block, with
// analytic Jacobians. The models are models/sensor_model.h (M1, M2, M4; SPEC §3):
//     e = (S nᵀ f + O − V)/σ,  f = (a₀ − g) + J_a δp + (W + unvec(J_W δp)) r   (acc)
//     e = (S nᵀ (ω + J_ω δp) + O − V)/σ                                        (gyro)
// (δp only on rig trials with rig parameters).
//
// Why blocks of many residuals: Ceres keeps per residual block a cost function, its
// parameter list and a row of the block-sparse Jacobian structure (with one residual
// per block, 225 MB for the default campaign's 2.6e5 residuals before issue 13:
// benchmarks/README.md); per residual the chunk needs only its Jacobian values.
//
// The loss: Ceres applies a LossFunction to the squared norm of a whole block, not per
// residual, so the chunk applies it itself, per residual, in one of three modes
// (RefineRobust::mode, shared by every block of a problem and set by its owner):
//   kSolve      r̂ = sign(e) sqrt(ρ(e²)): ½ Σ r̂² = ½ Σ ρ(e²) is exactly the robust cost
//               Ceres minimised with the loss on one-residual blocks (same minimum;
//               the Gauss–Newton model differs only on the down-weighted residuals);
//   kCorrected  r̃ = sqrt(ρ') e, J̃ = sqrt(ρ') J: what Ceres' corrector makes of a
//               one-residual block with ρ'' ≤ 0 (Huber, Cauchy, none), i.e. the
//               normal matrix of ceres::Covariance with apply_loss_function (used for
//               the covariance and the rank checks);
//   kRaw        e itself (the fit statistics).
// ρ(s) with scale a: Huber s (s ≤ a²), 2a√s − a² (s > a²); Cauchy a² log(1 + s/a²);
// none s.

#include <ceres/ceres.h>

#include "refine/refine_data.h"
#include "refine/refine_options.h"

namespace shct {

// Bins per residual block (a run of a trial's entries; the last of a trial shorter):
// large enough that Ceres' per-block cost vanishes, small enough that a block's dense
// Jacobian (64 × 17 doubles with δp, 8.7 kB) stays in the cache.
constexpr int kRefineChunkBins = 64;

struct RefineRobust {
  enum class Mode { kSolve, kCorrected, kRaw };
  RobustLoss loss = RobustLoss::kHuber;
  double scale = 3.0;  // a, in σ units
  Mode mode = Mode::kSolve;
};

// Residual block of accelerometer `channel` over entries [first, first + count) of t.
// Parameter blocks: S (1, in units of `unit`), n (3), O (1), r (3), with rig: δp (9).
ceres::CostFunction* NewAccelerometerChunkCost(const RefineTrial* t,
                                               size_t channel,
                                               size_t first,
                                               int count,
                                               double unit,
                                               bool rig,
                                               const RefineRobust* robust);
// The same for gyro `channel`: S (1), n (3), O (1), with rig: δp (9).
ceres::CostFunction* NewGyroscopeChunkCost(const RefineTrial* t,
                                           size_t channel,
                                           size_t first,
                                           int count,
                                           double unit,
                                           bool rig,
                                           const RefineRobust* robust);

}  // namespace shct
