#pragma once
// The options of `shct refine` (refine/refine.h): the robust loss, the trial kinds used,
// the kinematics of every kind, the noise model, the solver, the binning, the rig
// parameters and the channel health checks. RefineOptions::Check validates them; Refine
// calls it once, and the steps it calls (refine/refine_data.h, ...) take them as valid.

#include <string>

#include "core/progress.h"
#include "core/status.h"
#include "health/channel_health.h"
#include "health/rest_check.h"
#include "models/filters.h"
#include "refine/rig_parameters.h"
#include "rig/dp_calibration.h"
#include "so/so_calibration.h"

namespace shct {

enum class RobustLoss { kHuber, kCauchy, kNone };
const char* RobustLossName(RobustLoss loss);  // "huber", "cauchy", "none"
bool ParseRobustLoss(const std::string& name, RobustLoss* loss);

// Ceres' threads in the solve: one, so that the result does not depend on the thread
// count (refine/refine_problem.cc SolveRefineProblem says why).
constexpr int kRefineSolverThreads = 1;

struct RefineOptions {
  RobustLoss loss = RobustLoss::kHuber;
  // Scale a of the loss, in units of the channel's σ. Huber at 3σ costs ~1 % of
  // efficiency on Gaussian noise and caps the pull of a spike (0.5 V ≈ 1000 σ).
  double loss_scale_sigma = 3.0;

  // Trial kinds used (header).
  bool use_rest = true;
  bool use_dp_static = true;
  bool use_dp_dynamic = true;
  bool use_mp = true;
  bool use_so_motion = true;

  // Rig encoder differentiation (SPEC §4.1) and the trim of the filter edges of mp and
  // dp_dynamic trials, s; as the linear MP/DP/gyro procedures.
  LowPassOptions lowpass{/*order=*/4, /*cutoff_hz=*/10.0};
  double edge_trim_s = 0.3;
  // dp_static rest detection and the linear DP initialisation.
  DpOptions dp;
  // so_motion: marker model, pose fit, differentiation and bump thresholds (the
  // SO-motion frame pipeline, so/so_poses.h MotionFrames, as calibrate-so's).
  SoOptions so;

  // Every rest trial must be still and long enough (its σ whitens, its median gives
  // the offsets' start): health/rest_check.h, checked on every channel of the helmet.
  RestCheckOptions rest_check;
  // The calibration each rest trial's attitude is checked against (health/
  // rest_attitude.h with rest_check.attitude: a rest whose voltages put the helmet in
  // another attitude than its entry's gravity_in_helmet, beyond the offsets' drift, is
  // refused). Refine uses `init` when this is null and init is given; report sets the
  // calibration it reports. Null and no init: not checked (the rest's offsets are then
  // the session's only reference).
  const Calibration* rest_attitude_reference = nullptr;
  // Floor of the whitening σ, V (noise-free simulations; ~ a 16-bit ADC step over 5 V
  // is 76 µV, its quantisation noise 22 µV).
  double min_sigma_v = 1e-6;
  // Solver.
  int max_iterations = 50;
  // Threads of the covariance's Jacobian evaluations (the solve runs on
  // kRefineSolverThreads); the result does not depend on it.
  int num_threads = 2;
  double function_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  // Rank check of a channel (refine/refine.h "Covariance"): reciprocal
  // condition number of its column-scaled whitened normal matrix.
  double min_reciprocal_condition = 1e-10;
  bool compute_covariance = true;
  // Frame binning (header "Binning"): frames averaged per residual; 0 = automatic
  // (AutoBinFrames per trial), 1 = no binning.
  int bin_frames = 0;
  // With flat_gyro_rate false only (the route before issue 18, to measure it): pass the
  // gyro voltages of rig trials through the transfer function of the encoder rate
  // (header "Gyro rows of rig trials": exact only where ω_H is linear in θ).
  bool match_gyro_transfer = true;
  // The gyro rows of rig trials (header "Gyro rows of rig trials"): the RAW gyro voltages
  // against ω_H from the flat encoder rate (models/rig_kinematics.h RigRatesFromTrial
  // with rate_lowpass). When true, match_gyro_transfer is ignored.
  bool flat_gyro_rate = true;
  LowPassOptions rate_lowpass{/*order=*/6, /*cutoff_hz=*/15.0};
  // Optional rig parameters (header "Rig parameters"; all off by default).
  RigParameterOptions rig;
  // Broken channels (health/channel_health.h): every trial read is checked for dead and
  // railed channels, the solution for implausible ones (S, residual rms against the
  // channel's siblings). A broken channel stays in the problem (channels share no
  // parameter without rig parameters, so it does not move the others), is named in
  // the warnings and provenance "channel_health", and is marked "health" in the
  // output. Channels marked in `init` are warned about (used as initial values only).
  ChannelHealthOptions health;
  // Not owned; null = silent. Phases "reading trials" (read / used), "refine:
  // solver" (iterations / max max_iterations, note "cost c  |gradient| g"), "refine:
  // covariance" (no counts).
  ProgressMeter* progress = nullptr;

  Status Check() const;
};

}  // namespace shct
