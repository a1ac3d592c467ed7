#pragma once
// The gyro stage of CalibrateMultipos (multipos/multipos_calibration.h): every gyro's
// S, n, O from the moves between the static holds, given the gravity directions u_k
// and their covariance Σ_u from the accelerometer stage
// (multipos/multipos_accelerometers.h).
//
// For each move between consecutive holds (the last frame of hold k to the first of
// hold k+1, at most max_move_s long), ω = A⁺(V − O) with O interpolated linearly in
// time between the gyro means of the two holds; the predicted gravity must match
// u_{k+1} (models/multipos.h). Initial A: the reference's gyros when it has them all,
// else from the minimal rotations (each move taken as the rotation carrying u_k onto
// u_{k+1} about u_k × u_{k+1}: ∫(V − O)dt = A θ_k, least squares); then Ceres (plain,
// then Huber at huber_sigmas of the first pass's rms). Covariance: the gravity
// directions u_k are not exact (each carries the accelerometers' noise and is shared
// by two moves), so it is the linear propagation of both Σ_u and the residuals' own
// noise (gyro noise, hand tremor), whose σ is what the u_k do not explain of the
// residuals (details at the code). Gyro offsets are the hold means of the first hold
// (the rest period), their σ its standard error.

#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "multipos/multipos_accelerometers.h"
#include "multipos/multipos_types.h"

namespace shct {

// What the stage reports besides the calibration (the provenance's "gyros").
struct MultiposGyroFit {
  bool calibrated = false;  // false: too few moves (a warning says so)
  // The initial A: the reference's gyros (true), else the minimal rotations.
  bool from_reference = false;
  double residual_sigma_rad = 0.0;  // σ of the plain pass's residuals (the robust pass's)
  double noise_sigma_rad = 0.0;     // σ_g, what Σ_u does not explain (header)
  double gravity_dirs_share = 0.0;  // share of the residuals' Σ|r|² that Σ_u explains
};

// Calibrates `gyros` (≥ 3 columns of `trial`) over `holds` against `accelerometers`'
// gravity directions. With enough moves (2 per move ≥ 3G + 3 unknowns) fills
// result->calibration.gyroscopes and result's gyro_* fields; with too few, a warning
// and `calibrated` false. Error: a solver failure naming the trial.
StatusOr<MultiposGyroFit> FitMultiposGyros(const Trial& trial,
                                           const std::vector<std::string>& gyros,
                                           const std::vector<Hold>& holds,
                                           const MultiposAccelerometerFit& accelerometers,
                                           const MultiposOptions& options,
                                           const Calibration* reference,
                                           MultiposResult* result,
                                           Warnings* warnings);

}  // namespace shct
