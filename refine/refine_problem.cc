// The refinement's problem and solve (refine/refine_problem.h).
#include "refine/refine_problem.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "models/cost_functions.h"
#include "refine/refine_costs.h"

namespace shct {
namespace {

// Solver progress (RefineOptions::progress): iterations done, cost and |gradient|.
class ProgressCallback : public ceres::IterationCallback {
 public:
  explicit ProgressCallback(ProgressMeter* meter) : meter_(meter) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    char note[96];
    std::snprintf(note, sizeof note, "cost %.6e  |gradient| %.3e", it.cost,
                  it.gradient_max_norm);
    meter_->SetNote(note);
    meter_->Update(static_cast<size_t>(std::max(0, it.iteration)));
    // A cancelled meter (core/progress.h) stops the solver; Refine then fails.
    return meter_->cancelled() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  ProgressMeter* meter_;
};

// The residual blocks of one trial (refine/refine.h "Structure and solver"; blocks of
// kRefineChunkBins entries, refine/refine_costs.h); rig frames with rig parameters get
// the linearised costs (refine/refine.h "Rig parameters").
void AddTrialBlocks(const RefineTrial& t,
                    std::vector<RigParameters>* rigs,
                    RefineStart* start,
                    RefineProblem* out) {
  const int k = t.session;
  ceres::Problem& problem = *out->problem;
  const RefineRobust* robust = out->robust.get();
  double* dp = t.rig >= 0 ? (*rigs)[t.rig].delta.data() : nullptr;
  auto chunks = [](size_t n, const auto& add) {
    for (size_t first = 0; first < n; first += kRefineChunkBins)
      add(first, static_cast<int>(std::min<size_t>(kRefineChunkBins, n - first)));
  };
  for (size_t i = 0; i < start->acc.size(); ++i) {
    RefineAccParams& a = start->acc[i];
    chunks(t.frames.size(), [&](size_t first, int count) {
      ceres::CostFunction* c = NewAccelerometerChunkCost(
          &t, i, first, count, kRefineAccUnit, dp != nullptr, robust);
      out->acc_blocks[i].push_back(
          dp ? problem.AddResidualBlock(c, nullptr, &a.s, a.n.data(), &a.offset[k],
                                        a.r.data(), dp)
             : problem.AddResidualBlock(c, nullptr, &a.s, a.n.data(), &a.offset[k],
                                        a.r.data()));
    });
  }
  if (t.omega_rad_s.empty()) return;
  for (size_t j = 0; j < start->gyr.size(); ++j) {
    if (t.gyro_v[j].empty()) continue;  // no column of this gyro in the trial
    RefineGyroParams& g = start->gyr[j];
    chunks(t.omega_rad_s.size(), [&](size_t first, int count) {
      ceres::CostFunction* c = NewGyroscopeChunkCost(&t, j, first, count, kRefineGyroUnit,
                                                     dp != nullptr, robust);
      out->gyro_blocks[j].push_back(
          dp ? problem.AddResidualBlock(c, nullptr, &g.s, g.n.data(), &g.offset[k], dp)
             : problem.AddResidualBlock(c, nullptr, &g.s, g.n.data(), &g.offset[k]));
    });
  }
}

}  // namespace

Status BuildRefineProblem(const RefineData& data,
                          const RefineOptions& options,
                          std::vector<RigParameters>* rigs,
                          RefineStart* start,
                          RefineProblem* out) {
  const size_t na = data.accelerometers.size(), ng = data.gyroscopes.size();
  ceres::Problem::Options po;
  // Residual blocks are only added: skip the per-block bookkeeping that fast removal
  // needs.
  po.enable_fast_removal = false;
  out->problem = std::make_unique<ceres::Problem>(po);
  out->robust = std::make_unique<RefineRobust>();
  out->robust->loss = options.loss;
  out->robust->scale = options.loss_scale_sigma;
  out->acc_blocks.assign(na, {});
  out->gyro_blocks.assign(ng, {});
  if (rigs)
    for (RigParameters& r : *rigs) r.delta.fill(0.0);
  for (const RefineTrial& t : data.trials) AddTrialBlocks(t, rigs, start, out);
  ceres::Problem& problem = *out->problem;
  for (size_t i = 0; i < na; ++i) {
    if (out->acc_blocks[i].empty())
      return Status::Error("refine: no frame for " + data.accelerometers[i]);
    problem.SetManifold(start->acc[i].n.data(), NewAxisManifold());
  }
  for (size_t j = 0; j < ng; ++j) {
    if (out->gyro_blocks[j].empty())
      return Status::Error("refine: no rig or rest frame for " + data.gyroscopes[j]);
    problem.SetManifold(start->gyr[j].n.data(), NewAxisManifold());
  }
  // A gyro no trial turns keeps its start S and n (its offsets are still solved from
  // the rest trials); reported unobservable.
  for (size_t j : start->unturned) {
    problem.SetParameterBlockConstant(&start->gyr[j].s);
    problem.SetParameterBlockConstant(start->gyr[j].n.data());
  }
  // Session offsets without a single residual (e.g. a session with only SO trials for a
  // gyro) would make the problem singular.
  for (size_t k = 0; k < data.sessions.size(); ++k) {
    for (size_t i = 0; i < na; ++i)
      if (!problem.HasParameterBlock(&start->acc[i].offset[k]))
        return Status::Error("refine: session " + data.sessions[k] +
                             " has no frame for " + data.accelerometers[i]);
    for (size_t j = 0; j < ng; ++j)
      if (!problem.HasParameterBlock(&start->gyr[j].offset[k]))
        return Status::Error("refine: session " + data.sessions[k] +
                             " has no rig or rest frame for " + data.gyroscopes[j]);
  }
  return Status::Ok();
}

Status SolveRefineProblem(const RefineOptions& options,
                          RefineProblem* problem,
                          RefineResult* result,
                          ceres::Solver::Summary* summary) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // One thread, whatever options.num_threads (issue 23): Ceres 2.1 sums the cost and
  // the gradient of the residual blocks per evaluation thread, so their last bits depend
  // on how many threads there are and on how the blocks fell to them. The step's
  // acceptance and the termination read that sum (cost_change / cost is the difference
  // of two nearly equal numbers), so a last-bit difference may change the iterations
  // and every number after them. Measured on the default campaign: the solve takes the
  // same 0.15 s on 1 thread as on 2 (1 and 3 sessions), the Jacobians being cheap
  // beside the factorisation. The covariance's Jacobians still use num_threads: each
  // block writes its own rows and our sums run in row order (estimators/normal_matrix).
  so.num_threads = kRefineSolverThreads;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  ProgressCallback progress(options.progress);
  if (options.progress != nullptr) {
    so.callbacks.push_back(&progress);
    so.update_state_every_iteration = false;
    options.progress->Start("refine: solver", options.max_iterations, "iterations",
                            /*total_is_maximum=*/true);
  }
  ceres::Solve(so, problem->problem.get(), summary);
  if (options.progress != nullptr) options.progress->Finish();
  result->solver_report = summary->BriefReport();
  result->iterations = static_cast<int>(summary->iterations.size()) - 1;
  result->initial_cost = summary->initial_cost;
  result->final_cost = summary->final_cost;
  result->residual_count = static_cast<size_t>(summary->num_residuals);
  if (!summary->IsSolutionUsable())
    return Status::Error("refine: the solver found no usable solution: " +
                         summary->BriefReport());
  return Status::Ok();
}

double RefineFit::AccRms(size_t i) const {
  return std::sqrt(acc_ss[i] / std::max<size_t>(1, acc_count[i]));
}
double RefineFit::GyroRms(size_t j) const {
  return gyro_count[j] ? std::sqrt(gyro_ss[j] / gyro_count[j])
                       : std::numeric_limits<double>::quiet_NaN();
}

// From the problem's own residual blocks (the cost the solver minimised, the rig
// parameters' term J·δp included): each block's residual is (prediction − V)/σ_w, σ_w
// the entry's whitening σ.
RefineFit FitStatistics(const RefineData& data,
                        const RefineOptions& options,
                        const RefineProblem& problem) {
  const size_t na = data.accelerometers.size(), ng = data.gyroscopes.size();
  const double a_scale =
      options.loss != RobustLoss::kNone ? options.loss_scale_sigma : HUGE_VAL;
  RefineRobust::Mode& mode = problem.robust->mode;
  const RefineRobust::Mode solve_mode = mode;
  mode = RefineRobust::Mode::kRaw;  // e itself
  RefineFit fit;
  fit.acc_ss.assign(na, 0.0);
  fit.gyro_ss.assign(ng, 0.0);
  fit.acc_count.assign(na, 0);
  fit.gyro_count.assign(ng, 0);
  // The next block of each channel (blocks are in trial order, then frame order).
  std::vector<size_t> acc_next(na, 0), gyro_next(ng, 0);
  // Statistics of the n entries of one channel in one trial, in its blocks from *next
  // on (kRefineChunkBins entries each, the last shorter).
  std::vector<double> r(kRefineChunkBins);
  auto stats = [&](const std::vector<ceres::ResidualBlockId>& blocks, size_t* next,
                   size_t n, double sigma_w, double sigma_noise, ResidualStats* st) {
    double ss = 0.0;
    for (size_t done = 0; done < n;) {
      const size_t count = std::min<size_t>(kRefineChunkBins, n - done);
      double cost = 0.0;
      CHECK_LT(*next, blocks.size());
      CHECK(problem.problem->EvaluateResidualBlock(blocks[(*next)++],
                                                   /*apply_loss_function=*/false, &cost,
                                                   r.data(), nullptr));
      for (size_t k = 0; k < count; ++k) {
        ss += r[k] * r[k];
        if (std::abs(r[k]) > a_scale) ++st->downweighted;
      }
      done += count;
    }
    ss *= sigma_w * sigma_w;  // V²
    st->rms_v = std::sqrt(ss / std::max<size_t>(1, n));
    st->rms_sigma = st->rms_v / sigma_noise;
    return ss;
  };
  for (const RefineTrial& t : data.trials) {
    const int k = t.session;
    for (size_t i = 0; i < na; ++i) {
      ResidualStats st{t.file, k, data.accelerometers[i], t.frames.size(), 0, 0, 0};
      fit.acc_ss[i] += stats(problem.acc_blocks[i], &acc_next[i], t.frames.size(),
                             t.acc_sigma_v[i], t.acc_sigma_v[i], &st);
      fit.acc_count[i] += t.frames.size();
      fit.per_trial.push_back(st);
    }
    for (size_t j = 0; j < ng && !t.omega_rad_s.empty(); ++j) {
      if (t.gyro_v[j].empty()) continue;  // no column of this gyro in the trial
      ResidualStats st{t.file, k, data.gyroscopes[j], t.omega_rad_s.size(), 0, 0, 0};
      fit.gyro_ss[j] += stats(problem.gyro_blocks[j], &gyro_next[j], t.omega_rad_s.size(),
                              t.gyro_sigma_v[j], t.gyro_noise_sigma_v[j], &st);
      fit.gyro_count[j] += t.omega_rad_s.size();
      fit.per_trial.push_back(st);
    }
  }
  mode = solve_mode;
  return fit;
}

}  // namespace shct
