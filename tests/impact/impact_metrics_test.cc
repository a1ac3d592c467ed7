// Dwell, peaks, BrIC, the whole ComputeImpactMetrics and its Monte Carlo σ, against
// hand-computed values.
#include "impact/impact_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/progress.h"

namespace shct {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMmS2PerG = 9806.65;

std::vector<double> Times(size_t n, double fs) {
  std::vector<double> t(n);
  for (size_t k = 0; k < n; ++k) t[k] = static_cast<double>(k) / fs;
  return t;
}

double Triangle(double t, double p, double t0, double d) {  // symmetric
  const double x = (t - t0) / d;
  return (x <= 0 || x >= 1) ? 0.0 : p * (1 - std::abs(2 * x - 1));
}

TEST(ImpactMetricsTest, DwellIsCumulativeWithInterpolatedCrossings) {
  // Two symmetric triangles of 250 g lasting 10 ms, corners on samples (1 kHz): each
  // is above h for T(1 − h/P): 4 ms above 150 g, 2 ms above 200 g; FMVSS 218 counts
  // them cumulatively: 8 ms and 4 ms.
  const std::vector<double> t = Times(101, 1000);
  std::vector<double> a(t.size());
  for (size_t k = 0; k < t.size(); ++k)
    a[k] = Triangle(t[k], 250, 0.010, 0.010) + Triangle(t[k], 250, 0.050, 0.010);
  EXPECT_NEAR(DurationAbove(t, a, 150), 0.008, 1e-12);
  EXPECT_NEAR(DurationAbove(t, a, 200), 0.004, 1e-12);
  EXPECT_EQ(DurationAbove(t, a, 250), 0.0);  // "in excess of": not at the peak itself
  // A 250 g, 10 ms half-sine at 20 kHz: τ(1 − 2 asin(h/P)/π) = 5.9033447 ms above
  // 150 g and 4.0966553 ms above 200 g (hand). Chords sit below the sine by ≤ (ωh)²/8
  // of P = 7.7e-3 g, moving each crossing by ≤ that / the slope there (≥ 0.6·P·ω):
  // < 1e-7 s.
  const std::vector<double> t2 = Times(401, 20000);
  std::vector<double> s(t2.size());
  for (size_t k = 0; k < t2.size(); ++k)
    s[k] = t2[k] < 0.010 ? 250 * std::sin(kPi * t2[k] / 0.010) : 0.0;
  EXPECT_NEAR(DurationAbove(t2, s, 150), 5.9033447e-3, 2e-7);
  EXPECT_NEAR(DurationAbove(t2, s, 200), 4.0966553e-3, 2e-7);
}

TEST(ImpactMetricsTest, SignedPeakKeepsTheSign) {
  const SignedPeak p = PeakOf({0, 1, 2, 3}, {1, -7, 6.5, 0});
  EXPECT_EQ(p.value, -7);
  EXPECT_EQ(p.t, 1);
}

// A constant-axis rotation: ω(t) = n Ω sin²(π t/D) on 0 < t < D, D = 60 ms, n a unit
// axis, Ω = 40 rad/s; ω̇ = n Ω (π/D) sin(2π t/D). By hand BrIC = Ω √Σ (nᵢ/ωᵢC)² with
// n = (2, −1, 2)/3 and ωC = (66.25, 56.45, 42.87): 0.7776480.
KinematicsSeries Rotation(double fs, double omega, const Eigen::Vector3d& n) {
  const double d = 0.060;
  KinematicsSeries s;
  const std::vector<double> t = Times(static_cast<size_t>(0.2 * fs) + 1, fs);
  for (double tk : t) {
    KinematicsSample k;
    k.t = tk;
    const double x = tk - 0.05;  // the pulse from 50 ms
    if (x > 0 && x < d) {
      k.w = n * omega * std::pow(std::sin(kPi * x / d), 2);
      k.wdot = n * omega * (kPi / d) * std::sin(2 * kPi * x / d);
    }
    k.a = Eigen::Vector3d(0, 0, kMmS2PerG);  // still, upright: 1 g
    s.push_back(k);
  }
  return s;
}

TEST(ImpactMetricsTest, BricOfAConstantAxisRotation) {
  const Eigen::Vector3d n = Eigen::Vector3d(2, -1, 2) / 3.0;
  const KinematicsSeries s = Rotation(20000, 40, n);
  Warnings warnings;
  StatusOr<ImpactMetrics> m = ComputeImpactMetrics(s, ImpactOptions(), &warnings);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_TRUE(warnings.empty());
  // CFC 60 (4-pole zero phase, −6 dB at 124.65 Hz) on a 60 ms sin² pulse (content
  // below ~35 Hz): the peak drops by (35/124.65)⁴/2 ≈ 3e-3 at the very most; 0.3 %.
  EXPECT_NEAR(m->bric, 0.7776480, 0.003 * 0.7776480);
  EXPECT_NEAR(m->w_rad_s[0].value, 40 * 2.0 / 3, 0.003 * 40);
  EXPECT_NEAR(m->w_rad_s[1].value, -40 * 1.0 / 3, 0.003 * 40);  // the sign kept
  EXPECT_NEAR(m->w_rad_s[1].t, 0.080, 1e-4);                    // mid-pulse
  EXPECT_NEAR(m->peak_w_rad_s, 40, 0.003 * 40);
  // Peak |ω̇| = Ω π/D = 2094.4 rad/s² at D/4 and 3D/4 (CFC 180 leaves it within 0.1 %).
  EXPECT_NEAR(m->peak_wdot_rad_s2, 40 * kPi / 0.060, 1e-3 * 2094.4);
  // Still: 1 g, no dwell, HIC15 = 15 ms × 1 g^2.5.
  EXPECT_NEAR(m->peak_a_g, 1.0, 1e-9);
  EXPECT_NEAR(m->peak_a_m_s2, 9.80665, 1e-8);
  EXPECT_NEAR(m->a_g[2].value, 1.0, 1e-9);
  EXPECT_NEAR(m->hic15.value, 0.015, 1e-9);
  EXPECT_EQ(m->dwell_150g_s, 0.0);
  // By the function alone, unfiltered peaks.
  EXPECT_NEAR(ComputeBric(40 * n.cwiseAbs(), Eigen::Vector3d(66.25, 56.45, 42.87)),
              0.7776480, 1e-7);
  // Selectable critical values: all 1 rad/s → BrIC = |peak ω| per axis's norm = 40.
  ImpactOptions unit;
  unit.bric_critical_rad_s = Eigen::Vector3d(1, 1, 1);
  unit.w_cfc = 0;  // unfiltered: exactly Ω |n|
  StatusOr<ImpactMetrics> mu = ComputeImpactMetrics(s, unit, nullptr);
  ASSERT_TRUE(mu.ok());
  EXPECT_NEAR(mu->bric, 40, 1e-9);
}

KinematicsSeries HalfSineImpact(double fs, double peak_g) {
  KinematicsSeries s;
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 2, -2) / 3.0;
  for (double tk : Times(static_cast<size_t>(0.05 * fs) + 1, fs)) {
    KinematicsSample k;
    k.t = 1.0 + tk;  // a record's own time base
    const double x = tk - 0.01;
    if (x > 0 && x < 0.010) k.a = dir * peak_g * kMmS2PerG * std::sin(kPi * x / 0.010);
    s.push_back(k);
  }
  return s;
}

TEST(ImpactMetricsTest, HalfSineThroughTheWholeChainInMmS2) {
  // 120 g half-sine over 10 ms in a direction of {H}, a in mm/s² (SPEC §5.5), 20 kHz,
  // CFC 1000: HIC15 = 654.079 (hic_test.cc); CFC 1000 (−6 dB at 2077.5 Hz) changes a
  // 10 ms pulse (content ≲ 300 Hz) by < 0.1 %, HIC (∝ a^2.5) by < 0.25 %.
  StatusOr<ImpactMetrics> m =
      ComputeImpactMetrics(HalfSineImpact(20000, 120), ImpactOptions(), nullptr);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_NEAR(m->hic15.value, 654.079, 0.0025 * 654.079);
  EXPECT_NEAR(m->hic15.t1, 1.0 + 0.010 + 1.64885e-3, 2e-5);
  EXPECT_NEAR(m->peak_a_g, 120, 0.12);
  EXPECT_NEAR(m->peak_a_t, 1.015, 1e-4);
  EXPECT_NEAR(m->peak_a_m_s2, 120 * 9.80665, 0.12 * 9.80665);
  EXPECT_NEAR(m->a_g[2].value, -80, 0.08);
  EXPECT_GE(m->hic36.value, m->hic15.value);
  EXPECT_EQ(m->dwell_150g_s, 0.0);
  // The names and the flattening agree; times in ms.
  const std::vector<double> flat = FlattenImpactMetrics(*m);
  ASSERT_EQ(flat.size(), ImpactMetricNames().size());
  EXPECT_EQ(ImpactMetricNames()[0], "hic15");
  EXPECT_EQ(flat[0], m->hic15.value);
  EXPECT_EQ(ImpactMetricNames()[1], "hic15_t1_ms");
  EXPECT_NEAR(flat[1], m->hic15.t1 * 1e3, 1e-9);
  EXPECT_EQ(ImpactMetricNames().back(), "bric");
}

TEST(ImpactMetricsTest, SampleRateRules) {
  // 5 kHz: CFC 1000 runs (k·CFC < fs/2) but J211-1 asks for 10 kHz: a warning.
  Warnings warnings;
  StatusOr<ImpactMetrics> m =
      ComputeImpactMetrics(HalfSineImpact(5000, 120), ImpactOptions(), &warnings);
  ASSERT_TRUE(m.ok());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].message.find("linear acceleration: CFC 1000"), std::string::npos);
  // 4 kHz: CFC 1000 cannot be run.
  m = ComputeImpactMetrics(HalfSineImpact(4000, 120), ImpactOptions(), &warnings);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("needs a sample rate above 4155.0 Hz"),
            std::string::npos);
  // Non-uniform sampling.
  KinematicsSeries s = HalfSineImpact(20000, 120);
  s.erase(s.begin() + 100);
  m = ComputeImpactMetrics(s, ImpactOptions(), nullptr);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("intervals off the uniform grid"),
            std::string::npos);
  // Host-stamped jitter within a quarter interval is read on the grid.
  s = HalfSineImpact(20000, 120);
  for (size_t k = 1; k + 1 < s.size(); ++k) s[k].t += (k % 2 ? 0.2 : -0.2) / 20000;
  m = ComputeImpactMetrics(s, ImpactOptions(), nullptr);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_NEAR(m->hic15.value, 654.079, 0.0025 * 654.079);
  ImpactOptions bad;
  bad.w_cfc = -60;
  EXPECT_FALSE(ComputeImpactMetrics(HalfSineImpact(20000, 120), bad, nullptr).ok());
}

TEST(ImpactMetricsTest, MonteCarloSigmaOfALinearMetric) {
  // Filters off, a spike of 100 g on a_x at one frame, σ = 1 g on a_x per frame: the
  // peak a_x stays at the spike (the other 400 frames' max is ~3σ), so its σ is the
  // frame's: 1 g. With 200 draws the estimate has a 5 % standard error: 20 % = 4 SE.
  KinematicsSeries nominal, sigma;
  for (size_t k = 0; k < 401; ++k) {
    KinematicsSample s, e;
    s.t = e.t = k / 20000.0;
    if (k == 200) s.a.x() = 100 * kMmS2PerG;
    e.a.x() = kMmS2PerG;
    nominal.push_back(s);
    sigma.push_back(e);
  }
  ImpactOptions off;
  off.a_cfc = off.w_cfc = off.wdot_cfc = 0;
  const KinematicsDraw draw = MakeIndependentFrameDraw(nominal, sigma);
  StatusOr<std::vector<double>> s1 =
      MonteCarloImpactSigma(draw, off, MonteCarloOptions());
  ASSERT_TRUE(s1.ok()) << s1.status().message();
  const auto& names = ImpactMetricNames();
  const size_t ax = std::find(names.begin(), names.end(), "peak_a_x_g") - names.begin();
  const size_t ax_t =
      std::find(names.begin(), names.end(), "peak_a_x_t_ms") - names.begin();
  const size_t w = std::find(names.begin(), names.end(), "peak_w_rad_s") - names.begin();
  EXPECT_NEAR((*s1)[ax], 1.0, 0.2);
  EXPECT_EQ((*s1)[ax_t], 0.0);  // always the spike's frame
  EXPECT_EQ((*s1)[w], 0.0);     // no σ on ω
  // The fixed seed: the same σ again.
  StatusOr<std::vector<double>> s2 =
      MonteCarloImpactSigma(draw, off, MonteCarloOptions());
  ASSERT_TRUE(s2.ok());
  EXPECT_EQ(*s1, *s2);
  // options.proceed is asked before every draw; false stops with kCancelledMessage.
  MonteCarloOptions stop_after_3;
  int asked = 0;
  stop_after_3.proceed = [&] { return ++asked <= 3; };
  StatusOr<std::vector<double>> stopped = MonteCarloImpactSigma(draw, off, stop_after_3);
  ASSERT_FALSE(stopped.ok());
  EXPECT_EQ(stopped.status().message(), kCancelledMessage);
  EXPECT_EQ(asked, 4);
  // Per-frame σ of the curves: at the spike |a| ≈ 100 g + N(0, 1): σ 1 g; elsewhere
  // |a| = |N(0, 1)| g, whose std is √(1 − 2/π) = 0.6028.
  ImpactCurves curves;
  ASSERT_TRUE(MonteCarloImpactSigma(draw, off, MonteCarloOptions(), &curves).ok());
  ASSERT_EQ(curves.a_g.size(), 401u);
  EXPECT_NEAR(curves.a_g[200], 1.0, 0.2);
  EXPECT_NEAR(curves.a_g[100], 0.6028, 0.2 * 0.6028);
  EXPECT_NEAR(curves.t_ms[100], 5.0, 1e-12);
  EXPECT_EQ(curves.w_rad_s[0][100], 0.0);
  MonteCarloOptions one;
  one.draws = 1;
  EXPECT_FALSE(MonteCarloImpactSigma(draw, off, one).ok());
}

// MakeCommonAndFrameDraw against its definition by hand: the common part of a frame
// is C(f) z with the SAME z in every frame, so with frame σ 0 and a common σ that scales
// with the frame (s(f) times a fixed 3×3 shape), every frame's error divided by s(f) is
// one vector per draw; its covariance over 4000 draws is the shape (σ 2, 1, 0.5 mm/s²,
// correlations 0.6, −0.3, 0.2): sample variances within ±2.2 % (1σ) and correlations
// within ±0.016 (1σ), so 10 % and 0.07 are > 4σ. With the frame part only, two frames'
// errors are uncorrelated (0 ± 0.016) and each has its σ.
TEST(ImpactMetricsTest, CommonAndFrameDrawHoldsOneCommonErrorPerDraw) {
  const size_t n = 50;
  KinematicsSeries nominal(n), common(n), corr(n), frame(n), zero(n);
  const Eigen::Vector3d sd(2.0, 1.0, 0.5), rho(0.6, -0.3, 0.2);  // xy, xz, yz
  for (size_t f = 0; f < n; ++f) {
    nominal[f].t = common[f].t = corr[f].t = frame[f].t = zero[f].t = f * 1e-4;
    const double scale = 1.0 + 0.1 * static_cast<double>(f);
    common[f].a = scale * sd;
    corr[f].a = rho;
    frame[f].w = Eigen::Vector3d(0.1, 0.2, 0.3);
  }
  const KinematicsDraw draw = MakeCommonAndFrameDraw(nominal, common, corr, zero);
  std::mt19937_64 rng(5);
  Eigen::Matrix3d m2 = Eigen::Matrix3d::Zero();
  const int kDraws = 4000;
  for (int d = 0; d < kDraws; ++d) {
    const KinematicsSeries x = draw(rng);
    const Eigen::Vector3d e0 = x[0].a;  // scale 1
    for (size_t f = 1; f < n; ++f)
      ASSERT_LT((x[f].a / (1.0 + 0.1 * static_cast<double>(f)) - e0).norm(), 1e-12);
    EXPECT_EQ(x[7].w, Eigen::Vector3d::Zero());
    m2 += e0 * e0.transpose();
  }
  m2 /= kDraws;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::sqrt(m2(i, i)) / sd[i], 1.0, 0.1) << i;
  const auto r = [&](int i, int j) { return m2(i, j) / std::sqrt(m2(i, i) * m2(j, j)); };
  EXPECT_NEAR(r(0, 1), rho[0], 0.07);
  EXPECT_NEAR(r(0, 2), rho[1], 0.07);
  EXPECT_NEAR(r(1, 2), rho[2], 0.07);

  const KinematicsDraw noise = MakeCommonAndFrameDraw(nominal, zero, zero, frame);
  double s3 = 0.0, s4 = 0.0, cross = 0.0;
  for (int d = 0; d < kDraws; ++d) {
    const KinematicsSeries x = noise(rng);
    EXPECT_EQ(x[3].a, Eigen::Vector3d::Zero());
    s3 += x[3].w.z() * x[3].w.z();
    s4 += x[4].w.z() * x[4].w.z();
    cross += x[3].w.z() * x[4].w.z();
  }
  EXPECT_NEAR(std::sqrt(s3 / kDraws), 0.3, 0.03);
  EXPECT_NEAR(cross / std::sqrt(s3 * s4), 0.0, 0.07);
}

}  // namespace
}  // namespace shct
