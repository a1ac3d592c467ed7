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

namespace shct::testing_util {

// Standard normal quantile Φ⁻¹(q), 0 < q < 1 (Acklam's rational approximation, relative
// error < 1.2e-9; by hand, as above).
inline double NormalQuantile(double q) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                             -2.759285104469687e+02, 1.383577518672690e+02,
                             -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                             -1.556989798598866e+02, 6.680131188771972e+01,
                             -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                             -2.400758277161838e+00, -2.549732539343734e+00,
                             4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                             2.445134137142996e+00, 3.754408661907416e+00};
  const double lo = 0.02425;
  if (q < lo) {
    const double t = std::sqrt(-2 * std::log(q));
    return (((((c[0] * t + c[1]) * t + c[2]) * t + c[3]) * t + c[4]) * t + c[5]) /
           ((((d[0] * t + d[1]) * t + d[2]) * t + d[3]) * t + 1);
  }
  if (q > 1 - lo) return -NormalQuantile(1 - q);
  const double u = q - 0.5, r = u * u;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * u /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

// χ²ₙ quantile (Wilson–Hilferty, above).
inline double ChiSquareQuantile(double n, double q) {
  const double k = 2.0 / (9.0 * n);
  const double x = 1.0 - k + NormalQuantile(q) * std::sqrt(k);
  return n * x * x * x;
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
