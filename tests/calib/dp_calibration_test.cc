#include "calib/dp_calibration.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "calib/channel_fit.h"
#include "core/units.h"
#include "sim/campaign.h"
#include "tests/calib/rig_campaign.h"

namespace shct {
namespace {

using testing_util::AccelerometerErrors;
using testing_util::ChannelErrors;
using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

TEST(CalibrateDp, DefaultCampaignMeetsTheAccuracyTargets) {
  // The default campaign (duration_scale 1): the 14 attitudes are held 1 s each, the
  // dynamic trial lasts 20 s (19400 frames kept).
  const sim::CampaignOptions options = ShortCampaign(1.0, /*seed=*/21);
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
  // Targets of the issue: 0.1 %, 0.08°, 1 mm rms. Noise budget: ~200 mm/s² per sample
  // (0.4 mV at ~20 mV/g₀) over 14 × ~930 frames with the gravity directions spread by
  // ~0.5 g₀ gives ≈ 200 / (5000 √13000) ≈ 0.035 % along the weakest direction; the
  // regression predicts 0.031 % and 0.025° rms. Positions: ~200 mm/s² over 19400
  // frames with an excitation of 4–7 s⁻² gives ≈ 200 / (4 √19400) ≈ 0.36 mm along the
  // weakest direction; predicted 0.39 mm rms (3-D). Measured over six seeds: 0.026–
  // 0.036 %, 0.022–0.025°, 0.37–0.42 mm: a factor ≥ 2.4 below every target.
  EXPECT_LT(e.sensitivity_rel_rms, 0.001);
  EXPECT_LT(e.axis_deg_rms, 0.08);
  EXPECT_LT(e.position_mm_rms, 1.0);
  EXPECT_LT(e.offset_v_rms, 1e-3);
  // The reported std is honest: no error beyond 5 σ (20 channels × 5 parameters; the
  // largest seen over six seeds was 3.1 σ).
  EXPECT_LT(e.max_normalised_error, 5.0);
  // Provenance carries the attitudes and frames kept.
  const auto& p = dp->calibration.provenance;
  EXPECT_EQ(p["distinct_attitudes"], 14);
  EXPECT_EQ(p["frames_kept_per_attitude"].size(), 14u);
  EXPECT_TRUE(p.contains("rest_detection"));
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

}  // namespace
}  // namespace shct
