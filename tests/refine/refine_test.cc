#include "refine/refine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

#include "core/uncertainty_budget.h"
#include "estimators/channel_fit.h"
#include "models/filters.h"
#include "models/geometry.h"
#include "records/session_yaml.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "sim/campaign.h"
#include "so/so_calibration.h"
#include "tests/support/consistency.h"
#include "tests/support/rig_campaign.h"
#include "verify/summary.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

// Short trials: every test here stays within a few seconds in Release.
constexpr double kScale = 0.25;

struct Linear {
  ErrorSummary so, mp, dp, gyro;
};

Linear RunLinear(const SessionManifest& session, const Calibration& truth) {
  Linear l;
  StatusOr<SoResult> so = CalibrateSo(session, SoOptions(), nullptr);
  EXPECT_TRUE(so.ok()) << so.status().message();
  if (!so.ok()) return l;
  l.so = CompareAccelerometers(so->calibration, truth);
  StatusOr<MpResult> mp = CalibrateMp(session, so->calibration, MpOptions(), nullptr);
  EXPECT_TRUE(mp.ok()) << mp.status().message();
  if (mp.ok()) l.mp = CompareAccelerometers(mp->calibration, truth);
  StatusOr<DpResult> dp = CalibrateDp(session, DpOptions(), nullptr);
  EXPECT_TRUE(dp.ok()) << dp.status().message();
  if (dp.ok()) l.dp = CompareAccelerometers(dp->calibration, truth);
  StatusOr<GyroResult> g = CalibrateGyro(session, GyroOptions(), nullptr);
  EXPECT_TRUE(g.ok()) << g.status().message();
  if (g.ok()) l.gyro = CompareGyroscopes(g->calibration, truth);
  return l;
}

void Print(const char* label, const ErrorSummary& e, bool positions) {
  std::printf("%s\n", FormatErrorSummary(label, e, positions).c_str());
}

TEST(Refine, ModelsFitNoiseFreeDataAtTheTruth) {
  sim::CampaignOptions options = ShortCampaign(kScale, 31);
  options.noise = sim::NoiseOptions::NoiseFree();
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_noise_free");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<RefineData> data = CollectRefineData({s->session}, RefineOptions(), nullptr);
  ASSERT_TRUE(data.ok()) << data.status().message();
  std::map<std::string, double> max_acc, max_gyro;  // per trial kind, V
  for (const RefineTrial& t : data->trials) {
    // Each kept frame carries its trial time: increasing, and the filter edges
    // (edge_trim_s) dropped on the encoder-differentiated trials.
    ASSERT_EQ(t.t_s.size(), t.frames.size()) << t.file;
    for (size_t f = 1; f < t.t_s.size(); ++f) ASSERT_GT(t.t_s[f], t.t_s[f - 1]) << t.file;
    if (t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic) {
      EXPECT_GE(t.t_s.front(), RefineOptions().edge_trim_s - 1e-3) << t.file;
    }
    // A bin's t is the mean of its frames' (the first rest bin: frames 0 … m−1).
    if (t.kind == TrialKind::kRest) {
      EXPECT_NEAR(t.t_s.front(), 0.5 * (t.bin_frames - 1) / t.sample_rate_hz, 1e-9)
          << t.file;
    }
    for (size_t i = 0; i < data->accelerometers.size(); ++i) {
      const AccelerometerCalibration* a =
          s->truth.FindAccelerometer(data->accelerometers[i]);
      for (size_t f = 0; f < t.frames.size(); ++f) {
        const double e = AccelerometerModel(a->sensitivity, a->axis, a->offset,
                                            a->position_mm, t.frames[f]) -
                         t.acc_v[i][f];
        double& m = max_acc[TrialKindName(t.kind)];
        m = std::max(m, std::abs(e));
      }
    }
    for (size_t j = 0; j < data->gyroscopes.size() && !t.omega_rad_s.empty(); ++j) {
      const GyroscopeCalibration* g = s->truth.FindGyroscope(data->gyroscopes[j]);
      for (size_t f = 0; f < t.omega_rad_s.size(); ++f) {
        const double e =
            GyroscopeModel(g->sensitivity, g->axis, g->offset, t.omega_rad_s[f]) -
            t.gyro_v[j][f];
        double& m = max_gyro[TrialKindName(t.kind)];
        m = std::max(m, std::abs(e));
      }
    }
  }
  // What is left is the kinematic input's own error, not the model's: the rig's θ̇, θ̈
  // come from the 10 Hz Butterworth differentiation (filters.h: ≲ 1e-4 relative
  // amplitude error at 1–3 Hz on accelerations of ~1e4 mm/s² times S ≈ 2e-6 V/(mm/s²)
  // gives ≲ 1e-4 V, measured ≤ 8.5e-5 V on MP, the fastest); the SO pose is exact
  // without marker noise, its R̈ filtered at 2 Hz on a < 1 Hz tumble (measured 4e-6 V);
  // rest is exact (0). All ≪ the 4e-4 V noise of a real channel. A sign or frame error
  // in any model would leave residuals of ~S·g₀ ≈ 2e-2 V.
  const std::map<std::string, double> acc_bound = {{"rest", 1e-9},
                                                   {"dp_static", 1e-4},
                                                   {"dp_dynamic", 1e-4},
                                                   {"mp", 1.5e-4},
                                                   {"so_motion", 2e-5}};
  for (const auto& [kind, m] : max_acc) {
    std::printf("acc  %-12s max |e| %.3g V\n", kind.c_str(), m);
    ASSERT_TRUE(acc_bound.count(kind)) << kind;
    EXPECT_LT(m, acc_bound.at(kind)) << kind;
  }
  EXPECT_EQ(max_acc.size(), 5u);
  // Gyro: |ω| up to ~3 rad/s, S = 0.076 V/(rad/s), the same filter error ≲ 3e-4
  // relative on θ̇ gives ≲ 7e-5 V.
  for (const auto& [kind, m] : max_gyro) {
    std::printf("gyro %-12s max |e| %.3g V\n", kind.c_str(), m);
    EXPECT_LT(m, kind == "rest" ? 1e-9 : 1e-4) << kind;
  }
  EXPECT_EQ(max_gyro.size(), 4u);  // no gyro rows on so_motion
}

TEST(RefineBinning, AutomaticBinKeepsTwentySamplesPerFilterCutoff) {
  const LowPassOptions rig{4, 10.0}, so{4, 2.0}, none{0, 0.0};
  EXPECT_EQ(AutoBinFrames(1000.0, rig), 5);                     // 200 Hz = 20 × 10 Hz
  EXPECT_EQ(AutoBinFrames(200.0, so), 5);                       // 40 Hz = 20 × 2 Hz
  EXPECT_EQ(AutoBinFrames(1000.0, LowPassOptions{4, 7.0}), 7);  // floor(1000 / 140)
  EXPECT_EQ(AutoBinFrames(100.0, rig), 1);                      // never below one frame
  EXPECT_EQ(AutoBinFrames(1000.0, none), 1);  // unfiltered: content up to Nyquist
}

TEST(RefineBinning, BinsNeverStraddleAGapAndDropEachRunsRemainder) {
  // Runs 0–6 (7 frames), 10–12 (3), 20–27 (8): bins of 3 → [0,3) [3,6) | [7,10) |
  // [10,13) [13,16) in entry indices (the remainders 6, and 26–27 dropped).
  const std::vector<size_t> source = {0,  1,  2,  3,  4,  5,  6,  10, 11,
                                      12, 20, 21, 22, 23, 24, 25, 26, 27};
  const std::vector<std::pair<size_t, size_t>> expected = {
      {0, 3}, {3, 6}, {7, 10}, {10, 13}, {13, 16}};
  EXPECT_EQ(BinRanges(source, 3), expected);
  EXPECT_EQ(BinRanges(source, 1).size(), source.size());
  EXPECT_TRUE(BinRanges(source, 9).empty());
}

TEST(RefineBinning, BinnedInputReproducesTheBinMeanOfTheModel) {
  // An analytic trial: (a₀ − g) a ramp plus a sinusoid, W constant plus a ramp, ω a
  // sinusoid; voltages the models' exact values. Both models are linear in the
  // per-frame input, so at the bin-mean input they equal the bin mean of the
  // voltages (to rounding: |V| ≲ 2.5 V, 1e-12 V).
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 0.93).normalized();
  const Eigen::Vector3d r(40.0, -25.0, 110.0);
  const double S = 2.04e-6, O = 2.5, Sg = 0.076, Og = 2.4;
  RefineTrial t;
  t.acc_v.assign(1, {});
  t.gyro_v.assign(1, {});
  Eigen::Matrix3d W0;
  W0 << -4.0, 1.5, 0.2, -1.5, -3.0, 0.7, 0.1, -0.7, -2.0;
  for (size_t f = 0; f < 1000; ++f) {
    if (f == 400 || f == 401) continue;  // a gap: bins must not straddle it
    const double tt = f * 1e-3;
    AccelerometerFrame fr;
    fr.a0_minus_g = Eigen::Vector3d(100.0 * tt, -9810.0 + 50.0 * std::sin(7.0 * tt),
                                    30.0 * std::cos(3.0 * tt));
    fr.W = W0 + tt * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d w(std::sin(5.0 * tt), 0.5 * tt, -std::cos(2.0 * tt));
    t.frames.push_back(fr);
    t.omega_rad_s.push_back(w);
    t.acc_v[0].push_back(AccelerometerModel(S, n, O, r, fr));
    t.gyro_v[0].push_back(GyroscopeModel(Sg, n, Og, w));
    t.source_frame.push_back(f);
  }
  const RefineTrial b = BinRefineTrial(t, 7);
  // 400 frames before the gap: 57 bins (1 dropped), 598 after: 85 bins (3 dropped).
  ASSERT_EQ(b.frames.size(), 57u + 85u);
  EXPECT_EQ(b.bin_frames, 7);
  ASSERT_EQ(b.acc_v[0].size(), b.frames.size());
  ASSERT_EQ(b.gyro_v[0].size(), b.frames.size());
  ASSERT_EQ(b.omega_rad_s.size(), b.frames.size());
  EXPECT_EQ(b.source_frame[57], 402u);
  for (size_t k = 0; k < b.frames.size(); ++k) {
    EXPECT_NEAR(AccelerometerModel(S, n, O, r, b.frames[k]), b.acc_v[0][k], 1e-12);
    EXPECT_NEAR(GyroscopeModel(Sg, n, Og, b.omega_rad_s[k]), b.gyro_v[0][k], 1e-12);
  }
}

TEST(RefineBinning, GyroVoltagesGetTheEncoderRatesTransferFunction) {
  // θ = A sin(2π f t) at 1 kHz: the encoder rate Derivative(θ) (10 Hz, order 4) and
  // MatchEncoderRateTransfer of the true rate agree to the Simpson error
  // (2π f h)⁴/180 ≈ 5e-10 relative at 2.7 Hz, 2 s away from the filter edges (their
  // transients differ: θ vs its rate); the raw true
  // rate differs by the attenuation |H|²·sin(ωh)/(ωh) − 1 ≈ −7.6e-5 (filters.h).
  const double rate = 1000.0, f = 2.7, A = 0.5, w = 2.0 * M_PI * f;
  const LowPassOptions lp{4, 10.0};
  std::vector<double> theta(8000), theta_dot(8000);
  for (size_t k = 0; k < theta.size(); ++k) {
    theta[k] = A * std::sin(w * k / rate);
    theta_dot[k] = A * w * std::cos(w * k / rate);
  }
  const std::vector<double> encoder_rate = Derivative(theta, rate, lp);
  const std::vector<double> matched = MatchEncoderRateTransfer(theta_dot, rate, lp);
  double worst_matched = 0.0, worst_raw = 0.0;
  for (size_t k = 2000; k + 2000 < theta.size(); ++k) {
    worst_matched = std::max(worst_matched, std::abs(matched[k] - encoder_rate[k]));
    worst_raw = std::max(worst_raw, std::abs(theta_dot[k] - encoder_rate[k]));
  }
  const double amplitude = A * w;
  EXPECT_LT(worst_matched / amplitude, 1e-8);
  EXPECT_GT(worst_raw / amplitude, 6e-5);
  EXPECT_LT(worst_raw / amplitude, 9e-5);
}

// The gyro sensitivity bias of errors-in-variables (refine/refine.h "Gyro voltages of
// rig trials"), measured against the simulator's truth on noise-free sensors and
// encoders: with the raw gyro voltages the encoder rate is attenuated relative to the
// true ω by the central difference (sin ωh/ωh: 4.8e-5 at 2.7 Hz) and the 10 Hz
// zero-phase low-pass (1 − (f/f_c)⁸: 2.8e-5 at 2.7 Hz), so S comes out too large by
// ~1e-5 relative (the attenuation averaged over the motion's spectrum, as the axis
// sees it; measured +1.0e-5 … +2.6e-5, vs a σ of ≈ 3e-5 at this trial length); with
// the transfer function matched what is left is ≤ 1.2e-6 (measured: the filter edges
// and the hold boundaries).
TEST(Refine, MatchedGyroTransferRemovesTheSensitivityBias) {
  sim::CampaignOptions options = ShortCampaign(kScale, 37);
  options.noise = sim::NoiseOptions::NoiseFree();
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_gyro_transfer");
  ASSERT_TRUE(s.ok()) << s.status().message();
  double worst[2] = {0.0, 0.0}, mean[2] = {0.0, 0.0};
  for (int matched = 0; matched < 2; ++matched) {
    RefineOptions ro;
    ro.flat_gyro_rate =
        false;  // the route before issue 18 (tests/refine/gyro_rate_test.cc)
    ro.match_gyro_transfer = matched == 1;
    ro.compute_covariance = false;
    StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, ro, nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    for (const GyroscopeCalibration& g : r->calibration.gyroscopes) {
      const GyroscopeCalibration* t = s->truth.FindGyroscope(g.channel);
      const double rel = (g.sensitivity - t->sensitivity) / t->sensitivity;
      std::printf("%s %s: S relative error %+.3g\n", matched ? "matched  " : "unmatched",
                  g.channel.c_str(), rel);
      worst[matched] = std::max(worst[matched], std::abs(rel));
      mean[matched] += rel / r->calibration.gyroscopes.size();
    }
  }
  EXPECT_GT(mean[0], 5e-6);   // the bias: positive, ~1e-5
  EXPECT_LT(worst[1], 3e-6);  // matched: ≤ 1.2e-6 measured, ≪ σ ≈ 3e-5
  EXPECT_LT(worst[1], 0.2 * worst[0]);
}

// Binning (refine/refine.h "Binning") loses only the within-bin variation of the
// regressors, ≲ (2π f T)²/6 ≈ 1.5e-4 of the information of 3 Hz motion in bins of
// T = 5 ms: binned and unbinned solutions of the same data differ by ≪ their σ. The
// reported σ differ by the sampling error of the two σ estimates of the 1 s rest trial
// (1000 samples vs 200 bin means: ≈ 5 % rms on the ratio), bound at 15 %.
TEST(Refine, BinnedAndUnbinnedSolutionsAgreeWithinAFractionOfSigma) {
  StatusOr<SimulatedSession> s =
      SimulateSession(ShortCampaign(kScale, 38), "refine_bins");
  ASSERT_TRUE(s.ok()) << s.status().message();
  RefineOptions unbinned;
  unbinned.bin_frames = 1;
  StatusOr<RefineResult> a = Refine({s->session}, std::nullopt, unbinned, nullptr);
  ASSERT_TRUE(a.ok()) << a.status().message();
  StatusOr<RefineResult> b = Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_LT(b->residual_count * 4, a->residual_count);  // 5× fewer residuals
  double worst = 0.0, worst_std = 0.0;
  auto compare = [&](double x, double y, double sx, double sy) {
    worst = std::max(worst, std::abs(x - y) / sy);
    worst_std = std::max(worst_std, std::abs(sx / sy - 1.0));
  };
  const Calibration &ca = a->calibration, &cb = b->calibration;
  for (size_t i = 0; i < ca.accelerometers.size(); ++i) {
    const AccelerometerCalibration &x = ca.accelerometers[i], &y = cb.accelerometers[i];
    ASSERT_TRUE(x.std && y.std && x.std->position_mm && y.std->position_mm);
    compare(x.sensitivity, y.sensitivity, x.std->sensitivity, y.std->sensitivity);
    compare(x.offset, y.offset, x.std->offset, y.std->offset);
    for (int k = 0; k < 3; ++k)
      compare(x.position_mm[k], y.position_mm[k], (*x.std->position_mm)[k],
              (*y.std->position_mm)[k]);
    worst = std::max(worst, AngleBetweenDeg(x.axis, y.axis) / y.std->axis_deg);
  }
  for (size_t j = 0; j < ca.gyroscopes.size(); ++j) {
    const GyroscopeCalibration &x = ca.gyroscopes[j], &y = cb.gyroscopes[j];
    ASSERT_TRUE(x.std && y.std);
    compare(x.sensitivity, y.sensitivity, x.std->sensitivity, y.std->sensitivity);
    compare(x.offset, y.offset, x.std->offset, y.std->offset);
    worst = std::max(worst, AngleBetweenDeg(x.axis, y.axis) / y.std->axis_deg);
  }
  std::printf("binned vs unbinned: worst |difference|/σ %.3f, worst σ ratio − 1 %.3f\n",
              worst, worst_std);
  EXPECT_LT(worst, 0.25);
  EXPECT_LT(worst_std, 0.15);
}

// The refinement and the linear methods on one clean campaign.
struct CleanRun {
  Calibration truth;
  Linear linear;
  RefineResult refined;
};
const CleanRun& Clean() {
  static const CleanRun* run = [] {
    auto* r = new CleanRun;
    StatusOr<SimulatedSession> s =
        SimulateSession(ShortCampaign(kScale, 32), "refine_clean");
    EXPECT_TRUE(s.ok()) << s.status().message();
    r->truth = s->truth;
    r->linear = RunLinear(s->session, s->truth);
    StatusOr<RefineResult> ref =
        Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
    EXPECT_TRUE(ref.ok()) << ref.status().message();
    if (ref.ok()) r->refined = *ref;
    return r;
  }();
  return *run;
}

TEST(Refine, CleanCampaignIsAtLeastAsAccurateAsTheLinearMethods) {
  const CleanRun& c = Clean();
  const Calibration& truth = c.truth;
  std::printf("%s", FormatRefineReport(c.refined).c_str());
  const Linear& l = c.linear;
  const ErrorSummary r = CompareAccelerometers(c.refined.calibration, truth);
  const ErrorSummary rg = CompareGyroscopes(c.refined.calibration, truth);
  Print("SO     ", l.so, true);
  Print("MP     ", l.mp, true);
  Print("DP     ", l.dp, true);
  Print("refined", r, true);
  Print("gyro   ", l.gyro, false);
  Print("refined", rg, false);
  ASSERT_EQ(r.channels, 20);
  auto best = [&](double ErrorSummary::*f) {
    return std::min({l.so.*f, l.mp.*f, l.dp.*f});
  };
  // Per class at least as good as the best linear method, and better for positions
  // and sensitivities: the refinement uses every trial the linear methods split among
  // themselves (DP static + dynamic, MP, SO motion, rest), so its variance is below
  // that of each (DP's S uses ~4 % of the frames; its r ignores the error of S n).
  EXPECT_LT(r.sensitivity_pct_rms, best(&ErrorSummary::sensitivity_pct_rms));
  EXPECT_LT(r.position_mm_rms, best(&ErrorSummary::position_mm_rms));
  EXPECT_LE(r.axis_deg_rms, best(&ErrorSummary::axis_deg_rms));
  EXPECT_LE(r.offset_mv_rms, best(&ErrorSummary::offset_mv_rms));
  EXPECT_LE(rg.sensitivity_pct_rms, l.gyro.sensitivity_pct_rms);
  EXPECT_LE(rg.axis_deg_rms, l.gyro.axis_deg_rms);
  EXPECT_LE(rg.offset_mv_rms, l.gyro.offset_mv_rms);
  // The whitened residuals are white noise of unit variance where the model holds.
  // Exception: the gyro rows of rig trials, low-passed at f_c = 10 Hz to match the
  // encoder rate (refine/refine.h "Gyro voltages of rig trials"), whose rms is in units
  // of their filtered noise but has only ≈ 2 f_c independent samples per second: ≈ 50
  // per trial here (≈ 2.4 s), so its spread is ≈ 1/√(2·50) = 0.1 per trial and
  // channel (bounds: 4 of those), and ≈ 0.03 pooled over the 12 (same bounds as the
  // other rows).
  double filtered_ss = 0.0;
  int filtered_rows = 0;
  for (const ResidualStats& st : c.refined.residuals) {
    const bool filtered = st.channel.rfind("gyro", 0) == 0 && st.file != "rest.csv";
    if (filtered) {
      EXPECT_GT(st.rms_sigma, 0.6) << st.file << " " << st.channel;
      EXPECT_LT(st.rms_sigma, 1.4) << st.file << " " << st.channel;
      filtered_ss += st.rms_sigma * st.rms_sigma;
      ++filtered_rows;
      continue;
    }
    EXPECT_GT(st.rms_sigma, 0.9) << st.file << " " << st.channel;
    EXPECT_LT(st.rms_sigma, 1.15) << st.file << " " << st.channel;
  }
  ASSERT_EQ(filtered_rows, 12);  // 3 gyros × (mp_x, mp_y, dp_static, dp_dynamic)
  EXPECT_GT(std::sqrt(filtered_ss / filtered_rows), 0.9);
  EXPECT_LT(std::sqrt(filtered_ss / filtered_rows), 1.15);
  // Output shape: std everywhere, covariance with its ordering, provenance.
  EXPECT_TRUE(c.refined.covariance_computed);
  EXPECT_TRUE(c.refined.unobservable.empty());
  for (const AccelerometerCalibration& a : c.refined.calibration.accelerometers) {
    ASSERT_TRUE(a.std.has_value()) << a.channel;
    ASSERT_TRUE(a.std->position_mm.has_value());
    EXPECT_GT(a.std->sensitivity, 0.0);
    EXPECT_GT(a.std->axis_deg, 0.0);
  }
  for (const GyroscopeCalibration& g : c.refined.calibration.gyroscopes)
    ASSERT_TRUE(g.std.has_value()) << g.channel;
  const auto& cov = c.refined.calibration.covariance;
  ASSERT_TRUE(cov.contains("channels"));
  EXPECT_EQ(cov["channels"]["acc_1"]["parameters"].size(), 8u);
  EXPECT_EQ(cov["channels"]["acc_1"]["matrix"].size(), 8u);
  EXPECT_EQ(cov["channels"]["gyro_1"]["matrix"].size(), 5u);
  const auto& p = c.refined.calibration.provenance;
  EXPECT_TRUE(p.contains("noise_sigma_v"));
  EXPECT_TRUE(p.contains("residuals_per_trial"));
  EXPECT_EQ(p["loss"]["type"], "huber");
}

TEST(Refine, ReportedStdMatchesTheErrorSpread) {
  // Three campaigns × 20 accelerometers, the σ from both sides (issue 18): Σ (error/σ)²
  // of S, axis, offset and position in the two-sided 99.9 % χ² band of
  // tests/support/consistency.h, and out of it with every σ ×3 or ÷3. The samples are
  // pooled over the three seeds; within a seed the channels share the refined rig
  // parameters, whose error is small next to each channel's own (the rig's σ, from the
  // same fit, is in each channel's σ through the joint covariance). A position sample
  // is one channel's mean of its three coordinates' z² (E 1, variance at most one
  // χ²₁'s: the band is conservative), the axis sample the angle (2-D, E[angle²] = σ²).
  testing_util::ZStatistics s_z, axis_z, offset_z, position_z;
  auto add = [&](const Calibration& est, const Calibration& truth) {
    for (const AccelerometerCalibration& a : est.accelerometers) {
      const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
      ASSERT_NE(t, nullptr) << a.channel;
      ASSERT_TRUE(a.std && a.std->position_mm) << a.channel;
      s_z.Add(a.sensitivity - t->sensitivity, a.std->sensitivity);
      axis_z.Add(AngleBetweenDeg(a.axis, t->axis), a.std->axis_deg);
      offset_z.Add(a.offset - t->offset, a.std->offset);
      double z2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double z =
            (a.position_mm[k] - t->position_mm[k]) / (*a.std->position_mm)[k];
        z2 += z * z / 3.0;
      }
      position_z.Add(std::sqrt(z2), 1.0);
    }
  };
  add(Clean().refined.calibration, Clean().truth);
  for (uint64_t seed : {33, 34}) {
    StatusOr<SimulatedSession> s =
        SimulateSession(ShortCampaign(kScale, seed), "refine_consistency");
    ASSERT_TRUE(s.ok()) << s.status().message();
    StatusOr<RefineResult> r =
        Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    add(r->calibration, s->truth);
  }
  for (const auto& [name, z] :
       {std::pair<const char*, const testing_util::ZStatistics*>{"S", &s_z},
        {"axis", &axis_z},
        {"offset", &offset_z},
        {"position", &position_z}}) {
    ASSERT_EQ(z->n(), 60u) << name;
    EXPECT_TRUE(z->InBand(1e-3)) << name << ": " << z->Text();
    EXPECT_TRUE(z->BandFailsWhenScaled(1e-3)) << name << ": " << z->Text();
    std::printf("refine acc over 3 campaigns, %s: %s\n", name, z->Text().c_str());
  }
}

TEST(Refine, GyroStdHoldsTheRigDescription) {
  // The simulator draws every rig description, encoder zero and the clock within the
  // σ the rig and session files state (issue 18); refine does not refine them by
  // default, and its covariance alone gave the gyro axes a mean z² ≈ 15 (100
  // campaigns). Its gyro std of S and axis now includes the rig components of the
  // linear gyro calibration (refine/refine.h "Uncertainty budget"). Checked against the
  // simulator's truth: Σ z² of S and of the axis angle (2-D, E[angle²] = σ²) over 8
  // campaigns × 3 gyros in the two-sided 99.9 % χ² band, and out of it with σ ×3 or
  // ÷3. Pooled over seeds: the rig errors are common to the gyros of one campaign, so
  // the 24 samples are not all independent; the band is still the right one for the
  // mean (E z² = 1 either way), only its width is optimistic by the correlation.
  testing_util::ZStatistics s_z, axis_z;
  for (uint64_t seed = 51; seed <= 58; ++seed) {
    StatusOr<SimulatedSession> s =
        SimulateSession(ShortCampaign(kScale, seed), "refine_gyro_rig");
    ASSERT_TRUE(s.ok()) << s.status().message();
    StatusOr<RefineResult> r =
        Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const std::vector<ChannelBudget> budgets =
        ProvenanceBudgets(r->calibration.provenance);
    for (const GyroscopeCalibration& g : r->calibration.gyroscopes) {
      const GyroscopeCalibration* t = s->truth.FindGyroscope(g.channel);
      ASSERT_NE(t, nullptr) << g.channel;
      ASSERT_TRUE(g.std.has_value()) << g.channel;
      s_z.Add(g.sensitivity - t->sensitivity, g.std->sensitivity);
      axis_z.Add(AngleBetweenDeg(g.axis, t->axis), g.std->axis_deg);
      // The std is the budget's total, and the budget names the rig's part.
      const ChannelBudget* b = FindBudget(budgets, g.channel);
      ASSERT_NE(b, nullptr) << g.channel;
      ASSERT_NE(b->Find(budget::kAxisDeg), nullptr);
      EXPECT_NEAR(b->Find(budget::kAxisDeg)->Sigma(), g.std->axis_deg,
                  1e-9 * g.std->axis_deg);
      EXPECT_GT(b->Find(budget::kAxisDeg)->Of(budget::kRigGeometry), 0.0) << g.channel;
      EXPECT_GT(b->Find(budget::kSensitivity)->Of(budget::kStatistical), 0.0);
      // What `kinematics` and `impact` draw from holds the same σ: the covariance
      // block (the part independent between channels) plus the cross-channel modes
      // (issue 18), S's variance and the trace of the ambient axis block (rad²).
      const nlohmann::ordered_json& m =
          r->calibration.covariance["channels"][g.channel]["matrix"];
      double s2 = m[0][0].get<double>();
      double trace =
          m[1][1].get<double>() + m[2][2].get<double>() + m[3][3].get<double>();
      int moved = 0;
      for (const CalibrationMode& mode : r->calibration.modes) {
        if (const ChannelModeDelta* d = mode.Find(g.channel)) {
          s2 += d->sensitivity * d->sensitivity;
          trace += d->axis.squaredNorm();
          ++moved;
        }
      }
      EXPECT_GT(moved, 0) << g.channel;
      EXPECT_NEAR(std::sqrt(s2), g.std->sensitivity, 1e-9 * g.std->sensitivity);
      EXPECT_NEAR(std::sqrt(trace) * 180.0 / M_PI, g.std->axis_deg,
                  1e-3 * g.std->axis_deg);
    }
  }
  for (const auto& [name, z] :
       {std::pair<const char*, const testing_util::ZStatistics*>{"S", &s_z},
        {"axis", &axis_z}}) {
    ASSERT_EQ(z->n(), 24u) << name;
    EXPECT_TRUE(z->InBand(1e-3)) << name << ": " << z->Text();
    EXPECT_TRUE(z->BandFailsWhenScaled(1e-3)) << name << ": " << z->Text();
    std::printf("refine gyro over 8 campaigns, %s: %s\n", name, z->Text().c_str());
  }
}

TEST(Refine, GyroBudgetLeavesOutTheRigParametersRefined) {
  // With --refine_encoder_zeros the encoder zeros are refine's own parameters (their
  // σ in its covariance): the gyros' budget has no encoder_zero component; without,
  // it has one (the simulated rig files state zero_std_deg > 0).
  StatusOr<SimulatedSession> s =
      SimulateSession(ShortCampaign(kScale, 59), "refine_gyro_rig_zeros");
  ASSERT_TRUE(s.ok()) << s.status().message();
  for (bool refine_zeros : {false, true}) {
    RefineOptions o;
    o.rig.encoder_zeros = refine_zeros;
    StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, o, nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const std::vector<ChannelBudget> budgets =
        ProvenanceBudgets(r->calibration.provenance);
    const ChannelBudget* b = FindBudget(budgets, "gyro_1");
    ASSERT_NE(b, nullptr);
    ASSERT_NE(b->Find(budget::kSensitivity), nullptr);
    EXPECT_EQ(b->Find(budget::kSensitivity)->Of(budget::kEncoderZero) > 0.0,
              !refine_zeros);
    EXPECT_GT(b->Find(budget::kSensitivity)->Of(budget::kTimeBase), 0.0);
  }
}

TEST(Refine, RobustLossResistsOutliersWhereLeastSquaresDoesNot) {
  const Calibration& truth = Clean().truth;
  const ErrorSummary clean = CompareAccelerometers(Clean().refined.calibration, truth);
  sim::CampaignOptions options = ShortCampaign(kScale, 32);  // same truth as Clean()
  options.noise.marker_outlier_fraction = 0.01;              // one marker jumped by 30 mm
  options.noise.marker_outlier_mm = 30.0;
  options.noise.acc_spike_fraction = 0.002;  // ± 0.5 V ≈ 1000 σ spikes
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_outliers");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<RefineResult> robust =
      Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_TRUE(robust.ok()) << robust.status().message();
  RefineOptions ls_options;
  ls_options.loss = RobustLoss::kNone;
  StatusOr<RefineResult> ls = Refine({s->session}, std::nullopt, ls_options, nullptr);
  ASSERT_TRUE(ls.ok()) << ls.status().message();
  const ErrorSummary er = CompareAccelerometers(robust->calibration, s->truth);
  const ErrorSummary en = CompareAccelerometers(ls->calibration, s->truth);
  Print("clean, huber   ", clean, true);
  Print("outliers, huber", er, true);
  Print("outliers, none ", en, true);
  // Robust: within 1.5× the clean errors (the spikes are ~1000 σ: Huber caps each one's
  // pull at 3σ, so 0.2 % of samples add ≲ 0.2 % × 3 to the error budget; the dropped
  // marker frames cost ~1 % of the SO frames).
  EXPECT_LT(er.sensitivity_pct_rms, 1.5 * clean.sensitivity_pct_rms);
  EXPECT_LT(er.axis_deg_rms, 1.5 * clean.axis_deg_rms);
  EXPECT_LT(er.position_mm_rms, 1.5 * clean.position_mm_rms);
  EXPECT_LT(er.offset_mv_rms, 1.5 * clean.offset_mv_rms);
  // Least squares: a 0.5 V spike in 0.2 % of the samples adds noise of rms
  // 0.5·√0.002 ≈ 22 mV ≈ 50 σ: the errors grow by an order of magnitude.
  EXPECT_GT(en.sensitivity_pct_rms, 3.0 * er.sensitivity_pct_rms);
  EXPECT_GT(en.position_mm_rms, 3.0 * er.position_mm_rms);
  // The spikes are counted as down-weighted.
  size_t down = 0, total = 0;
  for (const ResidualStats& st : robust->residuals) {
    down += st.downweighted;
    total += st.residuals;
  }
  EXPECT_GT(static_cast<double>(down), 0.002 * total);
}

TEST(Refine, TwoSessionsRecoverEachSessionsOffsets) {
  sim::CampaignOptions options = ShortCampaign(kScale, 35);
  options.sessions = 2;
  options.offset_drift_v = 0.02;
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_sessions");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<SessionManifest> second = ReadSessionYaml(s->dir + "/session_2/session.yaml");
  ASSERT_TRUE(second.ok()) << second.status().message();
  StatusOr<RefineResult> r =
      Refine({s->session, *second}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Calibration& c = r->calibration;
  ASSERT_EQ(c.session_offsets.size(), 2u);
  ASSERT_EQ(s->truth.session_offsets.size(), 2u);
  double worst = 0.0, drift = 0.0;
  int n = 0;
  for (size_t k = 0; k < 2; ++k) {
    const SessionOffsets& est = c.session_offsets[k];
    const SessionOffsets& tru = s->truth.session_offsets[k];
    EXPECT_EQ(est.session, tru.session);
    std::map<std::string, double> truth_by_channel;
    for (const auto& [ch, o] : tru.channels) truth_by_channel[ch] = o.offset;
    for (const auto& [ch, o] : est.channels) {
      ASSERT_TRUE(truth_by_channel.count(ch)) << ch;
      ASSERT_TRUE(o.std.has_value()) << ch;
      const double z = (o.offset - truth_by_channel[ch]) / *o.std;
      worst = std::max(worst, std::abs(z));
      EXPECT_LT(std::abs(z), 3.0) << est.session << " " << ch;
      ++n;
    }
  }
  // The offsets really moved between the sessions (by the simulated drift, ~20 mV),
  // far more than their std (~5 µV): the sessions are told apart, not averaged.
  for (size_t i = 0; i < c.session_offsets[0].channels.size(); ++i)
    drift = std::max(drift, std::abs(c.session_offsets[1].channels[i].second.offset -
                                     c.session_offsets[0].channels[i].second.offset));
  std::printf("%d session offsets, worst |error|/σ %.2f, largest drift %.1f mV\n", n,
              worst, 1e3 * drift);
  EXPECT_GT(drift, 5e-3);
  // Top-level offset = the last session's (SPEC §5.4).
  EXPECT_EQ(c.accelerometers[0].offset, c.session_offsets[1].channels[0].second.offset);
}

TEST(Refine, RefusesBadInput) {
  EXPECT_FALSE(Refine({}, std::nullopt, RefineOptions(), nullptr).ok());
  RefineOptions bad;
  bad.loss_scale_sigma = 0.0;
  EXPECT_FALSE(bad.Check().ok());
  RobustLoss loss;
  EXPECT_TRUE(ParseRobustLoss("cauchy", &loss));
  EXPECT_EQ(loss, RobustLoss::kCauchy);
  EXPECT_FALSE(ParseRobustLoss("l1", &loss));
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.05, 36), "refine_bad");
  ASSERT_TRUE(s.ok()) << s.status().message();
  const SessionManifest no_rest = testing_util::WithoutTrial(s->session, "rest.csv");
  StatusOr<RefineResult> r = Refine({no_rest}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no 'rest' trial"), std::string::npos)
      << r.status().message();
  RefineOptions negative_bins;
  negative_bins.bin_frames = -1;
  EXPECT_FALSE(negative_bins.Check().ok());
  RefineOptions huge_bins;  // the rest trial: 1 s (the floor of sim/campaign.h) = 1000
                            // frames, 2 bins of 500
  huge_bins.bin_frames = 500;
  StatusOr<RefineResult> huge = Refine({s->session}, std::nullopt, huge_bins, nullptr);
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.status().message().find("bin_frames too large"), std::string::npos)
      << huge.status().message();
  StatusOr<RefineResult> twice =
      Refine({s->session, s->session}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("given twice"), std::string::npos);
}

}  // namespace
}  // namespace shct
