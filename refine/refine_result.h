#pragma once
// What the joint refinement returns (refine/refine.h Refine): the refined calibration
// and how the model fits, per trial and channel. Its own header so that the stages of
// the refinement (refine/refine_problem.h, refine/refine_report.h) fill it without
// including the top-level API.

#include <string>
#include <vector>

#include "core/calibration.h"
#include "refine/rig_parameters.h"

namespace shct {

// Per trial and channel: how the refined model fits.
struct ResidualStats {
  std::string file;
  int session = 0;
  std::string channel;
  size_t residuals = 0;
  double rms_v = 0.0;       // rms of model − V, V
  double rms_sigma = 0.0;   // same, in units of the channel's σ
  size_t downweighted = 0;  // |e| > loss_scale_sigma (0 with loss none)
};

struct RefineResult {
  // S, n, r, O (last session's) with std, session_offsets with std per session,
  // covariance (header), provenance: method, trials and frames, options, noise σ per
  // channel, residual RMS (V) per channel over all trials, per trial and channel
  // statistics, solver summary, unobservable parameters, warnings.
  Calibration calibration;
  Calibration initial;  // the starting point, same layout (no std)
  std::vector<ResidualStats> residuals;
  std::vector<double> acc_sigma_v, gyro_sigma_v;
  // One per channel held for a rank problem, e.g. "gyro_1: not observable by these
  // trials (rcond 0; weakest 1.00·S; 1.00·n_t1; 1.00·n_t2); held constant for the
  // covariance, no std reported" (tangent names S, n_t1, n_t2, r_x, r_y, r_z,
  // O.<session>).
  std::vector<std::string> unobservable;
  bool covariance_computed = false;
  std::string solver_report;  // ceres::Solver::Summary::BriefReport()
  int iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0;  // ½ Σ ρ(e²)
  size_t residual_count = 0;
  double solve_seconds = 0.0;
  // Wall time of each phase, s: data collection (read, kinematics, binning), linear
  // initialisation, problem build, solve, covariance (incl. any rank check and refine's
  // modes, refine/refine_modes.h), total.
  struct Timing {
    double collect = 0, init = 0, build = 0, solve = 0, covariance = 0, total = 0;
  } timing;
  // "rest 5, dp_static 5, ..." : the file frames per residual, per trial kind.
  std::string binning;
  // Rig parameters (empty without RefineOptions::rig): p = the refined offsets from the
  // nominal descriptions, covariance of the last pass; passes of the outer loop.
  std::vector<RigParameters> rigs;
  int rig_passes = 0;
  bool rig_converged = true;
};

}  // namespace shct
