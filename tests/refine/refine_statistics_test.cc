// Issue 13: refine's per-trial residual statistics are those of the cost the solver
// minimised — with rig parameters refined, the rig term J·δp included. And the σ that
// whitens them (refine/refine_noise.h), measured by the one rest-noise estimator
// (estimators/noise_statistics.h RestNoiseSigma), against the σ of simulated white
// noise (fixed seeds; tolerances from the estimator's sampling spread sqrt(1/(2N))).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "refine/refine.h"
#include "refine/refine_noise.h"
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

// rest[c][k]: channel c in rest trial k, white noise of sigma[c] about an offset of
// 2.5 V, with spikes where asked.
std::vector<std::vector<Eigen::VectorXd>> Rests(const std::vector<double>& sigma,
                                                size_t trials,
                                                size_t n,
                                                double spike_sigmas,
                                                std::mt19937_64* rng) {
  std::normal_distribution<double> e(0.0, 1.0);
  std::vector<std::vector<Eigen::VectorXd>> out(sigma.size());
  for (size_t c = 0; c < sigma.size(); ++c) {
    for (size_t k = 0; k < trials; ++k) {
      Eigen::VectorXd v(static_cast<Eigen::Index>(n));
      for (size_t t = 0; t < n; ++t) {
        v[t] = 2.5 + sigma[c] * e(*rng);
        if (spike_sigmas > 0.0 && t % 400 == 7) v[t] += spike_sigmas * sigma[c];
      }
      out[c].push_back(std::move(v));
    }
  }
  return out;
}

// Three accelerometers and two gyros, two 1 s rest trials at 1 kHz each (N = 2000 per
// channel). σ₁ per channel to 4 sampling σ, 4 sqrt(1/(2N)) = 6.3 %; the bin of 5:
// σ₁ sqrt(κ/5) with κ pooled over the sensor type from σ₅ of N/5 = 400 bin means per
// channel (sqrt(1/(2·400)) = 3.5 % each; κ ∝ σ₅²/σ₁² pooled over 2–3 channels: ≤ 6 %,
// its square root ≤ 3 %, with σ₁'s 1.6 %: 4σ = 14 %). Then the same records with a
// 1000σ spike every 400 samples (3 per trial), which the estimator cuts: σ₁ the same
// to 1 % (the 12 values cut of 2000 move the std by ~0.1 %).
TEST(RefineNoise, BinSigmaOfWhiteNoiseAgainstTruth) {
  const std::vector<double> sigma = {0.4e-3, 0.5e-3, 0.3e-3, 0.3e-3, 0.2e-3};
  const size_t accelerometers = 3, trials = 2, n = 1000;
  std::mt19937_64 rng(31);
  RefineNoise clean(Rests(sigma, trials, n, 0.0, &rng), accelerometers, 1e-6);
  const std::vector<double> s1 = clean.BinSigma(1);
  const std::vector<double> s5 = clean.BinSigma(5);
  ASSERT_EQ(s1.size(), sigma.size());
  const double tol1 = 4.0 * std::sqrt(1.0 / (2.0 * trials * n));
  for (size_t c = 0; c < sigma.size(); ++c) {
    EXPECT_NEAR(s1[c] / sigma[c], 1.0, tol1) << c;
    EXPECT_NEAR(s5[c] / (sigma[c] / std::sqrt(5.0)), 1.0, 0.14) << c;
  }
  EXPECT_EQ(clean.RestBins(5), trials * n / 5);

  std::mt19937_64 same(31);  // the same noise, plus the spikes
  RefineNoise spiked(Rests(sigma, trials, n, 1000.0, &same), accelerometers, 1e-6);
  const std::vector<double> d1 = spiked.BinSigma(1);
  for (size_t c = 0; c < sigma.size(); ++c) EXPECT_NEAR(d1[c] / s1[c], 1.0, 0.01) << c;
  // The floor: a noise-free channel gets min_sigma_v.
  RefineNoise silent({{Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), 2.5)}}, 1,
                     1e-6);
  EXPECT_EQ(silent.BinSigma(1).front(), 1e-6);
}

}  // namespace
}  // namespace shct
