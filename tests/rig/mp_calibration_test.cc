#include "rig/mp_calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/units.h"
#include "sim/campaign.h"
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

// MP trials of the default campaign at duration_scale 0.25: 3 s each (the simulator's
// floor), 2 × 2400 frames kept at 1 kHz after trimming 0.3 s at each end.
constexpr double kScale = 0.25;

// The truth with every position replaced by its site centre: what SO wand pointing
// measures (the wand touches the site centre; each element sits 2 mm rms per coordinate
// away from it, sim/helmet_truth.h).
Calibration SoLikePositions(const sim::CampaignOptions& options) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  EXPECT_TRUE(campaign.ok());
  Calibration c = campaign->TrueCalibration();
  for (const sim::AccelerometerTruth& a : campaign->helmet().accelerometers) {
    for (AccelerometerCalibration& e : c.accelerometers)
      if (e.channel == a.channel) e.position_mm = a.site_centre_mm;
  }
  return c;
}

TEST(CalibrateMp, DefaultCampaignMeetsTheAccuracyTargets) {
  const sim::CampaignOptions options = ShortCampaign(kScale, /*seed=*/11);
  StatusOr<SimulatedSession> s = SimulateSession(options, "mp_default");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<MpResult> mp = CalibrateMp(s->session, s->truth, MpOptions(), &warnings);
  ASSERT_TRUE(mp.ok()) << mp.status().message();
  ASSERT_EQ(mp->calibration.accelerometers.size(), 20u);
  ASSERT_EQ(mp->frames_used_per_trial.size(), 2u);
  EXPECT_EQ(mp->frames_used_per_trial[0], 2401u);  // 3 s + 1 frame, less 2 × 300
  const ChannelErrors e = AccelerometerErrors(mp->calibration, s->truth);
  std::printf(
      "MP true positions: S %.4f %% rms, axis %.4f deg rms, O %.2g V rms, "
      "max |err|/std %.2f; predicted std: S %.4f %%, axis %.4f deg, r %.3f mm\n",
      100 * e.sensitivity_rel_rms, e.axis_deg_rms, e.offset_v_rms, e.max_normalised_error,
      100 * e.sensitivity_std_rel_rms, e.axis_std_deg_rms, e.position_std_mm_rms);
  // The reported std from both sides: rms of error/σ over the 20 channels in the
  // 99.9 % χ² band for 20 values, [0.51, 1.54] (a σ 10× too large or small fails).
  NormalisedErrors z;
  AddNormalisedErrors(mp->calibration, s->truth, &z);
  ASSERT_EQ(z.sensitivity.size(), 20u);
  const RmsBand band = ChiSquareRmsBand(z.sensitivity.size());
  double min_excitation = INFINITY, max_excitation = 0.0;
  for (double x : mp->min_excitation_mm_s2) {
    min_excitation = std::min(min_excitation, x);
    max_excitation = std::max(max_excitation, x);
  }
  std::printf(
      "MP rms(error/σ): S %.2f, axis %.2f, O %.2f (band %.2f–%.2f); σ_O rms %.1f µV; "
      "weakest excitation %.0f–%.0f mm/s²\n",
      Rms(z.sensitivity), Rms(z.axis), Rms(z.offset), band.lo, band.hi,
      1e6 * Rms(z.offset_std_v), min_excitation, max_excitation);
  for (const auto* v : {&z.sensitivity, &z.axis, &z.offset}) {
    EXPECT_GT(Rms(*v), band.lo);
    EXPECT_LT(Rms(*v), band.hi);
  }
  // Accuracy from the noise. Budget: 0.4 mV on S ≈ 2.04e-6 V/(mm/s²) is 196 mm/s² per
  // sample; over N frames with the (centred) specific force spread by c mm/s² rms along
  // a direction of {H}, the std of S n along it is S · 196 / (c √N). With c the
  // weakest spread over channels and directions (min_excitation_mm_s2: the driven
  // swings give ≈ 0.3 g₀), σ_S/S ≤ 196 / (c √N) and the axis std (2-D: both transverse
  // directions) ≤ √2 times that. Offsets: the intercept of a regression whose regressor
  // has the mean f̄ has σ_O = σ_V/√N · √(1 + f̄ᵀC⁻¹f̄) ≤ σ_V/√N · √(1 + (|f̄|/c)²), with
  // |f̄| ≤ 1.4 g₀ (gravity, ≈ 0.93 g₀ along the rod over ±35° swings, plus the mean
  // centripetal ω²L ≈ 2.4² rad²/s² × 700 mm ≈ 0.42 g₀). The regression predicts
  // 0.07 %, 0.06° and ~25 µV. The errors, rms over channels, must lie under band.hi ×
  // these budgets: a 10× worse estimate fails even with an honest σ.
  const double frames =
      static_cast<double>(mp->frames_used_per_trial[0] + mp->frames_used_per_trial[1]);
  const double per_sample = 0.4e-3 / 2.04e-6;  // mm/s²
  const double s_budget = per_sample / (min_excitation * std::sqrt(frames));
  const double axis_budget_deg = std::sqrt(2.0) * s_budget * kRadToDeg;
  const double o_budget_v =
      0.4e-3 / std::sqrt(frames) * std::hypot(1.0, 1.4 * 9810.0 / min_excitation);
  std::printf("MP budgets: S %.4f %%, axis %.4f°, O %.1f µV\n", 100 * s_budget,
              axis_budget_deg, 1e6 * o_budget_v);
  EXPECT_GT(min_excitation, 0.25 * 9810.0);  // the premise: driven swings
  EXPECT_LT(e.sensitivity_std_rel_rms, s_budget);
  EXPECT_LT(e.axis_std_deg_rms, axis_budget_deg);
  EXPECT_LT(Rms(z.offset_std_v), o_budget_v);
  EXPECT_LT(e.sensitivity_rel_rms, band.hi * s_budget);
  EXPECT_LT(e.axis_deg_rms, band.hi * axis_budget_deg);
  EXPECT_LT(e.offset_v_rms, band.hi * o_budget_v);
  // No single channel far off its σ either (the largest seen was ≈ 3 σ).
  EXPECT_LT(e.max_normalised_error, 5.0);
  for (const Warning& w : warnings)
    EXPECT_EQ(w.message.find("ill-conditioned"), std::string::npos) << w.message;
  // Positions are those given.
  EXPECT_EQ(
      mp->calibration.accelerometers[3].position_mm,
      s->truth.FindAccelerometer(mp->calibration.accelerometers[3].channel)->position_mm);

  // With SO-like positions (each element's site centre, 2 mm rms per coordinate from
  // the element) the positions are wrong by |δr| ≈ 3.5 mm, which puts |W δr| ≈ 30 s⁻² ×
  // 3.5 mm ≈ 100 mm/s² (1 % of g₀) of unmodelled specific force into the regression,
  // correlated with the motion. Measured: S 0.37–0.48 % rms and axis 0.15–0.25° rms
  // over six seeds, i.e. 5× the noise-limited error above and AT the targets — the
  // price of SO positions (MP is only as good as the positions it is given; DP locates
  // its own). The bound below is what that budget allows (1 % of g₀ of model error can
  // shift S and n by at most ~1 % and ~0.6°).
  StatusOr<MpResult> so_like =
      CalibrateMp(s->session, SoLikePositions(options), MpOptions(), nullptr);
  ASSERT_TRUE(so_like.ok()) << so_like.status().message();
  const ChannelErrors e2 = AccelerometerErrors(so_like->calibration, s->truth);
  std::printf("MP SO-like positions: S %.4f %% rms, axis %.4f deg rms\n",
              100 * e2.sensitivity_rel_rms, e2.axis_deg_rms);
  EXPECT_LT(e2.sensitivity_rel_rms, 0.01);
  EXPECT_LT(e2.axis_deg_rms, 0.6);
  EXPECT_GT(e2.sensitivity_rel_rms + e2.axis_deg_rms / 100,
            e.sensitivity_rel_rms + e.axis_deg_rms / 100);
}

TEST(CalibrateMp, OneMountingOnlyIsRefusedNamingTheTrialAndWhatIsNotExcited) {
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.01, 12), "mp_one");
  ASSERT_TRUE(s.ok()) << s.status().message();
  const SessionManifest one = testing_util::WithoutTrial(s->session, "mp_y.csv");
  StatusOr<MpResult> mp = CalibrateMp(one, s->truth, MpOptions(), nullptr);
  ASSERT_FALSE(mp.ok());
  const std::string& m = mp.status().message();
  std::printf("refused: %s\n", m.c_str());
  EXPECT_NE(m.find("mp_x.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("not excited"), std::string::npos) << m;
  // mp_x swings about x of {0} = x of {H} (mount identity): Sn_x is the lost parameter.
  EXPECT_NE(m.find("Sn_x"), std::string::npos) << m;
  EXPECT_NE(m.find("mounting"), std::string::npos) << m;
}

TEST(CalibrateMp, FreeSwingWarnsNamingTheIllConditionedParameters) {
  sim::CampaignOptions options = ShortCampaign(0.01, 13);
  options.mp_free_swing = true;
  StatusOr<SimulatedSession> s = SimulateSession(options, "mp_free");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<MpResult> mp = CalibrateMp(s->session, s->truth, MpOptions(), &warnings);
  ASSERT_TRUE(mp.ok()) << mp.status().message();
  bool found = false;
  for (const Warning& w : warnings) {
    if (w.message.find("ill-conditioned") == std::string::npos) continue;
    found = true;
    std::printf("%s\n", w.message.c_str());
    // The free bob feels the specific force along the rod ({H} z) only; the directions
    // ⟂ the rod, x and y of {H}, are the weak ones.
    EXPECT_TRUE(w.message.find("Sn_x") != std::string::npos ||
                w.message.find("Sn_y") != std::string::npos)
        << w.message;
  }
  EXPECT_TRUE(found);
  const ChannelErrors e = AccelerometerErrors(mp->calibration, s->truth);
  std::printf(
      "MP free swing: S %.4f %% rms, axis %.4f deg rms; predicted std: S %.4f %%, "
      "axis %.4f deg\n",
      100 * e.sensitivity_rel_rms, e.axis_deg_rms, 100 * e.sensitivity_std_rel_rms,
      e.axis_std_deg_rms);
  // The warning is deserved: on these 3 s trials the predicted axis std is ~1.2° and
  // the sensitivity's ~1.5 % (measured errors alike), against 0.06° and 0.07 % when
  // the pendulum is driven (test above) — far beyond the 0.2° / 0.4 % targets.
  EXPECT_GT(e.axis_std_deg_rms, 0.2);
  EXPECT_GT(e.sensitivity_std_rel_rms, 0.004);
  ASSERT_TRUE(mp->calibration.provenance.contains("warnings"));
  EXPECT_FALSE(mp->calibration.provenance["warnings"].empty());
}

TEST(CalibrateMp, MissingPositionAndBadOptionsAreErrors) {
  StatusOr<SimulatedSession> s = SimulateSession(ShortCampaign(0.01, 14), "mp_errors");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Calibration positions = s->truth;
  positions.accelerometers.erase(positions.accelerometers.begin() + 4);
  StatusOr<MpResult> mp = CalibrateMp(s->session, positions, MpOptions(), nullptr);
  ASSERT_FALSE(mp.ok());
  EXPECT_NE(mp.status().message().find("acc_5"), std::string::npos)
      << mp.status().message();

  MpOptions bad;
  bad.edge_trim_s = -1;
  EXPECT_FALSE(bad.Check().ok());
  bad = MpOptions();
  bad.warn_excitation_mm_s2 = 0.5 * bad.min_excitation_mm_s2;
  EXPECT_FALSE(bad.Check().ok());
  EXPECT_FALSE(CalibrateMp(s->session, s->truth, bad, nullptr).ok());

  // A trial far too short for its trim.
  MpOptions long_trim;
  long_trim.edge_trim_s = 10.0;
  mp = CalibrateMp(s->session, s->truth, long_trim, nullptr);
  ASSERT_FALSE(mp.ok());
  EXPECT_NE(mp.status().message().find("mp_x.csv"), std::string::npos)
      << mp.status().message();

  // No mp trial at all.
  SessionManifest none = testing_util::WithoutTrial(
      testing_util::WithoutTrial(s->session, "mp_x.csv"), "mp_y.csv");
  mp = CalibrateMp(none, s->truth, MpOptions(), nullptr);
  ASSERT_FALSE(mp.ok());
  EXPECT_NE(mp.status().message().find("'mp'"), std::string::npos)
      << mp.status().message();
}

}  // namespace
}  // namespace shct
