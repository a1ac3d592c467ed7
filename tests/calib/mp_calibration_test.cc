#include "calib/mp_calibration.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "sim/campaign.h"
#include "tests/calib/rig_campaign.h"

namespace shct {
namespace {

using testing_util::AccelerometerErrors;
using testing_util::ChannelErrors;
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
  // Targets of the issue (0.4 % and 0.2° rms). The noise budget: 0.4 mV on a
  // ~20 mV/g₀ channel is ~200 mm/s² per sample; over 4800 frames with the specific
  // force spread by ~0.3 g₀ (3000 mm/s²) along its weakest direction the std there is
  // ≈ 200 / (3000 √4800) ≈ 0.1 %, and the regression predicts 0.07 % and 0.06° rms
  // (measured 0.05–0.08 % and 0.04–0.08° over six seeds): the targets hold with a
  // factor ≥ 3 to spare.
  EXPECT_LT(e.sensitivity_rel_rms, 0.004);
  EXPECT_LT(e.axis_deg_rms, 0.2);
  // Offsets: predicted and measured ~30 µV; 1 mV is far beyond any noise and catches a
  // sign or frame error in the specific force (1 mV ≈ 5 % of g₀).
  EXPECT_LT(e.offset_v_rms, 1e-3);
  // The reported std is honest: no error beyond 5 σ (20 channels × 2 parameters; the
  // largest seen over six seeds was 3 σ).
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
