// Refine's whitening σ (calib/refine_noise.h), measured by the one rest-noise estimator
// (estimators/noise_statistics.h RestNoiseSigma), against the σ of simulated white
// noise (fixed seeds; tolerances from the estimator's sampling spread sqrt(1/(2N))).
#include "calib/refine_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace shct {
namespace {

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
