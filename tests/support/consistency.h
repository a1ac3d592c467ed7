#pragma once
// Is a reported σ the spread Monte Carlo sees? (issue 18.) For n independent errors eᵢ
// with reported σᵢ, if the σ are right Σ (eᵢ/σᵢ)² ~ χ²ₙ. `ZBand` accepts when that sum
// lies between the χ²ₙ quantiles p and 1 − p (both sides: a σ too large fails as surely
// as one too small). The quantiles are Wilson–Hilferty's cube-root normal approximation,
//     χ²ₙ(q) ≈ n (1 − 2/(9n) + z_q √(2/(9n)))³,
// written by hand (no Debian package we use has a χ² quantile): relative error < 1 % of
// the quantile for n ≥ 10 at the tails used here, negligible next to the band's width.
//
// The z's must be independent: errors common to many channels (a g₀, a tip length, a
// rig geometry error) are one draw per campaign, so pool such classes over seeds, not
// over the channels of one campaign.
//
// `BandFailsWhenScaled` is the power check the issue asks of every such test: the same
// errors with σ ×3 and σ ÷3 must both fall outside the band (n ≳ 20 at p = 1e-3).
//
// Example:
//   ZStatistics z;
//   for (...) z.Add(estimate - truth, reported_sigma);
//   EXPECT_TRUE(z.InBand(1e-3)) << z.Text();
//   EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << z.Text();

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "estimators/chi_square.h"

namespace shct::testing_util {

// χ²ₙ quantile: P(χ²ₙ ≤ x) = q (estimators/chi_square.h, Wilson–Hilferty).
inline double ChiSquareQuantile(double n, double q) {
  return ChiSquareUpperQuantile(n, 1 - q);
}

class ZStatistics {
 public:
  void Add(double error, double sigma) {
    errors_.push_back(error);
    sigmas_.push_back(sigma);
  }
  size_t n() const { return errors_.size(); }
  // Σ (e / (scale σ))²
  double SumZ2(double sigma_scale = 1.0) const {
    double s = 0.0;
    for (size_t i = 0; i < errors_.size(); ++i) {
      const double z = errors_[i] / (sigma_scale * sigmas_[i]);
      s += z * z;
    }
    return s;
  }
  double MeanZ2() const { return n() ? SumZ2() / n() : 0.0; }
  bool InBand(double p, double sigma_scale = 1.0) const {
    if (n() == 0) return false;
    const double s = SumZ2(sigma_scale);
    return s >= ChiSquareQuantile(n(), p) && s <= ChiSquareQuantile(n(), 1 - p);
  }
  bool BandFailsWhenScaled(double p) const {
    return !InBand(p, 3.0) && !InBand(p, 1.0 / 3.0);
  }
  std::string Text() const {
    char buf[200];
    std::snprintf(buf, sizeof buf, "n %zu, mean z² %.3f, band of the mean [%.3f, %.3f]",
                  n(), MeanZ2(), ChiSquareQuantile(n(), 1e-3) / n(),
                  ChiSquareQuantile(n(), 1 - 1e-3) / n());
    return buf;
  }

 private:
  std::vector<double> errors_, sigmas_;
};

}  // namespace shct::testing_util
