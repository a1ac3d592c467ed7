#include "rig/dp_calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "core/units.h"
#include "estimators/channel_fit.h"
#include "models/geometry.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::AccelerometerErrors;
using testing_util::AddNormalisedErrors;
using testing_util::ChannelErrors;
using testing_util::ChiSquareRmsBand;
using testing_util::NormalisedErrors;
using testing_util::Rms;
using testing_util::RmsBand;
using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

TEST(CalibrateDp, DefaultCampaignMeetsTheAccuracyTargets) {
  // The default campaign (duration_scale 1): the 14 attitudes are held 1 s each, the
  // dynamic trial lasts 16 s (15400 frames kept). The rig descriptions exact: the
  // accuracy budget below is the sensor noise's (the rig's part: rig_budget_test.cc).
  const sim::CampaignOptions options =
      testing_util::ExactRigs(ShortCampaign(1.0, /*seed=*/21));
  StatusOr<SimulatedSession> s = SimulateSession(options, "dp_default");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), &warnings);
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  for (const Warning& w : warnings) ADD_FAILURE() << w.message;
  // Every held attitude found once, each with its 1 s hold less the 2 × 50 ms margins,
  // give or take the slow ends of the moves, which pass as rest for ~20 ms (the septic
  // smoothstep's rate stays under 0.5 deg/s and its acceleration under 20 deg/s² there).
  EXPECT_EQ(dp->distinct_attitudes, 14);
  ASSERT_EQ(dp->frames_kept_per_attitude.size(), 14u);
  for (size_t n : dp->frames_kept_per_attitude) {
    EXPECT_GE(n, 880u);
    EXPECT_LE(n, 960u);
  }
  EXPECT_GT(dp->gravity_spread, 0.3);
  ASSERT_EQ(dp->calibration.accelerometers.size(), 20u);
  const ChannelErrors e = AccelerometerErrors(dp->calibration, s->truth);
  std::printf(
      "DP: S %.4f %% rms, axis %.4f deg rms, r %.3f mm rms, O %.2g V rms, "
      "max |err|/std %.2f; predicted std: S %.4f %%, axis %.4f deg, r %.3f mm\n",
      100 * e.sensitivity_rel_rms, e.axis_deg_rms, e.position_mm_rms, e.offset_v_rms,
      e.max_normalised_error, 100 * e.sensitivity_std_rel_rms, e.axis_std_deg_rms,
      e.position_std_mm_rms);
  // The reported std from both sides: rms of error/σ over the 20 channels in the
  // 99.9 % χ² band for 20 values, [0.51, 1.54] (a σ 10× too large or small fails).
  NormalisedErrors z;
  AddNormalisedErrors(dp->calibration, s->truth, &z);
  ASSERT_EQ(z.position.size(), 20u);
  const RmsBand band = ChiSquareRmsBand(z.sensitivity.size());
  const double min_excitation = *std::min_element(dp->position_excitation_s2.begin(),
                                                  dp->position_excitation_s2.end());
  std::printf(
      "DP rms(error/σ): S %.2f, axis %.2f, O %.2f, r %.2f (band %.2f–%.2f); σ_O rms "
      "%.1f µV, |σ_r| rms %.3f mm; gravity spread %.3f, weakest position excitation "
      "%.2f s⁻²\n",
      Rms(z.sensitivity), Rms(z.axis), Rms(z.offset), Rms(z.position), band.lo, band.hi,
      1e6 * Rms(z.offset_std_v), Rms(z.position_std_mm), dp->gravity_spread,
      min_excitation);
  for (const auto* v : {&z.sensitivity, &z.axis, &z.offset, &z.position}) {
    EXPECT_GT(Rms(*v), band.lo);
    EXPECT_LT(Rms(*v), band.hi);
  }
  // Accuracy from the noise. Budget: 0.4 mV on S ≈ 2.04e-6 V/(mm/s²) is 196 mm/s² per
  // sample. Static: N frames at rest (14 × ~930), −g spread by c = g₀ · gravity_spread
  // along its weakest direction; σ_S/S ≤ 196 / (c √N) and the axis std (2-D: both
  // transverse directions) ≤ √2 times that. Positions: M dynamic frames, nᵀW spread by
  // ≥ position_excitation_s2 per mm along every direction: |σ_r| (3-D) ≤ √3 · 196 /
  // (excitation · √M). Offsets (dynamic fit): σ_V/√M (2.9 µV), ×2 at most for the
  // intercept's correlation with the mean of nᵀW r (the mean centripetal term is below
  // its spread), and the static uncertainty of S n propagated through the mean specific
  // force (|f̄| ≤ 1.2 g₀: gravity plus the swings' mean centripetal term),
  // 1.2 g₀ · S · σ_S/S; the two in quadrature. The regression predicts 0.031 %,
  // 0.025°, 0.39 mm and 7 µV. The errors, rms over channels, must lie under band.hi ×
  // these budgets: a 10× worse estimate fails even with an honest σ.
  double at_rest = 0.0, dynamic = 0.0;
  for (size_t n : dp->frames_kept_per_attitude) at_rest += static_cast<double>(n);
  for (const auto& t : dp->calibration.provenance["trials"])
    if (t["kind"] == "dp_dynamic") dynamic += t["frames_used"].get<double>();
  const double per_sample = 0.4e-3 / 2.04e-6;  // mm/s²
  const double s_budget = per_sample / (9810.0 * dp->gravity_spread * std::sqrt(at_rest));
  const double axis_budget_deg = std::sqrt(2.0) * s_budget * kRadToDeg;
  const double r_budget_mm =
      std::sqrt(3.0) * per_sample / (min_excitation * std::sqrt(dynamic));
  const double o_budget_v =
      std::hypot(2.0 * 0.4e-3 / std::sqrt(dynamic), 1.2 * 9810.0 * 2.04e-6 * s_budget);
  std::printf(
      "DP budgets: S %.4f %%, axis %.4f°, |r| %.3f mm, O %.1f µV (%.0f + %.0f frames)\n",
      100 * s_budget, axis_budget_deg, r_budget_mm, 1e6 * o_budget_v, at_rest, dynamic);
  // The premises of the budget, from the simulator's attitudes and motion.
  EXPECT_GT(dp->gravity_spread, 0.4);
  EXPECT_GT(min_excitation, 3.0);
  EXPECT_LT(e.sensitivity_std_rel_rms, s_budget);
  EXPECT_LT(e.axis_std_deg_rms, axis_budget_deg);
  EXPECT_LT(Rms(z.position_std_mm), r_budget_mm);
  EXPECT_LT(Rms(z.offset_std_v), o_budget_v);
  EXPECT_LT(e.sensitivity_rel_rms, band.hi * s_budget);
  EXPECT_LT(e.axis_deg_rms, band.hi * axis_budget_deg);
  EXPECT_LT(e.position_mm_rms, band.hi * r_budget_mm);
  EXPECT_LT(e.offset_v_rms, band.hi * o_budget_v);
  // No single channel far off its σ either (the largest seen was ≈ 3 σ).
  EXPECT_LT(e.max_normalised_error, 5.0);
  // Provenance carries the attitudes and frames kept.
  const auto& p = dp->calibration.provenance;
  EXPECT_EQ(p["distinct_attitudes"], 14);
  EXPECT_EQ(p["frames_kept_per_attitude"].size(), 14u);
  EXPECT_TRUE(p.contains("rest_detection"));
}

// The σ of S, axis and position from both sides over a few short campaigns (issue 18):
// Σ (error/σ)² in the two-sided 99.9 % χ² band (tests/support/consistency.h), and out
// of it with every σ ×3 or ÷3. The simulated DP has no error common to the channels of
// a campaign (the rig description and g₀ are the truth; only each channel's noise and
// the encoders' quantisation differ), so the 20 channels of a seed are independent
// samples. A position sample is one channel's mean of its three coordinates' z², so
// that the three (correlated) coordinates count once: its E is 1 and its variance at
// most that of one χ²₁, so the χ²ₙ band is conservative. The axis sample is the angle
// (a 2-D error, E[angle²] = σ²; variance between χ²₂/2's and χ²₁'s): conservative too.
TEST(CalibrateDp, ReportedStdPassesTheChiSquareBandOverSeeds) {
  testing_util::ZStatistics s_z, axis_z, position_z;
  for (uint64_t seed : {41, 42, 43}) {
    StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.25, seed), "dp_chi2");
    ASSERT_TRUE(s.ok()) << s.status().message();
    StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
    ASSERT_TRUE(dp.ok()) << dp.status().message();
    for (const AccelerometerCalibration& a : dp->calibration.accelerometers) {
      const AccelerometerCalibration* t = s->truth.FindAccelerometer(a.channel);
      ASSERT_NE(t, nullptr) << a.channel;
      ASSERT_TRUE(a.std && a.std->position_mm) << a.channel;
      s_z.Add(a.sensitivity - t->sensitivity, a.std->sensitivity);
      axis_z.Add(AngleBetweenDeg(a.axis, t->axis), a.std->axis_deg);
      double z2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double z =
            (a.position_mm[k] - t->position_mm[k]) / (*a.std->position_mm)[k];
        z2 += z * z / 3.0;
      }
      position_z.Add(std::sqrt(z2), 1.0);
    }
  }
  for (const auto& [name, z] :
       {std::pair<const char*, const testing_util::ZStatistics*>{"S", &s_z},
        {"axis", &axis_z},
        {"position", &position_z}}) {
    ASSERT_EQ(z->n(), 60u) << name;
    EXPECT_TRUE(z->InBand(1e-3)) << name << ": " << z->Text();
    EXPECT_TRUE(z->BandFailsWhenScaled(1e-3)) << name << ": " << z->Text();
    std::printf("DP over 3 seeds, %s: %s\n", name, z->Text().c_str());
  }
}

// SVVP (the seed's verification plan): with noise-free sensors and encoders the DP
// must give back the very accelerometers it was simulated with.
TEST(CalibrateDp, SvvpNoiseFreeRecoversPositionsAndSensitivities) {
  sim::CampaignOptions options = ShortCampaign(0.01, 22);
  options.noise = sim::NoiseOptions::NoiseFree();
  options.truth.dp_dynamic = sim::DpMotion(sim::DpMotionPreset::kSvvpDifferent);
  StatusOr<SimulatedSession> s = SimulateSession(options, "dp_svvp");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  EXPECT_EQ(dp->distinct_attitudes, 14);
  const ChannelErrors e = AccelerometerErrors(dp->calibration, s->truth);
  std::printf(
      "DP SVVP noise-free: S %.3g rel rms, axis %.3g deg rms, r %.3g mm rms, "
      "O %.3g V rms\n",
      e.sensitivity_rel_rms, e.axis_deg_rms, e.position_mm_rms, e.offset_v_rms);
  // Static attitudes, noise-free: only rounding and the CSV's digits remain (measured
  // ~1e-12); 1e-8 and 1e-6° leave room.
  EXPECT_LT(e.sensitivity_rel_rms, 1e-8);
  EXPECT_LT(e.axis_deg_rms, 1e-6);
  // Positions: W comes from θ̈ by a 10 Hz 4th-order low-pass (< 1e-8 at 0.5–0.8 Hz) and
  // central differences ((ωh)²/12 ≈ 2e-6), and the simulator's own accelerations from
  // 1 ms stencils; with ~100 mm lever arms that is a few µm (measured 0.004 mm rms).
  EXPECT_LT(e.position_mm_rms, 0.01);
  EXPECT_LT(e.offset_v_rms, 1e-6);
}

// SVVP "same": both axes 30° at 0.8 Hz in phase. The axes' motions are proportional,
// so one direction of each position is barely excited (~0.14 s⁻²: at the default noise
// a 20 s trial would locate it to ~10 mm) and the default refuses it; noise-free, with
// the threshold lowered, the positions still come back.
TEST(CalibrateDp, SvvpSameMotionIsWeakButNoiseFreeStillLocatesThePositions) {
  sim::CampaignOptions options = ShortCampaign(0.01, 27);
  options.noise = sim::NoiseOptions::NoiseFree();
  options.truth.dp_dynamic = sim::DpMotion(sim::DpMotionPreset::kSvvpSame);
  StatusOr<SimulatedSession> s = SimulateSession(options, "dp_svvp_same");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
  ASSERT_FALSE(dp.ok());
  EXPECT_NE(dp.status().message().find("too gentle"), std::string::npos)
      << dp.status().message();
  DpOptions lenient;
  lenient.min_position_excitation_s2 = 0.05;
  dp = CalibrateDp(s->session, lenient, nullptr);
  ASSERT_TRUE(dp.ok()) << dp.status().message();
  const ChannelErrors e = AccelerometerErrors(dp->calibration, s->truth);
  std::printf("DP SVVP same, noise-free: r %.3g mm rms\n", e.position_mm_rms);
  // The differentiation error of the test above, amplified by the ~30× weaker
  // excitation along one direction.
  EXPECT_LT(e.position_mm_rms, 0.3);
}

TEST(CalibrateDp, CoplanarGravityDirectionsAreRefused) {
  sim::CampaignOptions options = ShortCampaign(0.01, 23);
  // Rotations about the first DP axis only: gravity stays in the yz plane of {H}.
  options.truth.dp_static_attitudes = {{0, 0},   {45, 0},  {90, 0},  {135, 0},
                                       {180, 0}, {-45, 0}, {-90, 0}, {-135, 0}};
  StatusOr<SimulatedSession> s = SimulateSession(options, "dp_coplanar");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
  ASSERT_FALSE(dp.ok());
  const std::string& m = dp.status().message();
  std::printf("refused: %s\n", m.c_str());
  EXPECT_NE(m.find("dp_static.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("coplanar"), std::string::npos) << m;
  EXPECT_NE(m.find("Sn_x"), std::string::npos) << m;  // x of {H} ⟂ the plane
}

TEST(CalibrateDp, TooFewAttitudesAreRefused) {
  sim::CampaignOptions options = ShortCampaign(0.01, 24);
  options.truth.dp_static_attitudes = {{0, 0}, {90, 0}, {90, 90}};
  StatusOr<SimulatedSession> s = SimulateSession(options, "dp_few");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
  ASSERT_FALSE(dp.ok());
  const std::string& m = dp.status().message();
  std::printf("refused: %s\n", m.c_str());
  EXPECT_NE(m.find("dp_static.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("3 distinct attitude"), std::string::npos) << m;
}

TEST(CalibrateDp, DynamicTrialTooGentleIsRefused) {
  sim::CampaignOptions options = ShortCampaign(0.01, 25);
  // 0.2° and 0.3° swings: |W| ~ 0.01–0.03 s⁻², a 1 mm position error is invisible.
  options.truth.dp_dynamic = {{0.0, {{0.2, 0.7, 0.0}}, 1.0},
                              {0.0, {{0.3, 0.45, 0.3}}, 1.0}};
  StatusOr<SimulatedSession> s = SimulateSession(options, "dp_gentle");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
  ASSERT_FALSE(dp.ok());
  const std::string& m = dp.status().message();
  std::printf("refused: %s\n", m.c_str());
  EXPECT_NE(m.find("dp_dynamic.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("too gentle"), std::string::npos) << m;
}

TEST(CalibrateDp, SingleAxisMotionDoesNotExciteThePositionAlongIt) {
  // SVVP "single axis": only the first DP axis moves; rotation about one fixed axis u
  // never excites r·u (ω̇ × r and ω × (ω × r) are blind to it).
  sim::CampaignOptions options = ShortCampaign(0.01, 26);
  options.truth.dp_dynamic = sim::DpMotion(sim::DpMotionPreset::kSvvpSingleAxis);
  StatusOr<SimulatedSession> s = SimulateSession(options, "dp_single");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<DpResult> dp = CalibrateDp(s->session, DpOptions(), nullptr);
  ASSERT_FALSE(dp.ok());
  const std::string& m = dp.status().message();
  std::printf("refused: %s\n", m.c_str());
  EXPECT_NE(m.find("dp_dynamic.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("not excited"), std::string::npos) << m;
  EXPECT_NE(m.find("r_x"), std::string::npos) << m;  // axis 1 = x of {0} = x of {H}
}

// Rest detection on hand-made rig states: 1 kHz, still / moving / still / moving.
TEST(DetectRestHolds, FindsHoldsAndDropsTheMargins) {
  std::vector<RigState> states(3000);
  auto move = [&](size_t a, size_t b) {
    for (size_t t = a; t < b; ++t) states[t].omega_in_helmet = Eigen::Vector3d(0.5, 0, 0);
  };
  move(800, 1000);   // hold 1: [0, 800)
  move(1150, 1200);  // hold 2: [1000, 1150), 150 frames: shorter than 0.2 s
  states[2500].omegadot_in_helmet = Eigen::Vector3d(0, 0, 1.0);  // a bump: 57 deg/s²
  // hold 3: [1200, 2500), hold 4: [2501, 3000)
  DpOptions options;
  const std::vector<RestHold> holds = DetectRestHolds(states, 1000.0, options);
  ASSERT_EQ(holds.size(), 3u);
  EXPECT_EQ(holds[0].first, 50u);  // 50 ms margins at 1 kHz
  EXPECT_EQ(holds[0].last, 750u);
  EXPECT_EQ(holds[1].first, 1250u);
  EXPECT_EQ(holds[1].last, 2450u);
  EXPECT_EQ(holds[2].first, 2551u);
  EXPECT_EQ(holds[2].last, 2950u);
  // A rate just under the threshold is rest.
  states.assign(500, RigState());
  for (auto& st : states) st.omega_in_helmet = Eigen::Vector3d(0, 0.49 * kDegToRad, 0);
  EXPECT_EQ(DetectRestHolds(states, 1000.0, options).size(), 1u);
}

TEST(DpOptions, CheckRejectsInconsistentValues) {
  EXPECT_TRUE(DpOptions().Check().ok());
  DpOptions o;
  o.hold_margin_s = 0.2;  // eats the whole shortest hold
  EXPECT_FALSE(o.Check().ok());
  o = DpOptions();
  o.min_attitudes = 3;
  EXPECT_FALSE(o.Check().ok());
  o = DpOptions();
  o.rest_rate_deg_s = 0;
  EXPECT_FALSE(o.Check().ok());
}

// FormatDpHolds: the line `calibrate-dp` prints about its holds.
TEST(FormatDpHolds, AttitudesHoldsAndFramesKept) {
  DpResult r;
  r.distinct_attitudes = 3;
  r.frames_kept_per_attitude = {419, 437, 12};
  EXPECT_EQ(FormatDpHolds(r),
            "static attitudes: 3 distinct, 3 holds; frames kept per hold: 419 437 12\n");
  r.frames_kept_per_attitude.clear();
  r.distinct_attitudes = 0;
  EXPECT_EQ(FormatDpHolds(r),
            "static attitudes: 0 distinct, 0 holds; frames kept per hold:\n");
}

}  // namespace
}  // namespace shct
