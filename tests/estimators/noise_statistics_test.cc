// The rest-noise estimator and the two spreads beside it (estimators/noise_statistics.h)
// against hand-derived values and simulated noise of known σ (fixed seeds; every
// tolerance derived from the sampling spread stated in the header or the comment).
#include "estimators/noise_statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace shct {
namespace {

constexpr double kSigma = 0.4e-3;  // V, the simulator's accelerometer noise
constexpr int kN = 1000;           // samples: a 1 s rest trial at 1 kHz

Eigen::VectorXd WhiteNoise(int n, double sigma, std::mt19937_64* rng) {
  std::normal_distribution<double> e(0.0, sigma);
  Eigen::VectorXd v(n);
  for (int k = 0; k < n; ++k) v[k] = 2.5 + e(*rng);  // about a 2.5 V offset
  return v;
}

// 4 sampling σ of a std from n Gaussian values: 4 sqrt(1/(2n)).
double FourSigma(int n) { return 4.0 * std::sqrt(1.0 / (2.0 * n)); }

std::pair<double, double> MeanStd(const std::vector<double>& x) {
  double m = 0.0, ss = 0.0;
  for (double a : x) m += a;
  m /= x.size();
  for (double a : x) ss += (a - m) * (a - m);
  return {m, std::sqrt(ss / (x.size() - 1))};
}

// v = 0, 1, 0, 1: median ½, deviations ±½ (MAD ½: all kept), std (n − 1) sqrt(1/3);
// spread about the mean ½; Δv = 1, −1, 1 (mean ⅓, deviations ⅔, −⁴⁄₃, ⅔: Σ² = 24/9
// over 3) gives sqrt(8/9)/√2 = ⅔; the smallest step is 1. One toggle in seven samples:
// MAD 0, so only the six zeros are kept (std 0) and the floor q/2 gives ½.
TEST(NoiseStatistics, HandDerivedValues) {
  const Eigen::Vector4d v(0.0, 1.0, 0.0, 1.0);
  EXPECT_NEAR(RestNoiseSigma(v), std::sqrt(1.0 / 3.0), 1e-15);
  EXPECT_DOUBLE_EQ(SpreadSigma(v), 0.5);
  EXPECT_NEAR(DifferenceSpreadSigma(v), 2.0 / 3.0, 1e-15);
  EXPECT_DOUBLE_EQ(SmallestStep(v), 1.0);
  Eigen::VectorXd toggle = Eigen::VectorXd::Zero(7);
  toggle[3] = 1.0;
  EXPECT_DOUBLE_EQ(RestNoiseSigma(toggle), 0.5);
  // A constant never varies: no noise, no step; fewer than 2 samples: nothing.
  const Eigen::VectorXd flat = Eigen::VectorXd::Constant(50, 2.5);
  EXPECT_EQ(RestNoiseSigma(flat), 0.0);
  EXPECT_EQ(SpreadSigma(flat), 0.0);
  EXPECT_TRUE(std::isinf(SmallestStep(flat)));
  EXPECT_EQ(RestNoiseSigma(Eigen::VectorXd::Constant(1, 2.5)), 0.0);
}

// 400 records of white noise: the mean of σ/σ_true is 1 to 4 standard errors,
// 4 sqrt(1/(2N))/√400 = 4.5e-3 (the bias, −3/(4N) = −7.5e-4, and the 5σ₀ cut, 6e-7 of
// the samples, are far inside), and the spread of σ/σ_true is the header's
// sqrt(1/(2N)) = 2.24 %, against sqrt(3/(4N)) = 2.74 % for the frame-difference spread
// on the same records, each to the ±3.5 % (1σ) relative error of a std from 400
// values: ±15 % (4σ) accepted.
TEST(NoiseStatistics, WhiteNoiseAgainstTruthAndTheDifferenceSpread) {
  std::mt19937_64 rng(20);
  const int records = 400;
  std::vector<double> robust(records), difference(records);
  for (int r = 0; r < records; ++r) {
    const Eigen::VectorXd v = WhiteNoise(kN, kSigma, &rng);
    robust[r] = RestNoiseSigma(v) / kSigma;
    difference[r] = DifferenceSpreadSigma(v) / kSigma;
  }
  const auto [r_mean, r_std] = MeanStd(robust);
  const auto [d_mean, d_std] = MeanStd(difference);
  EXPECT_NEAR(r_mean, 1.0, 4.5e-3);
  EXPECT_NEAR(d_mean, 1.0, 4.0 * std::sqrt(3.0 / (4.0 * kN)) / std::sqrt(records));
  const double r_expected = std::sqrt(1.0 / (2.0 * kN));
  const double d_expected = std::sqrt(3.0 / (4.0 * kN));
  EXPECT_NEAR(r_std, r_expected, 0.15 * r_expected);
  EXPECT_NEAR(d_std, d_expected, 0.15 * d_expected);
  std::printf("  relative spread of σ: robust std %.4f, frame difference %.4f\n", r_std,
              d_std);
}

// Spikes of 1000σ in 0.2 % of the samples (the refine tests' 0.5 V): the plain spreads
// follow sqrt(σ² + f A²) ≈ 45σ (to 2 %: the noise's share is 1/2000 of the variance),
// the estimator keeps σ to 4 sampling σ, the spikes being far outside its 5σ₀ cut.
TEST(NoiseStatistics, BlindToSpikes) {
  std::mt19937_64 rng(22);
  const int n = 5000;
  Eigen::VectorXd v = WhiteNoise(n, kSigma, &rng);
  const double spike = 1000.0 * kSigma;
  int spikes = 0;
  for (int k = 10; k < n; k += 500) {  // 10 spikes, alternating sign: f = 0.2 %
    v[k] += (spikes % 2 ? -spike : spike);
    ++spikes;
  }
  const double f = static_cast<double>(spikes) / n;
  EXPECT_NEAR(RestNoiseSigma(v) / kSigma, 1.0, FourSigma(n));
  const double plain = std::sqrt(kSigma * kSigma + f * spike * spike);
  EXPECT_NEAR(SpreadSigma(v) / plain, 1.0, 0.02);
  EXPECT_NEAR(DifferenceSpreadSigma(v) / plain, 1.0, 0.02);
}

// What the estimator does not do, and the rest check does: a slow sway of A = 3σ at
// 2 Hz (two whole periods of 1 kHz samples) widens every spread, the estimator's as the
// plain one (sqrt(s² + A²/2), s the noise's own spread: the 5σ₀ cut keeps every sample,
// so they differ by the n − 1 only, 5e-4), while the frame-to-frame spread hardly moves:
// the sway changes each Δv by at most A·2π·2/1000 = 0.038σ, adding (A ω h)²/4 =
// 3.6e-4 σ² to σ_d² (1.8e-4 of σ_d). The plain spread's tolerance: the noise–sway cross
// term 2 Σ e s / N, of std 2 s A/√(2N) = 0.13σ² against 5.5σ² (1.2 % of the std; 4 of
// them, 5 %).
TEST(NoiseStatistics, SlowMotionWidensTheSpreadsButNotTheDifferences) {
  std::mt19937_64 rng(21);
  const Eigen::VectorXd noise = WhiteNoise(kN, kSigma, &rng);
  const double amplitude = 3.0 * kSigma;
  Eigen::VectorXd sway = noise;
  for (int k = 0; k < kN; ++k)
    sway[k] += amplitude * std::sin(2.0 * M_PI * 2.0 * k / 1000.0);
  const double s = SpreadSigma(noise);
  EXPECT_NEAR(SpreadSigma(sway) / std::sqrt(s * s + amplitude * amplitude / 2.0), 1.0,
              0.05);
  EXPECT_NEAR(RestNoiseSigma(sway) / SpreadSigma(sway), 1.0, 1e-3);
  EXPECT_NEAR(DifferenceSpreadSigma(sway) / DifferenceSpreadSigma(noise), 1.0, 1e-3);
}

// A quantised channel below its ADC step (σ = 0.3 q) leaves its code in ~10 % of the
// samples only (|e| > q/2 = 1.67σ): most deviations from the median are 0, so the MAD
// and the robust std are 0 and the floor gives q/2 exactly; far above (σ = 10 q) the
// floor is inactive and σ is the quantised signal's, sqrt(σ² + q²/12), to 4 sampling σ.
TEST(NoiseStatistics, QuantisedChannelsAndTheStepFloor) {
  const double q = 5.0 / 65536.0;  // 16 bits over 5 V
  std::mt19937_64 rng(23);
  for (const double sigma : {0.3 * q, 10.0 * q}) {
    Eigen::VectorXd v = WhiteNoise(kN, sigma, &rng);
    for (Eigen::Index k = 0; k < v.size(); ++k) v[k] = std::round(v[k] / q) * q;
    if (sigma < q) {
      EXPECT_NEAR(RestNoiseSigma(v), 0.5 * q, 1e-12 * q);
    } else {
      EXPECT_NEAR(RestNoiseSigma(v) / std::sqrt(sigma * sigma + q * q / 12.0), 1.0,
                  FourSigma(kN));
    }
  }
}

// Records are pooled, each about its own median: one record alone gives the
// single-record value exactly; two records at offsets 1 V apart give σ, to 4 sampling σ
// of 2N samples. Bins of m = 5: white noise gives σ/√5 (to 4 sampling σ of the 400 bin
// means), and the moving average e_k + e_{k−1}, correlated over 2 samples, is counted as
// it is: its mean of 5 has variance (5·2σ² + 2·4·σ²)/25 = 0.72σ², i.e. 0.849σ, not the
// sqrt(2/5) = 0.632σ that white noise of its per-sample σ (√2 σ) would give.
TEST(NoiseStatistics, RecordsArePooledAndBinned) {
  std::mt19937_64 rng(24);
  const Eigen::VectorXd a = WhiteNoise(kN, kSigma, &rng);
  Eigen::VectorXd b = WhiteNoise(kN, kSigma, &rng);
  EXPECT_EQ(RestNoiseSigma(std::vector<Eigen::VectorXd>{a}), RestNoiseSigma(a));
  b.array() += 1.0;
  const std::vector<Eigen::VectorXd> both = {a, b};
  EXPECT_NEAR(RestNoiseSigma(both) / kSigma, 1.0, FourSigma(2 * kN));
  EXPECT_NEAR(RestNoiseSigma(both, 5) / (kSigma / std::sqrt(5.0)), 1.0,
              FourSigma(2 * kN / 5));
  Eigen::VectorXd ma(2 * kN);
  const Eigen::VectorXd e = WhiteNoise(2 * kN + 1, kSigma, &rng);
  for (int k = 0; k < 2 * kN; ++k) ma[k] = e[k + 1] + e[k] - 2.5;
  EXPECT_NEAR(
      RestNoiseSigma(std::vector<Eigen::VectorXd>{ma}, 5) / (std::sqrt(0.72) * kSigma),
      1.0, FourSigma(2 * kN / 5));
}

}  // namespace
}  // namespace shct
