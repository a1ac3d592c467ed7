#pragma once
// The accelerometer stage of CalibrateMultipos (multipos_calibration.h): from the
// static holds to every accelerometer's S, n, O with covariance, and the gravity
// directions u_k of the holds with their joint covariance Σ_u (the gyros' input,
// multipos/multipos_gyros.h).
//
// Per hold the mean V̄_ik and its standard error σ_i/√N_k (σ_i the rest noise of
// DetectHolds). Initial guess, linear: the centred hold means (N×K) by SVD keep three
// principal components y_k; gravity lies on a sphere, so the y_k on an ellipsoid,
// fitted linearly (yᵀQy + 2pᵀy = 1, 9 unknowns); its Cholesky factor gives g_k and
// A = [S_i n_iᵀ] up to a rotation. Then the joint Ceres solve of models/multipos.h:
// a first plain pass, each channel's whitened rms r_i (≥ 1) taken as an inflation of
// its σ (real hold means scatter more than white noise predicts: tremor, coloured
// noise), and a second pass with a Huber loss at huber_sigmas (robust to a bad hold).
// Gauge: with a reference calibration the rotation that best aligns the common
// channels' axes (Kabsch); else the first channel's axis is x and the second lies in
// the x–y plane. Covariance (ceres::Covariance, DENSE_SVD, loss applied): in the
// channels' gauge exactly (n_1 held, n_2 on a circle: std.axis_deg of channel 1 is 0 by
// definition); with a reference, the minimum-norm covariance of the gauge-free problem
// (null space of rank 3: the common rotation), rotated into the reference's frame.
// Refusal when the holds do not span gravity in three directions: the third singular
// value of the centred, noise-whitened hold means below min_spread_fraction of the
// first names the direction (and says what is not separable).

#include <ceres/solver.h>

#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/status.h"
#include "core/trial.h"
#include "multipos/multipos_types.h"

// The dynamic decompositions both stages use (the accelerometers' spread and linear
// guess, the gyros' minimal rotations and pseudo-inverses) are instantiated once, in
// multipos_accelerometers.cc: each instantiation costs several CPU-s of an -O3 compile.
extern template class Eigen::JacobiSVD<Eigen::MatrixXd>;
extern template class Eigen::ColPivHouseholderQR<Eigen::MatrixXd>;

namespace shct {

struct MultiposAccelerometerFit {
  // Position 0 (not estimated); std present when covariance_ok.
  std::vector<AccelerometerCalibration> accelerometers;
  // Per channel the covariance of [S, n_x, n_y, n_z, O] (channel unit, ambient n: its
  // block has rank 2; all zero for the held n_1 in the channels' gauge); only
  // meaningful when covariance_ok.
  std::vector<Eigen::Matrix<double, 5, 5>> covariance;
  bool covariance_ok = false;
  bool by_reference = false;  // frame fixed by the reference (else by the channels)
  std::string gauge;          // how the frame was fixed (printed, provenance)
  // u_k, unit, in the final frame; Σ_u their joint covariance (3K×3K, ambient
  // coordinates, the final frame; zero when the covariance failed).
  std::vector<Eigen::Vector3d> gravity_dirs;
  Eigen::MatrixXd gravity_dirs_cov;
  Eigen::MatrixXd hold_means;  // V̄, N×K, channel unit
  // The linear initial guess in the final frame: rows S_i n_iᵀ, offsets.
  Eigen::MatrixXd initial_A;
  Eigen::VectorXd initial_O;
  std::vector<double> inflation;  // r_i ≥ 1 per channel (header)
  size_t iterations = 0;          // of the second (robust) solve
  double final_cost = 0.0;
};

// The stage for `channels` (the helmet's accelerometers, ≥ 3, columns of `trial`) over
// `holds` with `noise` σ_i (DetectHolds), g₀ = gravity_mm_s2. `reference` (may be null)
// fixes the gauge. Errors: spread too small, no ellipsoid, a solver failure (each
// naming the trial). `warnings` (may be null) receives a reference with too few common
// channels and a covariance failure.
StatusOr<MultiposAccelerometerFit> FitMultiposAccelerometers(
    const Trial& trial,
    const std::vector<std::string>& channels,
    const std::vector<Hold>& holds,
    const std::vector<double>& noise,
    double gravity_mm_s2,
    const MultiposOptions& options,
    const Calibration* reference,
    Warnings* warnings);

// MultiposResult's holds (u_k, V̄ − model per channel, mean |a| − g₀) and norm_*_mm_s2
// fields from `fit`: |a| − g₀ over every frame of the holds with a = A⁺(V − O)
// weighted by 1/σ_i², for the calibration and for the linear initial guess.
void SummariseMultiposHolds(const Trial& trial,
                            const std::vector<std::string>& channels,
                            const std::vector<Hold>& holds,
                            const std::vector<double>& noise,
                            double gravity_mm_s2,
                            const MultiposAccelerometerFit& fit,
                            MultiposResult* result);

// The settings of both multi-position solves (accelerometers and gyros): small dense
// problems, solved to tight tolerances.
ceres::Solver::Options MultiposSolverOptions();

}  // namespace shct
