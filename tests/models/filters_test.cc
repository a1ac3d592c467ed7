#include "models/filters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "core/units.h"

namespace shct {
namespace {

// |H(f)| of one pass, from the closed form (independent of the sections).
double AnalyticMagnitude(int order, double f, double fc, double fs) {
  const double ratio = std::tan(kPi * f / fs) / std::tan(kPi * fc / fs);
  return 1.0 / std::sqrt(1.0 + std::pow(ratio, 2.0 * order));
}

// H(f) from the analog prototype Π 1/(jΩ − pₖ), pₖ = exp(jπ(2k+N−1)/(2N)), at the
// prewarped Ω = tan(πf/fs)/tan(πfc/fs): the bilinear transform maps it onto H(e^{jωT}).
std::complex<double> AnalogPrototype(int order, double f, double fc, double fs) {
  const double omega = std::tan(kPi * f / fs) / std::tan(kPi * fc / fs);
  std::complex<double> h(1.0, 0.0);
  for (int k = 1; k <= order; ++k) {
    const std::complex<double> p =
        std::polar(1.0, kPi * (2.0 * k + order - 1) / (2.0 * order));
    h /= std::complex<double>(0.0, omega) - p;
  }
  return h;
}

std::vector<double> Sampled(size_t n, double fs, double (*f)(double)) {
  std::vector<double> x(n);
  for (size_t i = 0; i < n; ++i) x[i] = f(static_cast<double>(i) / fs);
  return x;
}

TEST(ButterworthTest, MagnitudeAndPhaseMatchAnalyticForOrders1To8) {
  const double fs = 1000.0;
  for (int order = 1; order <= 8; ++order) {
    for (double fc : {5.0, 20.0, 100.0, 400.0}) {
      const ButterworthLowPass filter(order, fc, fs);
      EXPECT_EQ(static_cast<int>(filter.sections().size()), (order + 1) / 2);
      // Rounding (eps per operation on O(1) coefficients) is amplified near DC by the
      // poles close to z = 1, by ≈ 1/K² (K = tan(π fc/fs)) per section.
      const double k = std::tan(kPi * fc / fs);
      const double tol = 1e-14 + filter.sections().size() * 2.2e-16 / (k * k);
      for (double f : {0.0, 1.0, 0.5 * fc, fc, 1.3 * fc, 2.0 * fc, 0.45 * fs}) {
        if (f >= 0.5 * fs) continue;
        const std::complex<double> h = filter.Response(f);
        EXPECT_NEAR(std::abs(h), AnalyticMagnitude(order, f, fc, fs), tol)
            << "order " << order << " fc " << fc << " f " << f;
        EXPECT_LT(std::abs(h - AnalogPrototype(order, f, fc, fs)), tol)
            << "order " << order << " fc " << fc << " f " << f;
      }
      // −3 dB per pass at the cut-off, so −6 dB for the forward–backward filter.
      EXPECT_NEAR(std::abs(filter.Response(fc)), 1.0 / std::sqrt(2.0), tol);
      EXPECT_NEAR(std::norm(filter.Response(fc)), 0.5, 2.0 * tol);
      EXPECT_NEAR(std::abs(filter.Response(0.0)), 1.0, tol);  // unit DC gain
    }
  }
}

TEST(ButterworthTest, MagnitudeIsMonotoneAndPassbandFlat) {
  const double fs = 1000.0;
  for (int order = 1; order <= 8; ++order) {
    const ButterworthLowPass filter(order, 50.0, fs);
    double previous = 1.0 + 1e-13;
    for (int i = 0; i <= 2000; ++i) {
      const double f = 0.5 * fs * i / 2000.0 * (1.0 - 1e-9);
      const double mag = std::abs(filter.Response(f));
      // Rounding of |H| ≈ 1e-15; the true curve strictly decreases.
      EXPECT_LE(mag, previous + 1e-14) << "order " << order << " f " << f;
      previous = mag;
      // Maximally flat: 1 − |H| ≈ ½ (f/fc)^{2N} ≤ ½·0.1² = 0.005 below fc/10.
      if (f <= 5.0) {
        EXPECT_GT(mag, 1.0 - 0.5 * std::pow(f / 50.0, 2 * order) - 1e-12);
      }
    }
  }
}

TEST(ButterworthTest, HighOrderLowCutoffIsStable) {
  // Order 10, fc/fs = 2.5e-4: a single transfer-function polynomial would lose all
  // digits here; the sections keep the analytic response and a settling step response.
  const double fs = 2000.0, fc = 0.5;
  const ButterworthLowPass filter(10, fc, fs);
  // Rounding near DC amplified by 1/K² = 1.6e6 per section (see above): 5 sections.
  const double k = std::tan(kPi * fc / fs);
  const double tol = 5 * 2.2e-16 / (k * k);  // 1.8e-9
  for (double f : {0.0, 0.1, 0.4, 0.5, 0.7, 2.0}) {
    EXPECT_NEAR(std::abs(filter.Response(f)), AnalyticMagnitude(10, f, fc, fs), tol);
  }
  // Step response: the slowest pole decays as (1 − 2.5e-4)ⁿ, ≈ 1e-21 after 2e5 samples;
  // what remains is the recursion's rounding, amplified as above.
  const std::vector<double> step = filter.Filter(std::vector<double>(200000, 1.0));
  for (double v : step) ASSERT_TRUE(std::isfinite(v) && v > -0.5 && v < 1.5);
  EXPECT_NEAR(step.back(), 1.0, tol);
  // FiltFilt filters the residual from the fitted line, which is 0 for a constant.
  const std::vector<double> constant = filter.FiltFilt(std::vector<double>(5000, -2.5));
  for (double v : constant) ASSERT_NEAR(v, -2.5, 1e-13);
}

TEST(ButterworthTest, FilterSteadyStateMatchesResponse) {
  // Checks the DF2T recursion against Response (independent code paths): after the
  // transient (radius ≤ 0.952 for order 4 at fc/fs = 0.02: 0.952^2000 ≈ 1e-43), a
  // causal pass of sin(ωt) is |H| sin(ωt + arg H).
  const double fs = 1000.0, f = 13.0;
  const ButterworthLowPass filter(4, 20.0, fs);
  std::vector<double> x(4000);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::sin(2.0 * kPi * f * i / fs);
  const std::vector<double> y = filter.Filter(x);
  const std::complex<double> h = filter.Response(f);
  for (size_t i = 2000; i < x.size(); ++i) {
    const double expected = std::abs(h) * std::sin(2.0 * kPi * f * i / fs + std::arg(h));
    ASSERT_NEAR(y[i], expected, 1e-12);  // rounding of a 4000-step recursion
  }
}

TEST(ButterworthTest, FiltFiltHasZeroPhase) {
  // Two passband tones: out = |H(f)|² × in exactly (no shift) away from the edges,
  // where the edge transients have decayed (≤ 0.952^1000 ≈ 1e-21).
  const double fs = 1000.0;
  const ButterworthLowPass filter(4, 20.0, fs);
  const size_t n = 4000;
  std::vector<double> x(n), expected(n);
  const double g5 = std::norm(filter.Response(5.0));
  const double g12 = std::norm(filter.Response(12.0));
  for (size_t i = 0; i < n; ++i) {
    const double t = i / fs;
    x[i] = std::sin(2.0 * kPi * 5.0 * t) + 0.5 * std::cos(2.0 * kPi * 12.0 * t + 0.3);
    expected[i] = g5 * std::sin(2.0 * kPi * 5.0 * t) +
                  0.5 * g12 * std::cos(2.0 * kPi * 12.0 * t + 0.3);
  }
  const std::vector<double> y = filter.FiltFilt(x);
  for (size_t i = 1000; i + 1000 < n; ++i) ASSERT_NEAR(y[i], expected[i], 1e-10);

  // Cross-correlation of output and input peaks at lag 0 (no delay).
  double best = -1e300;
  int best_lag = 99;
  for (int lag = -20; lag <= 20; ++lag) {
    double c = 0.0;
    for (size_t i = 1000; i + 1000 < n; ++i) c += y[i + lag] * x[i];
    if (c > best) best = c, best_lag = lag;
  }
  EXPECT_EQ(best_lag, 0);
}

TEST(ButterworthTest, ConstantAndRampSurviveFiltFiltIncludingEdges) {
  // Odd extension + line steady-state start: exact to rounding at every sample (the
  // cascade only sees the ~eps residual from the fitted line; values ≤ 30, so rounding of
  // the line itself ≲ 1e-14; 1e-12 is a generous bound), for long signals and for signals
  // shorter than the pad (fc = 1 Hz: pad ≈ 17000 samples ≫ n = 50).
  for (double fc : {20.0, 1.0}) {
    for (int order : {1, 2, 5, 8}) {
      const ButterworthLowPass filter(order, fc, 1000.0);
      for (size_t n : {50u, 600u, 3000u}) {
        std::vector<double> constant(n, 3.7), ramp(n);
        for (size_t i = 0; i < n; ++i) ramp[i] = 2.0 - 0.01 * i;
        const std::vector<double> yc = filter.FiltFilt(constant);
        const std::vector<double> yr = filter.FiltFilt(ramp);
        for (size_t i = 0; i < n; ++i) {
          ASSERT_NEAR(yc[i], 3.7, 1e-12) << fc << " " << order << " " << n << " " << i;
          ASSERT_NEAR(yr[i], ramp[i], 1e-12)
              << fc << " " << order << " " << n << " " << i;
        }
      }
    }
  }
}

TEST(ButterworthTest, DocumentedEdgeBehaviour) {
  // filters.h: for x = cos(ωt) (largest curvature at the ends), order 4, the end values
  // are kept (point symmetry; what is left is the pad start-up transient, decayed to
  // 1e-9 of a residual ≤ 2), the second derivative falls to ≈ 0 at the end sample, and
  // beyond 2 fs/fc samples slope and curvature are within 1 % of their peaks.
  const double fs = 1000.0, w = 2.0 * kPi * 2.0;
  const size_t n = 3000;
  std::vector<double> x(n);
  for (size_t i = 0; i < n; ++i) x[i] = std::cos(w * i / fs);
  for (double fc : {20.0, 5.0}) {
    const LowPassOptions options{4, fc};
    const std::vector<double> y = LowPassZeroPhase(x, fs, options);
    const std::vector<double> d = Derivative(x, fs, options);
    const std::vector<double> dd = SecondDerivative(x, fs, options);
    EXPECT_NEAR(y[0], x[0], 2e-9);
    EXPECT_NEAR(y[n - 1], x[n - 1], 2e-9);
    EXPECT_LT(std::abs(dd[0]), 0.02 * w * w);  // true value −ω²: ~100 % bias
    const size_t edge = static_cast<size_t>(2.0 * fs / fc);
    for (size_t i = edge; i + edge < n; ++i) {
      ASSERT_NEAR(d[i], -w * std::sin(w * i / fs), 0.01 * w) << fc << " " << i;
      ASSERT_NEAR(dd[i], -w * w * std::cos(w * i / fs), 0.01 * w * w) << fc << " " << i;
    }
  }
}

TEST(ButterworthTest, ShortSignals) {
  const ButterworthLowPass filter(4, 20.0, 1000.0);
  EXPECT_TRUE(filter.FiltFilt({}).empty());
  EXPECT_NEAR(filter.FiltFilt({4.0})[0], 4.0, 1e-13);           // a constant
  const std::vector<double> two = filter.FiltFilt({1.0, 3.0});  // a ramp
  EXPECT_NEAR(two[0], 1.0, 1e-12);
  EXPECT_NEAR(two[1], 3.0, 1e-12);
}

TEST(ButterworthTest, AttenuatesWhiteNoiseAsPredicted) {
  // Unit white noise through FiltFilt has variance (1/π)∫₀^π |H|⁴ dω. The sample
  // variance over n samples has relative sd sqrt(2/n · (1/π)∫|H|⁸ / ((1/π)∫|H|⁴)²)
  // (Σ autocorrelation² = spectral integral of S², S = |H|⁴); tolerance 5 sd.
  const double fs = 1000.0;
  const ButterworthLowPass filter(4, 20.0, fs);
  const size_t n = 200000;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = noise(rng);
  const std::vector<double> y = filter.FiltFilt(x);
  double var = 0.0;
  for (double v : y) var += v * v;
  var /= n;

  const int grid = 100000;  // trapezoid on [0, fs/2]; |H| is smooth: error ≪ 1e-6
  double s4 = 0.0, s8 = 0.0;
  for (int i = 0; i <= grid; ++i) {
    const double w = (i == 0 || i == grid) ? 0.5 : 1.0;
    const double m2 = std::norm(filter.Response(0.5 * fs * i / grid));
    s4 += w * m2 * m2;
    s8 += w * m2 * m2 * m2 * m2;
  }
  s4 /= grid;
  s8 /= grid;
  const double rel_sd = std::sqrt(2.0 / n * s8 / (s4 * s4));
  EXPECT_LT(s4, 0.05);  // ≈ 2·fc/fs: the filter removes > 95 % of the noise power
  EXPECT_NEAR(var / s4, 1.0, 5.0 * rel_sd);
}

double Sin2Hz(double t) { return std::sin(2.0 * kPi * 2.0 * t); }
double Cubic(double t) { return t * t * t; }
double Ramp(double t) { return 5.0 - 3.0 * t; }

TEST(DerivativeTest, SinusoidDerivativesMatchAnalytic) {
  // x = sin(ωt), f = 2 Hz, fs = 1 kHz, order 4 fc = 20 Hz. Away from the edges the
  // result is exactly G·sin(ωh)/h·cos(ωt) and −G·(2 − 2cos ωh)/h²·sin(ωt), G = |H(f)|²
  // (filter gain, 1 − 1e-8) — compared at rounding level (filtered x carries ≈ 1e-14
  // absolute error: /2h → 1e-11, /h² → 1e-8). Against the true ω cos and −ω² sin the
  // tolerance is the filter loss plus the central-difference truncation:
  //   ω·(1 − G sinc(ωh)) ≈ ω (ωh)²/6 = 3.3e-4,   ω²·(1 − G(2 − 2cos ωh)/(ωh)²) ≈ 2e-3.
  const double fs = 1000.0, h = 1.0 / fs, w = 2.0 * kPi * 2.0;
  const LowPassOptions options;  // order 4, 20 Hz
  const size_t n = 3000;
  const std::vector<double> x = Sampled(n, fs, Sin2Hz);
  const std::vector<double> d = Derivative(x, fs, options);
  const std::vector<double> dd = SecondDerivative(x, fs, options);
  const double g = std::norm(ButterworthLowPass(4, 20.0, fs).Response(2.0));
  const double d_gain = g * std::sin(w * h) / h;
  const double dd_gain = g * (2.0 - 2.0 * std::cos(w * h)) / (h * h);
  const double d_tol = w * (1.0 - d_gain / w) + 1e-9;
  const double dd_tol = w * w * (1.0 - dd_gain / (w * w)) + 1e-6;
  EXPECT_GT(d_tol, 1e-4);  // the bound is not vacuous: truncation dominates
  for (size_t i = 500; i + 500 < n; ++i) {
    const double t = i / fs;
    ASSERT_NEAR(d[i], d_gain * std::cos(w * t), 1e-9) << i;
    ASSERT_NEAR(dd[i], -dd_gain * std::sin(w * t), 1e-6) << i;
    ASSERT_NEAR(d[i], w * std::cos(w * t), d_tol) << i;
    ASSERT_NEAR(dd[i], -w * w * std::sin(w * t), dd_tol) << i;
  }
}

TEST(DerivativeTest, RampDerivativesExactIncludingEdges) {
  // FiltFilt reproduces a ramp exactly and the one-sided ends are exact on lines.
  const double fs = 500.0;
  const std::vector<double> x = Sampled(400, fs, Ramp);
  const std::vector<double> d = Derivative(x, fs, LowPassOptions{});
  const std::vector<double> dd = SecondDerivative(x, fs, LowPassOptions{});
  for (size_t i = 0; i < x.size(); ++i) {
    ASSERT_NEAR(d[i], -3.0, 1e-8) << i;  // 1e-12 rounding / (2h = 4e-3)
    ASSERT_NEAR(dd[i], 0.0, 1e-5) << i;  // 1e-12 rounding / (h² = 4e-6)
  }
}

TEST(DerivativeTest, NoFilteringGivesPlainDifferences) {
  // x = t³ at h = 0.1: central x' = 3t² + h² (truncation h²x'''/6 = h²), the one-sided
  // ends x' − h²x'''/3 = x' − 2h²; x'' is exact for a cubic (all formulas are exact up to
  // degree 3). Hand-derived, no filter involved (order 0 or cutoff 0).
  const double fs = 10.0, h = 0.1;
  const std::vector<double> x = Sampled(6, fs, Cubic);
  for (const LowPassOptions& options :
       {LowPassOptions{0, 20.0}, LowPassOptions{4, 0.0}}) {
    ASSERT_FALSE(options.Enabled());
    ASSERT_TRUE(options.Check(fs).ok());
    EXPECT_EQ(LowPassZeroPhase(x, fs, options), x);
    const std::vector<double> d = Derivative(x, fs, options);
    const std::vector<double> dd = SecondDerivative(x, fs, options);
    for (size_t i = 0; i < x.size(); ++i) {
      const double t = i * h;
      const double expected =
          (i == 0 || i + 1 == x.size()) ? 3 * t * t - 2 * h * h : 3 * t * t + h * h;
      EXPECT_NEAR(d[i], expected, 1e-13) << i;
      EXPECT_NEAR(dd[i], 6.0 * t, 1e-12) << i;
    }
  }
  // Short inputs (documented): Derivative n = 2 → the one difference; n = 1 → 0.
  const LowPassOptions none{0, 0.0};
  EXPECT_EQ(Derivative({1.0, 4.0}, 2.0, none), (std::vector<double>{6.0, 6.0}));
  EXPECT_EQ(Derivative({1.0}, 2.0, none), (std::vector<double>{0.0}));
  EXPECT_EQ(SecondDerivative({1.0, 2.0, 5.0}, 1.0, none),
            (std::vector<double>{2.0, 2.0, 2.0}));
  EXPECT_EQ(SecondDerivative({1.0, 2.0}, 1.0, none), (std::vector<double>{0.0, 0.0}));
}

TEST(LowPassOptionsTest, Check) {
  EXPECT_TRUE((LowPassOptions{4, 20.0}).Check(1000.0).ok());
  EXPECT_TRUE((LowPassOptions{1, 499.0}).Check(1000.0).ok());
  EXPECT_TRUE((LowPassOptions{0, 0.0}).Check(1000.0).ok());
  EXPECT_FALSE((LowPassOptions{4, 500.0}).Check(1000.0).ok());  // at Nyquist
  EXPECT_FALSE((LowPassOptions{4, 700.0}).Check(1000.0).ok());
  EXPECT_FALSE((LowPassOptions{-1, 20.0}).Check(1000.0).ok());
  EXPECT_FALSE((LowPassOptions{4, -5.0}).Check(1000.0).ok());
  EXPECT_FALSE((LowPassOptions{4, 20.0}).Check(0.0).ok());
  EXPECT_FALSE((LowPassOptions{0, 0.0}).Check(-1.0).ok());
  const Status s = LowPassOptions{4, 600.0}.Check(1000.0);
  EXPECT_NE(s.message().find("Nyquist"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace shct
