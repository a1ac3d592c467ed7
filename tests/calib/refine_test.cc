#include "calib/refine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "calib/channel_fit.h"
#include "calib/dp_calibration.h"
#include "calib/gyro_calibration.h"
#include "calib/mp_calibration.h"
#include "calib/so_calibration.h"
#include "calib/summary.h"
#include "io/session_yaml.h"
#include "sim/campaign.h"
#include "tests/calib/rig_campaign.h"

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
    if (t.kind == TrialKind::kMp || t.kind == TrialKind::kDpDynamic)
      EXPECT_GE(t.t_s.front(), RefineOptions().edge_trim_s - 1e-3) << t.file;
    if (t.kind == TrialKind::kRest) EXPECT_EQ(t.t_s.front(), 0.0) << t.file;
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
  for (const ResidualStats& st : c.refined.residuals) {
    EXPECT_GT(st.rms_sigma, 0.9) << st.file << " " << st.channel;
    EXPECT_LT(st.rms_sigma, 1.15) << st.file << " " << st.channel;
  }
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

// Normalised errors (error / reported σ) of every parameter against the truth.
struct Normalised {
  std::vector<double> s, axis, offset, position;
};
void AddNormalised(const Calibration& est, const Calibration& truth, Normalised* z) {
  for (const AccelerometerCalibration& a : est.accelerometers) {
    const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
    if (!t || !a.std) continue;
    z->s.push_back((a.sensitivity - t->sensitivity) / a.std->sensitivity);
    z->axis.push_back(AngleBetweenDeg(a.axis, t->axis) / a.std->axis_deg);
    z->offset.push_back((a.offset - t->offset) / a.std->offset);
    for (int k = 0; k < 3; ++k)
      z->position.push_back((a.position_mm[k] - t->position_mm[k]) /
                            (*a.std->position_mm)[k]);
  }
}
double Rms(const std::vector<double>& v) {
  double ss = 0.0;
  for (double x : v) ss += x * x;
  return std::sqrt(ss / std::max<size_t>(1, v.size()));
}

TEST(Refine, ReportedStdMatchesTheErrorSpread) {
  // Three campaigns × 20 channels: rms of error/σ should be 1 (60 samples for S, O and
  // the axis angle, 180 for positions). Its sampling spread is ≈ 1/√(2·60) ≈ 0.09; the
  // bounds [0.65, 1.4] are ~4 of those, plus the small model errors the filtered
  // kinematics leave (above). The axis angle is a 2-D magnitude: E[α²] = trace Σ_n.
  Normalised z;
  AddNormalised(Clean().refined.calibration, Clean().truth, &z);
  for (uint64_t seed : {33, 34}) {
    StatusOr<SimulatedSession> s =
        SimulateSession(ShortCampaign(kScale, seed), "refine_consistency");
    ASSERT_TRUE(s.ok()) << s.status().message();
    StatusOr<RefineResult> r =
        Refine({s->session}, std::nullopt, RefineOptions(), nullptr);
    ASSERT_TRUE(r.ok()) << r.status().message();
    AddNormalised(r->calibration, s->truth, &z);
  }
  std::printf("rms(error/σ): S %.2f  axis %.2f  offset %.2f  position %.2f\n", Rms(z.s),
              Rms(z.axis), Rms(z.offset), Rms(z.position));
  for (const auto* v : {&z.s, &z.axis, &z.offset, &z.position}) {
    EXPECT_GT(Rms(*v), 0.65);
    EXPECT_LT(Rms(*v), 1.4);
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
  StatusOr<RefineResult> twice =
      Refine({s->session, s->session}, std::nullopt, RefineOptions(), nullptr);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("given twice"), std::string::npos);
}

}  // namespace
}  // namespace shct
