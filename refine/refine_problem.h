#pragma once
// The refinement's problem (refine/refine.h "Structure and solver", "Robust loss"):
// residual blocks of many bins of one channel (refine/refine_costs.h), whitened by the
// bin's σ, the robust loss per residual,
// the solve, and the fit statistics per trial and channel.

#include <ceres/ceres.h>

#include <memory>
#include <string>
#include <vector>

#include "refine/refine_costs.h"
#include "refine/refine_init.h"
#include "refine/refine_result.h"

namespace shct {

struct RefineProblem {
  // The robust loss of every residual, and the mode the blocks evaluate in
  // (refine/refine_costs.h: kSolve but while the covariance, the rank checks or the
  // statistics evaluate them).
  std::unique_ptr<RefineRobust> robust;
  std::unique_ptr<ceres::Problem> problem;
  // Per channel, its residual blocks in trial order (RefineData::trials order, then
  // entry order: kRefineChunkBins entries per block, the last of a trial shorter).
  std::vector<std::vector<ceres::ResidualBlockId>> acc_blocks, gyro_blocks;
};

// The problem over `start`'s parameters (and, with rigs, each rig trial's δp block
// rigs[k].delta, reset to 0 here) with S, n of the unturned gyros held. Errors: a
// channel, or a channel in a session, without a single residual.
Status BuildRefineProblem(const RefineData& data,
                          const RefineOptions& options,
                          std::vector<RigParameters>* rigs,
                          RefineStart* start,
                          RefineProblem* out);

// Solves it (SPARSE_NORMAL_CHOLESKY, options' tolerances and threads, progress);
// fills the solver fields of `result`. Errors: no usable solution.
Status SolveRefineProblem(const RefineOptions& options,
                          RefineProblem* problem,
                          RefineResult* result,
                          ceres::Solver::Summary* summary);

// Per trial and channel (ResidualStats), and per channel the sum of squares (V²) and
// count of its residuals over all trials.
struct RefineFit {
  std::vector<ResidualStats> per_trial;
  std::vector<double> acc_ss, gyro_ss;
  std::vector<size_t> acc_count, gyro_count;
  // rms over all trials of a channel, V (NaN without residuals).
  double AccRms(size_t i) const;
  double GyroRms(size_t j) const;
};
// Computed from the problem's residual blocks at its current parameters (so they
// include the rig parameters' term J·δp of the solved cost).
RefineFit FitStatistics(const RefineData& data,
                        const RefineOptions& options,
                        const RefineProblem& problem);

}  // namespace shct
