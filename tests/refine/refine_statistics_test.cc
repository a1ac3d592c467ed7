// Issue 13: refine's per-trial residual statistics are those of the cost the solver
// minimised — with rig parameters refined, the rig term J·δp included.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "refine/refine.h"
#include "sim/campaign.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

// A DP rig whose first encoder zero is wrong by 1° (as in
// RefineRigParameters.RecoversAWrongEncoderZeroAndSlider, there 0.3°), refined with the
// encoder zeros on and ONE pass of the outer loop, so that the solved δp is the whole
// 1° (not the small last update of several passes; the linearisation's error, ½(1°)² =
// 1.5e-4 of 1 g, is well below the noise). Least squares (loss none) and raw
// gyro voltages (match_gyro_transfer off): every residual is then whitened by its own
// noise σ, and the statistics must add up to the solver's own cost.
TEST(RefineStatistics, PerTrialResidualsAreThoseOfTheSolvedCostWithRigParameters) {
  sim::CampaignOptions options = ShortCampaign(0.25, 5);
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_statistics_rig");
  ASSERT_TRUE(s.ok()) << s.status().message();
  SessionManifest session = s->session;
  for (TrialEntry& e : session.trials)
    if (e.rig == "dp.yaml" && e.rig_description)
      e.rig_description->joints[0].zero_deg += 1.0;

  RefineOptions o;
  o.loss = RobustLoss::kNone;
  o.match_gyro_transfer = false;
  o.rig.encoder_zeros = true;
  o.rig.max_passes = 1;
  StatusOr<RefineResult> r = Refine({session}, std::nullopt, o, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->rig_passes, 1);

  // 1. ½ Σ n rms_sigma² is the solver's final cost ½ Σ (e/σ)² (loss none): both are
  //    sums of the same squares, so they agree to rounding (1e-9 relative; the old
  //    statistics, at δp = 0, are off by the 1° misfit of the DP trials).
  double half_ss = 0.0;
  for (const ResidualStats& st : r->residuals)
    half_ss += 0.5 * static_cast<double>(st.residuals) * st.rms_sigma * st.rms_sigma;
  std::printf("½ Σ n rms² = %.9g, final cost %.9g\n", half_ss, r->final_cost);
  EXPECT_NEAR(half_ss / r->final_cost, 1.0, 1e-9);

  // 2. Where the model holds, the rms of whitened residuals is 1: over the DP trials'
  //    accelerometers (≥ 600 residuals each, rms sampling spread 1/sqrt(2n) < 3 %), the
  //    whitening σ from the rest trials (±3 % for a short rest trial binned by 5:
  //    refine/refine.h "Whitening") and the fitted parameters' share (p/n ≈ 1 %): within
  //    ±15 % (5 × the ~3 % of each). At δp = 0 the 1° zero error turns 1 g by
  //    0.017 rad, 171 mm/s² (the statistics before issue 13: 1.13 … 1.96 σ).
  int dp_rows = 0;
  for (const ResidualStats& st : r->residuals) {
    if (st.file.rfind("dp_", 0) != 0 || st.channel.rfind("acc_", 0) != 0) continue;
    ++dp_rows;
    EXPECT_GT(st.rms_sigma, 0.85) << st.file << " " << st.channel;
    EXPECT_LT(st.rms_sigma, 1.15) << st.file << " " << st.channel;
  }
  EXPECT_GT(dp_rows, 0);
}

}  // namespace
}  // namespace shct
