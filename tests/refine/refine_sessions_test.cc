// Issue #4 acceptance tests of `shct refine` beyond refine_test.cc: several sessions
// with drifted offsets, the unobservable-parameter fallback of the covariance, and the
// cost functions on the simulator's exact kinematics.

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/uncertainty_budget.h"
#include "core/units.h"
#include "estimators/channel_fit.h"
#include "models/cost_functions.h"
#include "models/geometry.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "sim/campaign.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

// Every trial at the simulator's floor durations (sim/campaign.h): ~25 s of rig data
// and a 12 s SO tumble per session. The rig trials are sampled at 400 Hz instead of
// 1000 Hz (the 10 Hz differentiation filter is far below either Nyquist frequency) and
// rest lasts 3 s, so that every session has ~1200 rest samples for its noise σ: one
// refinement takes ~1 s of CPU per session in Release.
constexpr double kScale = 0.1;
sim::CampaignOptions Short(uint64_t seed) {
  sim::CampaignOptions options = ShortCampaign(kScale, seed);
  options.truth.rig_rate_hz = 400.0;
  options.truth.rest_s = 30.0;  // × kScale = 3 s
  return options;
}

// ---------------------------------------------------------------------------------
// Sessions.

// One helmet, three sessions (offsets drift by a random walk of 20 mV per session),
// refined from the first 1, 2 and 3 sessions.
struct SessionRuns {
  SimulatedSession campaign;
  std::vector<RefineResult> runs;  // runs[k − 1]: sessions 1 … k
};
const SessionRuns& Sessions() {
  static const SessionRuns* runs = [] {
    auto* r = new SessionRuns;
    sim::CampaignOptions options = Short(41);
    options.sessions = 3;
    options.offset_drift_v = 0.02;
    StatusOr<SimulatedSession> s = SimulateSession(options, "refine_three_sessions");
    EXPECT_TRUE(s.ok()) << s.status().message();
    if (!s.ok()) return r;
    r->campaign = *s;
    std::vector<SessionManifest> all = {s->session};
    for (int k = 2; k <= 3; ++k) {
      StatusOr<SessionManifest> m =
          ReadSessionYaml(s->dir + "/session_" + std::to_string(k) + "/session.yaml");
      EXPECT_TRUE(m.ok()) << m.status().message();
      if (!m.ok()) return r;
      all.push_back(*m);
    }
    for (size_t k = 1; k <= 3; ++k) {
      const std::vector<SessionManifest> first(all.begin(), all.begin() + k);
      StatusOr<RefineResult> ref = Refine(first, std::nullopt, RefineOptions(), nullptr);
      EXPECT_TRUE(ref.ok()) << ref.status().message();
      if (!ref.ok()) return r;
      r->runs.push_back(*ref);
    }
    return r;
  }();
  return *runs;
}

// The reported σ of the helmet's own parameters, per channel and parameter:
// accelerometers S, axis, r_x, r_y, r_z; gyros S, axis.
std::vector<double> SharedStd(const Calibration& c) {
  std::vector<double> s;
  for (const AccelerometerCalibration& a : c.accelerometers) {
    EXPECT_TRUE(a.std && a.std->position_mm) << a.channel;
    if (!a.std || !a.std->position_mm) continue;
    s.insert(s.end(), {a.std->sensitivity, a.std->axis_deg, a.std->position_mm->x(),
                       a.std->position_mm->y(), a.std->position_mm->z()});
  }
  // The gyros' statistical component (refine/refine.h "Uncertainty budget"): their std
  // also holds the rig description's, which every session shares (the same rig files)
  // and no number of sessions reduces.
  const std::vector<ChannelBudget> budgets = ProvenanceBudgets(c.provenance);
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    EXPECT_TRUE(g.std.has_value()) << g.channel;
    const ChannelBudget* b = FindBudget(budgets, g.channel);
    EXPECT_TRUE(b && b->Find(budget::kSensitivity) && b->Find(budget::kAxisDeg))
        << g.channel;
    if (!g.std || !b || !b->Find(budget::kSensitivity) || !b->Find(budget::kAxisDeg))
      continue;
    s.insert(s.end(), {b->Find(budget::kSensitivity)->Of(budget::kStatistical),
                       b->Find(budget::kAxisDeg)->Of(budget::kStatistical)});
  }
  return s;
}

// Errors of the accelerometers' S, axis and r against the truth, each divided by the
// σ the ONE-session run reports for it (a fixed yardstick, so that the mean square
// falls as 1/k with k sessions). The axis angle α is a 2-D magnitude: E[α²] = σ_axis²
// (trace of the tangent covariance), so α/σ_axis counts as one item of 2 degrees of
// freedom.
struct Yardstick {
  std::vector<double> s, axis, r;  // normalised errors
  double Ms() const {
    double ss = 0.0;
    for (const auto* v : {&s, &axis, &r})
      for (double x : *v) ss += x * x;
    return ss / static_cast<double>(s.size() + axis.size() + r.size());
  }
};
Yardstick Normalised(const Calibration& est,
                     const Calibration& one_session,
                     const Calibration& truth) {
  Yardstick y;
  for (const AccelerometerCalibration& a : est.accelerometers) {
    const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
    const AccelerometerCalibration* o = one_session.FindAccelerometer(a.channel);
    EXPECT_TRUE(t && o && o->std && o->std->position_mm) << a.channel;
    if (!t || !o || !o->std || !o->std->position_mm) continue;
    y.s.push_back((a.sensitivity - t->sensitivity) / o->std->sensitivity);
    y.axis.push_back(AngleBetweenDeg(a.axis, t->axis) / o->std->axis_deg);
    for (int k = 0; k < 3; ++k)
      y.r.push_back((a.position_mm[k] - t->position_mm[k]) / (*o->std->position_mm)[k]);
  }
  return y;
}
double Rms(const std::vector<double>& v) {
  double ss = 0.0;
  for (double x : v) ss += x * x;
  return std::sqrt(ss / static_cast<double>(std::max<size_t>(1, v.size())));
}

TEST(RefineSessions, ReportedStdOfTheSharedParametersFallsAsOneOverRootK) {
  const SessionRuns& r = Sessions();
  ASSERT_EQ(r.runs.size(), 3u);
  const std::vector<double> s1 = SharedStd(r.runs[0].calibration);
  ASSERT_EQ(s1.size(), 20u * 5 + 3u * 2);
  for (size_t k = 2; k <= 3; ++k) {
    const std::vector<double> sk = SharedStd(r.runs[k - 1].calibration);
    ASSERT_EQ(sk.size(), s1.size());
    // Every session brings the same trials of the same helmet, so the information on
    // S, n, r adds up: σ_k = σ_1 / √k once each session's own offsets are profiled out
    // (they are a per-session nuisance and cost every session the same). What differs
    // between sessions is small: the whitening σ is re-estimated from the pooled rest
    // trials (1200 samples per session: ~1/√2400 ≈ 2 % relative spread for one
    // session, ~2.5 % on the ratio), the SO frames kept (marker gaps are random) and the
    // Huber weights (~0.3 % of residuals). So √k σ_k / σ_1 = 1 ± 0.1 per channel and
    // parameter (3 of those spreads); the measured ratios lie within 0.96–1.03.
    double lo = HUGE_VAL, hi = 0.0;
    for (size_t p = 0; p < s1.size(); ++p) {
      ASSERT_GT(s1[p], 0.0) << p;
      const double ratio = std::sqrt(static_cast<double>(k)) * sk[p] / s1[p];
      lo = std::min(lo, ratio);
      hi = std::max(hi, ratio);
      EXPECT_GT(ratio, 0.9) << "k " << k << " parameter " << p;
      EXPECT_LT(ratio, 1.1) << "k " << k << " parameter " << p;
    }
    std::printf("%zu sessions: sqrt(k) σ_k / σ_1 in [%.3f, %.3f]\n", k, lo, hi);
  }
}

TEST(RefineSessions, ErrorsOfTheSharedParametersShrinkWithMoreSessions) {
  const SessionRuns& r = Sessions();
  ASSERT_EQ(r.runs.size(), 3u);
  const Calibration& truth = r.campaign.truth;
  const Calibration& one = r.runs[0].calibration;
  std::vector<Yardstick> y;
  for (const RefineResult& run : r.runs)
    y.push_back(Normalised(run.calibration, one, truth));
  for (size_t k = 0; k < 3; ++k)
    std::printf("%zu sessions: rms error / σ_1: S %.3f  axis %.3f  r %.3f  pooled %.3f\n",
                k + 1, Rms(y[k].s), Rms(y[k].axis), Rms(y[k].r), std::sqrt(y[k].Ms()));
  // Statistics. With k sessions the error of a shared parameter is the mean of k
  // independent per-session errors (previous paragraph), so ē_k has variance σ_1²/k and
  // corr(ē_j, ē_k) = √(j/k) for j < k (ē_k contains ē_j). A mean square over N
  // Gaussian items has a relative spread √(2/N), and corr(x², y²) = ρ², so
  //   sd(log(ms_k / ms_j)) = √((2/N)(2 − 2 j/k)),   E = log(j/k);
  // the rms ratio has half of both.
  //   Per parameter, 1 → 3 sessions: S (N = 20): sd 0.18 against a mean of
  //   log(1/√3) = −0.55, so rms_3 < rms_1 fails with probability ~1e-3 (3.0 sd);
  //   axis (N = 40 degrees of freedom): 4.2 sd; r (N = 60): 5.2 sd. A tighter margin,
  //   or 1 → 2 per parameter (2.2 sd for S), would not be safe with 20 channels.
  EXPECT_LT(Rms(y[2].s), Rms(y[0].s));
  EXPECT_LT(Rms(y[2].axis), Rms(y[0].axis));
  EXPECT_LT(Rms(y[2].r), Rms(y[0].r));
  //   Pooled (S, axis, r: N = 20 + 40 + 60 = 120 degrees of freedom):
  //   1 → 2: sd(log rms ratio) 0.065 against −0.35 (5.4 sd);
  //   2 → 3: 0.053 against −0.20 (3.8 sd);
  //   1 → 3: 0.075 against −0.55: rms_3 / rms_1 < 0.577 · e^(3 · 0.075) ≈ 0.72 (3 sd).
  // The kinematic model error (refine_test.cc: ≲ 1e-4 V, mostly far below) is common
  // to all sessions and does not shrink; the one-session errors are ~1 σ_1 (the σ is
  // honest, refine_test.cc), so it is a small part of them.
  const double rms1 = std::sqrt(y[0].Ms()), rms2 = std::sqrt(y[1].Ms()),
               rms3 = std::sqrt(y[2].Ms());
  EXPECT_LT(rms2, rms1);
  EXPECT_LT(rms3, rms2);
  EXPECT_LT(rms3, 0.72 * rms1);
}

TEST(RefineSessions, EverySessionsOffsetsAreRecoveredWithinTheirStd) {
  const SessionRuns& r = Sessions();
  ASSERT_EQ(r.runs.size(), 3u);
  const Calibration& truth = r.campaign.truth;
  ASSERT_EQ(truth.session_offsets.size(), 3u);
  for (size_t ns = 2; ns <= 3; ++ns) {
    const Calibration& c = r.runs[ns - 1].calibration;
    ASSERT_EQ(c.session_offsets.size(), ns);
    int n = 0, beyond3 = 0;
    double worst = 0.0;
    for (size_t k = 0; k < ns; ++k) {
      const SessionOffsets& est = c.session_offsets[k];
      const SessionOffsets& tru = truth.session_offsets[k];
      EXPECT_EQ(est.session, tru.session);
      EXPECT_EQ(est.session, "session_" + std::to_string(k + 1));
      std::map<std::string, double> true_offset;
      for (const auto& [ch, o] : tru.channels) true_offset[ch] = o.offset;
      EXPECT_EQ(est.channels.size(), 23u);
      for (const auto& [ch, o] : est.channels) {
        ASSERT_TRUE(true_offset.count(ch)) << ch;
        ASSERT_TRUE(o.std.has_value()) << est.session << " " << ch;
        ASSERT_GT(*o.std, 0.0);
        const double z = (o.offset - true_offset[ch]) / *o.std;
        worst = std::max(worst, std::abs(z));
        if (std::abs(z) > 3.0) ++beyond3;
        // All within 4σ: P(|z| > 4) = 6.3e-5 each, ≤ 69 × 6.3e-5 = 0.4 % per run.
        EXPECT_LT(std::abs(z), 4.0) << est.session << " " << ch;
        ++n;
      }
    }
    std::printf("%zu sessions: %d offsets, %d beyond 3σ, worst |error|/σ %.2f\n", ns, n,
                beyond3, worst);
    // 3σ: each fails with probability 0.27 %, so 23 × 3 = 69 offsets expect
    // λ = 0.19 misses (46 offsets: 0.12). Poisson: P(≥ 2) = 1.6 %, P(≥ 3) = 0.1 %; so
    // at most 2 misses are allowed.
    EXPECT_LE(beyond3, 2);
    // The sessions are told apart, not averaged: the truth drifted by 20 mV rms per
    // session, ~1000× the offsets' std (~5 µV), and the estimates follow it.
    double drift = 0.0;
    for (size_t i = 0; i < c.session_offsets[0].channels.size(); ++i)
      drift =
          std::max(drift, std::abs(c.session_offsets[ns - 1].channels[i].second.offset -
                                   c.session_offsets[0].channels[i].second.offset));
    EXPECT_GT(drift, 5e-3);
    // The top-level offset is the last session's (SPEC §5.4).
    EXPECT_EQ(c.accelerometers[0].offset,
              c.session_offsets[ns - 1].channels[0].second.offset);
    // The covariance lists one offset per session for every channel.
    EXPECT_EQ(c.covariance["channels"]["acc_1"]["parameters"].size(), 7u + ns);
    EXPECT_EQ(c.covariance["channels"]["gyro_1"]["parameters"].size(), 4u + ns);
  }
}

// ---------------------------------------------------------------------------------
// Unobservable parameters (refine.h "Covariance": the fallback when ceres::Covariance
// fails for rank deficiency).

RefineOptions OnlyTrials(bool rest, bool dp_static, bool so_motion) {
  RefineOptions o;
  o.use_rest = rest;
  o.use_dp_static = dp_static;
  o.use_dp_dynamic = false;
  o.use_mp = false;
  o.use_so_motion = so_motion;
  return o;
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The message of `channel` in result.unobservable, or "".
std::string MessageOf(const RefineResult& r, const std::string& channel) {
  for (const std::string& u : r.unobservable)
    if (u.rfind(channel + ":", 0) == 0) return u;
  return "";
}

// The calibration written and read back (SPEC §5.4 JSON).
StatusOr<Calibration> WrittenAndRead(const Calibration& c, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/shct_" + name + ".json";
  SHCT_RETURN_IF_ERROR(WriteCalibrationJson(path, c));
  StatusOr<Calibration> back = ReadCalibrationJson(path);
  std::remove(path.c_str());
  return back;
}

TEST(RefineUnobservable, GyrosThatNeverTurnAreHeldAndTheAccelerometersKeepTheirStd) {
  // Rest and SO motion only: the gyros have rows on rest alone (the SO trials carry no
  // gyro rows, refine.h), where ω = 0 exactly, so their S and n have identically zero
  // Jacobian columns (3 null directions per gyro; only O is determined). The
  // accelerometers see gravity at every attitude of the tumble and W = RᵀR̈ ≠ 0: all
  // of S, n, r, O are observable.
  StatusOr<SimulatedSession> s = SimulateSession(Short(42), "refine_unobservable_so");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<RefineResult> r =
      Refine({s->session}, std::nullopt, OnlyTrials(true, false, true), &warnings);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const std::string& u : r->unobservable) std::printf("%s\n", u.c_str());
  EXPECT_TRUE(r->covariance_computed);
  // Exactly the three gyros are reported, each with S, n_t1 and n_t2 (the whole null
  // space, not only its first direction) and not its offset.
  EXPECT_EQ(r->unobservable.size(), 3u);
  for (const char* g : {"gyro_1", "gyro_2", "gyro_3"}) {
    const std::string m = MessageOf(*r, g);
    ASSERT_FALSE(m.empty()) << g;
    EXPECT_TRUE(Contains(m, "·S")) << m;
    EXPECT_TRUE(Contains(m, "n_t1")) << m;
    EXPECT_TRUE(Contains(m, "n_t2")) << m;
    EXPECT_FALSE(Contains(m, "O.")) << m;
    bool warned = false;
    for (const Warning& w : warnings) warned |= Contains(w.message, std::string(g) + ":");
    EXPECT_TRUE(warned) << g;
  }
  for (const AccelerometerCalibration& a : r->calibration.accelerometers)
    EXPECT_TRUE(MessageOf(*r, a.channel).empty()) << a.channel;
  EXPECT_TRUE(Contains(FormatRefineReport(*r), "UNOBSERVABLE gyro_1"));
  // Held channels: no std, no covariance block; S and n stay where they started (their
  // gradient is exactly zero, so the solver does not move them).
  const Calibration& c = r->calibration;
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    EXPECT_FALSE(g.std.has_value()) << g.channel;
    EXPECT_FALSE(c.covariance["channels"].contains(g.channel)) << g.channel;
    const GyroscopeCalibration* init = r->initial.FindGyroscope(g.channel);
    ASSERT_NE(init, nullptr);
    EXPECT_NEAR(g.sensitivity, init->sensitivity, 1e-12);
    EXPECT_LT(AngleBetweenDeg(g.axis, init->axis), 1e-9);
  }
  // Observable channels: std present and honest. Normalised errors of S, r_x, r_y, r_z,
  // O and the axis angle over 20 accelerometers (120 values): each |z| < 4.5 (P(any)
  // ≈ 120 × 6.8e-6 ≈ 1e-3 for Gaussian errors; the axis angle, a 2-D magnitude with
  // E[α²] = σ_axis², exceeds 4.5 σ_axis even less often), and their rms within
  // [0.6, 1.5] (sampling spread 1/√240 ≈ 0.065: ≥ 6 spreads each side).
  double ss = 0.0;
  int n = 0;
  auto add = [&](double z, const std::string& what) {
    EXPECT_LT(std::abs(z), 4.5) << what;
    ss += z * z;
    ++n;
  };
  for (const AccelerometerCalibration& a : c.accelerometers) {
    ASSERT_TRUE(a.std && a.std->position_mm) << a.channel;
    ASSERT_TRUE(c.covariance["channels"].contains(a.channel)) << a.channel;
    const AccelerometerCalibration* t = s->truth.FindAccelerometer(a.channel);
    ASSERT_NE(t, nullptr);
    ASSERT_GT(a.std->sensitivity, 0.0);
    ASSERT_GT(a.std->axis_deg, 0.0);
    add((a.sensitivity - t->sensitivity) / a.std->sensitivity, a.channel + " S");
    add(AngleBetweenDeg(a.axis, t->axis) / a.std->axis_deg, a.channel + " axis");
    add((a.offset - t->offset) / a.std->offset, a.channel + " O");
    for (int k = 0; k < 3; ++k)
      add((a.position_mm[k] - t->position_mm[k]) / (*a.std->position_mm)[k],
          a.channel + " r");
  }
  const double rms = std::sqrt(ss / n);
  std::printf("accelerometers (rest + so_motion): rms error/σ %.2f over %d values\n", rms,
              n);
  EXPECT_GT(rms, 0.6);
  EXPECT_LT(rms, 1.5);
  // Provenance names them too, and the JSON is valid: written and read back with the
  // std where it was and nowhere else.
  const auto& p = c.provenance;
  ASSERT_TRUE(p.contains("unobservable"));
  EXPECT_EQ(p["unobservable"].size(), 3u);
  StatusOr<Calibration> back = WrittenAndRead(c, "refine_unobservable_so");
  ASSERT_TRUE(back.ok()) << back.status().message();
  for (const GyroscopeCalibration& g : back->gyroscopes) EXPECT_FALSE(g.std) << g.channel;
  for (const AccelerometerCalibration& a : back->accelerometers)
    EXPECT_TRUE(a.std && a.std->position_mm) << a.channel;
}

TEST(RefineUnobservable, StaticHoldsAloneLeaveEveryPositionUnobservable) {
  // Rest and the DP static holds only: W = F(ω̇) + F(ω)² vanishes at rest and is only
  // the filter's settling on the holds (the rest detection admits |ω| ≤ 0.5 °/s,
  // |ω̇| ≤ 20 °/s²), so no accelerometer's position r is determined (a few of them
  // fail the scaled rank check, the others only ceres::Covariance's own test; refine.h).
  // The rig descriptions exact (issue 18): which test catches a channel is decided at
  // the rounding level, and a drawn rig error moves that verdict for a few channels.
  StatusOr<SimulatedSession> s =
      SimulateSession(testing_util::ExactRigs(Short(43)), "refine_unobservable_dp");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<RefineResult> r =
      Refine({s->session}, std::nullopt, OnlyTrials(true, true, false), &warnings);
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const std::string& u : r->unobservable) std::printf("%s\n", u.c_str());
  const Calibration& c = r->calibration;
  // Every accelerometer is reported, its weak directions all within r (S, n and O are
  // well determined by gravity at 14 attitudes), and has no std. (How many of r_x,
  // r_y, r_z a message names depends on which test caught the channel: the scaled
  // check names the directions below its threshold, the other all three.)
  for (const AccelerometerCalibration& a : c.accelerometers) {
    const std::string m = MessageOf(*r, a.channel);
    ASSERT_FALSE(m.empty()) << a.channel;
    const std::string weak = m.substr(m.find("weakest"));
    EXPECT_TRUE(Contains(weak, "·r_")) << m;
    for (const char* other : {"·S", "n_t", "O."})
      EXPECT_FALSE(Contains(weak, other)) << m;
    EXPECT_FALSE(a.std.has_value()) << a.channel;
    EXPECT_FALSE(c.covariance.contains("channels") &&
                 c.covariance["channels"].contains(a.channel));
  }
  // The gyros see ω ≈ 0 only: ω is not exactly 0 on the holds, so S and n are either
  // reported (and held), or — if the rank tests pass them — their std must say how
  // little is known: the information on S is Σ (nᵀω)² / σ² ≤ N ω_max² / σ², N the
  // rows (the dp_static trial's frames at most, rest rows carry ω = 0; binning frames
  // can only lower it), ω_max = the rest threshold, σ ≥ 0.9 × the simulated 0.3 mV
  // (the whitening σ is estimated within ~2 %), so σ_S ≥ 0.9 σ / (√N ω_max).
  // Either way the offset, which rest does determine, is not lost: the covariance is
  // computed for whatever is left.
  const sim::CampaignOptions options = Short(43);
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  ASSERT_TRUE(campaign.ok()) << campaign.status().message();
  const double n_rows =
      static_cast<double>(campaign->FindTrial(0, "dp_static.csv").plan.frames);
  const double omega_max = DpOptions().rest_rate_deg_s * kDegToRad;
  const double min_std_s =
      0.9 * options.noise.gyro_noise_v / (std::sqrt(n_rows) * omega_max);
  int gyros_with_std = 0;
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    const std::string m = MessageOf(*r, g.channel);
    if (!m.empty()) {
      EXPECT_FALSE(g.std.has_value()) << g.channel;
      continue;
    }
    ++gyros_with_std;
    ASSERT_TRUE(g.std.has_value()) << g.channel;
    std::printf("%s: σ_S %.3g V/(rad/s) (bound %.3g), σ_axis %.3g°\n", g.channel.c_str(),
                g.std->sensitivity, min_std_s, g.std->axis_deg);
    EXPECT_GT(g.std->sensitivity, min_std_s) << g.channel;
    EXPECT_TRUE(std::isfinite(g.std->axis_deg) && g.std->axis_deg > 0.0) << g.channel;
    // The offset from ~1200 rest samples: σ_O ≈ 0.3 mV / √1200 ≈ 9 µV, but the rest
    // mean also carries S's error times the hold rates: only ask for ≤ 1 mV and 4.5 σ.
    const GyroscopeCalibration* t = s->truth.FindGyroscope(g.channel);
    ASSERT_NE(t, nullptr);
    EXPECT_LT(g.std->offset, 1e-3);
    EXPECT_LT(std::abs(g.offset - t->offset), 4.5 * g.std->offset) << g.channel;
  }
  EXPECT_EQ(r->covariance_computed, gyros_with_std > 0);
  EXPECT_EQ(r->unobservable.size(), c.accelerometers.size() + 3u - gyros_with_std);
  // Nothing is hidden: the report ends in the provenance and warnings.
  EXPECT_EQ(c.provenance["unobservable"].size(), r->unobservable.size());
  size_t warned = 0;
  for (const Warning& w : warnings) warned += Contains(w.message, "not observable");
  EXPECT_EQ(warned, r->unobservable.size());
  StatusOr<Calibration> back = WrittenAndRead(c, "refine_unobservable_dp");
  ASSERT_TRUE(back.ok()) << back.status().message();
}

// ---------------------------------------------------------------------------------
// The models on the simulator's exact kinematics.

TEST(RefineModels, CostFunctionsVanishOnNoiseFreeTrialsWithTheirExactKinematics) {
  // Noise-free trials of every kind the refinement fits, with the simulator's own true
  // ω̇, (a₀ − g), ω per frame (sim/trial_simulation.h) instead of the filtered ones of
  // CollectRefineData (refine_test.cc covers those): each cost function at the true
  // S, n, r, O must then vanish to the simulator's differentiation error.
  //   Accelerometer: the simulator differentiates each ELEMENT's world position (p̈ by
  //   the 5-point stencil), the model takes (a₀ − g) + W r from the origin's p̈ and
  //   the ω, ω̇ stencils; sim/differentiation.h bounds p̈ by ~8e-3 mm/s² and ω̇ by
  //   2e-5 rad/s² (× |r| ≤ 200 mm: 4e-3 mm/s²), so |model − V| ≲ 2e-6 V/(mm/s²) ×
  //   1.2e-2 mm/s² ≈ 2.5e-8 V; bound 1e-7 V.
  //   Gyro: the simulator's ω IS the kinematics' ω: only the rounding of S nᵀω + O
  //   (~1e-15 V) is left; bound 1e-12 V.
  // Either is ≥ 4000× below the 0.4 mV noise; a sign, frame or unit error would leave
  // ~S g₀ ≈ 2e-2 V (accelerometer) or ~S |ω| ≈ 0.1 V (gyro).
  sim::CampaignOptions options = Short(44);
  options.noise = sim::NoiseOptions::NoiseFree();
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  ASSERT_TRUE(campaign.ok()) << campaign.status().message();
  const sim::HelmetTruth& helmet = campaign->helmet();
  const sim::SessionOffsetsTruth& offsets = campaign->session_offsets()[0];
  constexpr double kSigma = 4e-4;    // whitening σ, V (any positive value)
  constexpr double kAccUnit = 1e-6;  // the refinement's sensitivity unit (refine.cc)
  std::unique_ptr<ceres::Manifold> sphere(NewAxisManifold());
  for (const char* file : {"rest.csv", "mp_x.csv", "mp_y.csv", "dp_static.csv",
                           "dp_dynamic.csv", "so_motion.csv"}) {
    const sim::SimulatedTrial t = campaign->Simulate(campaign->FindTrial(0, file));
    ASSERT_FALSE(t.truth_kinematics.empty()) << file;
    double max_acc = 0.0, max_gyro = 0.0, max_f = 0.0;
    for (size_t f = 0; f < t.truth_kinematics.size(); ++f) {
      const KinematicsSample& k = t.truth_kinematics[f];
      AccelerometerFrame frame;
      frame.a0_minus_g = k.a;
      frame.W = AngularAccelerationMatrix(k.w, k.wdot);
      max_f = std::max(max_f, k.a.norm());
      for (size_t i = 0; i < helmet.accelerometers.size(); ++i) {
        const sim::AccelerometerTruth& a = helmet.accelerometers[i];
        const double v = t.trial.Column(a.channel)[f];
        std::unique_ptr<ceres::CostFunction> cost(
            NewAccelerometerCost(&frame, v, kSigma, kAccUnit));
        double s = a.sensitivity / kAccUnit, o = offsets.acc_v[i];
        Eigen::Vector3d n = a.axis, r = a.position_mm;
        const double* params[] = {&s, n.data(), &o, r.data()};
        double e = 0.0;
        ASSERT_TRUE(cost->Evaluate(params, &e, nullptr));
        max_acc = std::max(max_acc, std::abs(e) * kSigma);
      }
      for (size_t j = 0; j < helmet.gyroscopes.size(); ++j) {
        const sim::GyroscopeTruth& g = helmet.gyroscopes[j];
        const double v = t.trial.Column(g.channel)[f];
        std::unique_ptr<ceres::CostFunction> cost(NewGyroscopeCost(&k.w, v, kSigma));
        double s = g.sensitivity, o = offsets.gyro_v[j];
        Eigen::Vector3d n = g.axis;
        const double* params[] = {&s, n.data(), &o};
        double e = 0.0;
        ASSERT_TRUE(cost->Evaluate(params, &e, nullptr));
        max_gyro = std::max(max_gyro, std::abs(e) * kSigma);
      }
    }
    std::printf(
        "%-15s %6zu frames: max |model − V| acc %.2g V, gyro %.2g V (|a₀ − g| ≤ %.0f)\n",
        file, t.truth_kinematics.size(), max_acc, max_gyro, max_f);
    EXPECT_LT(max_acc, 1e-7) << file;
    EXPECT_LT(max_gyro, 1e-12) << file;
    EXPECT_GT(max_f, 0.5 * options.truth.gravity_mm_s2) << file;  // the data is not empty
  }
}

}  // namespace
}  // namespace shct
