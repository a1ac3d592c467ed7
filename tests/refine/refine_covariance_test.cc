// Issue 13: the refinement's covariance from the structure of its normal matrix
// (estimators/block_covariance.h: per channel, and the Schur complement onto the rig
// parameters) equals the covariance of the whole problem factored at once
// (ceres::Covariance, SPARSE_QR: the method before), on the tests' short campaign.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "estimators/block_covariance.h"
#include "refine/refine.h"
#include "refine/refine_init.h"
#include "refine/refine_problem.h"
#include "sim/campaign.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Largest difference of two covariances of the same blocks relative to the reference's
// scale: |C − R|_ab / sqrt(R_aa R_bb) (a correlation-sized error), over entries whose
// variances are not zero (the rank-2 ambient axis blocks have none).
double RelativeDifference(const RowMajor& c, const RowMajor& ref) {
  double worst = 0.0;
  for (Eigen::Index a = 0; a < ref.rows(); ++a)
    for (Eigen::Index b = 0; b < ref.cols(); ++b) {
      const double scale = std::sqrt(ref(a, a) * ref(b, b));
      if (scale > 0.0) worst = std::max(worst, std::abs(c(a, b) - ref(a, b)) / scale);
    }
  return worst;
}

// The problem of Refine on a short campaign with spikes, solved (Huber loss, its
// corrector in both covariances), with the rig parameters `rig` (none: channels
// independent).
void CompareOnShortCampaign(const RigParameterOptions& rig_options, const char* name) {
  // 1 % of the accelerometer samples spiked by 0.5 V: the loss's corrector matters.
  sim::CampaignOptions campaign = ShortCampaign(0.25, 3);
  campaign.noise.acc_spike_fraction = 0.01;
  StatusOr<SimulatedSession> s = SimulateSession(campaign, name);
  ASSERT_TRUE(s.ok()) << s.status().message();
  const std::vector<SessionManifest> sessions = {s->session};
  RefineOptions options;
  options.rig = rig_options;
  std::vector<RigParameters> rigs;
  if (rig_options.Any()) {
    StatusOr<std::vector<RigParameters>> r =
        CollectRigParameters(sessions, options.use_mp, options.use_dp_static,
                             options.use_dp_dynamic, options.rig);
    ASSERT_TRUE(r.ok()) << r.status().message();
    rigs = *r;
  }
  std::vector<RigParameters>* rp = rigs.empty() ? nullptr : &rigs;
  StatusOr<RefineData> data = CollectRefineData(sessions, options, rp, nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  StatusOr<RefineStart> start =
      StartValues(sessions, *data, std::nullopt, options, nullptr);
  ASSERT_TRUE(start.ok()) << start.status().message();
  RefineProblem problem;
  ASSERT_TRUE(BuildRefineProblem(*data, options, rp, &*start, &problem).ok());
  if (rp) SetRigManifolds(problem.problem.get(), rp);
  RefineResult result;
  ceres::Solver::Summary summary;
  ASSERT_TRUE(SolveRefineProblem(options, &problem, &result, &summary).ok());

  // Every channel a group, the rig blocks shared.
  std::vector<CovarianceGroup> groups;
  std::vector<const double*> all;
  for (size_t i = 0; i < start->acc.size(); ++i) {
    RefineAccParams& a = start->acc[i];
    CovarianceGroup g{{&a.s, a.n.data(), a.r.data()}, problem.acc_blocks[i]};
    for (double& o : a.offset) g.blocks.push_back(&o);
    groups.push_back(g);
  }
  for (size_t j = 0; j < start->gyr.size(); ++j) {
    RefineGyroParams& y = start->gyr[j];
    CovarianceGroup g{{&y.s, y.n.data()}, problem.gyro_blocks[j]};
    for (double& o : y.offset) g.blocks.push_back(&o);
    groups.push_back(g);
  }
  std::vector<double*> shared;
  for (RigParameters& r : rigs)
    if (r.AnyFree() && problem.problem->HasParameterBlock(r.delta.data()))
      shared.push_back(r.delta.data());
  for (const CovarianceGroup& g : groups)
    all.insert(all.end(), g.blocks.begin(), g.blocks.end());
  all.insert(all.end(), shared.begin(), shared.end());

  // Both on the Jacobians of ceres::Covariance's loss corrector (refine/refine_costs.h).
  problem.robust->mode = RefineRobust::Mode::kCorrected;
  BlockCovariance structured;
  BlockCovarianceOptions bo;
  bo.num_threads = 2;
  ASSERT_TRUE(structured.Compute(problem.problem.get(), groups, shared, bo));

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.apply_loss_function = true;
  co.num_threads = 2;
  ceres::Covariance reference(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t a = 0; a < all.size(); ++a)
    for (size_t b = a; b < all.size(); ++b) pairs.push_back({all[a], all[b]});
  ASSERT_TRUE(reference.Compute(pairs, problem.problem.get()));

  int dim = 0;
  for (const double* b : all) dim += problem.problem->ParameterBlockSize(b);
  RowMajor c(dim, dim), ref(dim, dim);
  ASSERT_TRUE(structured.GetCovarianceMatrix(all, c.data()));
  ASSERT_TRUE(reference.GetCovarianceMatrix(all, ref.data()));
  const double worst = RelativeDifference(c, ref);
  std::printf(
      "%s: %d coordinates, %zu groups, %zu shared blocks: max |C − C_ref| / σσ = %.2e\n",
      name, dim, groups.size(), shared.size(), worst);
  // 1e-6 (issue 13). Both invert the same normal matrix; they differ by rounding only,
  // the normal equations' ε·cond² of a column-scaled channel block: with cond ≲ 1e4,
  // 2e-16 · 1e8 = 2e-8, well below 1e-6.
  EXPECT_LT(worst, 1e-6);
}

TEST(RefineCovariance, PerChannelBlocksEqualTheWholeProblemsCovariance) {
  CompareOnShortCampaign(RigParameterOptions(), "refine_cov_channels");
}

TEST(RefineCovariance, SchurComplementOntoTheRigParametersEqualsTheJointCovariance) {
  RigParameterOptions rig;
  rig.encoder_zeros = true;
  rig.dp_slider = true;
  CompareOnShortCampaign(rig, "refine_cov_rigs");
}

}  // namespace
}  // namespace shct
