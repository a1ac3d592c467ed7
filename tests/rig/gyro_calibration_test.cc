#include "rig/gyro_calibration.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "core/units.h"
#include "io/trial_csv.h"
#include "sim/campaign.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::AddNormalisedErrors;
using testing_util::ChannelErrors;
using testing_util::ChiSquareRmsBand;
using testing_util::GyroscopeErrors;
using testing_util::NormalisedErrors;
using testing_util::Rms;
using testing_util::RmsBand;
using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

// The session of `options` with its dp_dynamic trial only (what calibrate-gyro reads),
// written to a fresh temp folder: a fraction of the time of the whole campaign.
SimulatedSession SimulateDpDynamicOnly(const sim::CampaignOptions& options,
                                       const std::string& name) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  EXPECT_TRUE(campaign.ok()) << campaign.status().message();
  const std::string dir =
      ::testing::TempDir() + "/shct_rig_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  SimulatedSession out;
  out.dir = dir;
  out.cleanup =
      std::shared_ptr<const std::string>(new std::string(dir), [](const std::string* d) {
        std::error_code ignored;
        std::filesystem::remove_all(*d, ignored);
        delete d;
      });
  out.truth = campaign->TrueCalibration();
  out.session = campaign->Manifest(0);
  out.session.path = dir + "/session.yaml";
  out.session.helmet_description.path = dir + "/helmet.yaml";
  out.session.trials.clear();
  const sim::PlannedTrial planned = campaign->FindTrial(0, "dp_dynamic.csv");
  TrialEntry entry = planned.entry;
  entry.file_path = dir + "/" + entry.file;
  EXPECT_TRUE(WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial).ok());
  out.session.trials.push_back(entry);
  return out;
}

TEST(CalibrateGyro, DefaultCampaignMeetsTheAccuracyTargets) {
  // duration_scale 0.3: a 4.8 s dynamic trial, 4200 frames kept. The rig descriptions
  // exact: the accuracy budget below is the sensor noise's (the rig's part:
  // rig_budget_test.cc).
  StatusOr<SimulatedSession> s = SimulateSession(
      testing_util::ExactRigs(ShortCampaign(0.3, /*seed=*/31)), "gyro_default");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<GyroResult> gyro = CalibrateGyro(s->session, GyroOptions(), &warnings);
  ASSERT_TRUE(gyro.ok()) << gyro.status().message();
  for (const Warning& w : warnings) ADD_FAILURE() << w.message;
  ASSERT_EQ(gyro->calibration.gyroscopes.size(), 3u);
  EXPECT_TRUE(gyro->calibration.accelerometers.empty());
  const ChannelErrors e = GyroscopeErrors(gyro->calibration, s->truth);
  std::printf(
      "gyro: S %.4f %% rms, axis %.4f deg rms, O %.2g V rms, max |err|/std %.2f; "
      "predicted std: S %.4f %%, axis %.4f deg; frames %zu\n",
      100 * e.sensitivity_rel_rms, e.axis_deg_rms, e.offset_v_rms, e.max_normalised_error,
      100 * e.sensitivity_std_rel_rms, e.axis_std_deg_rms,
      gyro->frames_used_per_trial.at(0));
  ASSERT_EQ(gyro->rate_excitation_deg_s.size(), 3u);
  EXPECT_GT(gyro->rate_excitation_deg_s[2], 10.0);

  // The reported std from both sides: error/σ over this seed and three more (the
  // dp_dynamic trial only, same length), 4 × 3 gyros = 12 values per parameter; their
  // rms must lie in the 99.9 % χ² band for 12 values, [0.39, 1.71]: a σ 10× too large
  // (rms ≈ 0.1) or too small (≈ 10) fails.
  NormalisedErrors z;
  AddNormalisedErrors(gyro->calibration, s->truth, &z);
  for (uint64_t seed : {35, 36, 37}) {
    const SimulatedSession extra = SimulateDpDynamicOnly(
        testing_util::ExactRigs(ShortCampaign(0.3, seed)), "gyro_seed");
    StatusOr<GyroResult> g = CalibrateGyro(extra.session, GyroOptions(), nullptr);
    ASSERT_TRUE(g.ok()) << g.status().message();
    AddNormalisedErrors(g->calibration, extra.truth, &z);
  }
  ASSERT_EQ(z.sensitivity.size(), 12u);
  const RmsBand band = ChiSquareRmsBand(z.sensitivity.size());
  std::printf(
      "gyro rms(error/σ) over 4 seeds: S %.2f, axis %.2f, O %.2f (band %.2f–%.2f)\n",
      Rms(z.sensitivity), Rms(z.axis), Rms(z.offset), band.lo, band.hi);
  for (const auto* v : {&z.sensitivity, &z.axis, &z.offset}) {
    EXPECT_GT(Rms(*v), band.lo);
    EXPECT_LT(Rms(*v), band.hi);
  }

  // Accuracy from the noise. Budget: σ_V = 0.3 mV on S ≈ 76 mV per rad/s is 3.9 mrad/s
  // per sample; over N frames with ω (centred) spread by c rad/s rms along a direction
  // of {H}, the std of S n along it is S · 3.9e-3 / (c √N). With c the weakest spread
  // (rate_excitation_deg_s[2]), σ_S/S ≤ 3.9e-3 / (c √N) and the axis std (2-D) ≤ √2
  // times that. Offsets: ω of the sinusoidal encoder motion has a mean |ω̄| ≪ c, so
  // σ_O ≈ σ_V/√N · √(1 + (|ω̄|/c)²) ≤ 2 σ_V/√N. The regression predicts 0.005 % and
  // 0.004°. The errors, rms over the gyros, must lie under band.hi × these budgets: a
  // 10× worse estimate fails even with an honest σ.
  const double frames = static_cast<double>(gyro->frames_used_per_trial[0]);
  const double c = gyro->rate_excitation_deg_s[2] * kDegToRad;
  const double s_budget = (0.3e-3 / 0.076) / (c * std::sqrt(frames));
  const double axis_budget_deg = std::sqrt(2.0) * s_budget * kRadToDeg;
  const double o_budget_v = 2.0 * 0.3e-3 / std::sqrt(frames);
  std::printf(
      "gyro budgets: S %.4f %%, axis %.4f°, O %.1f µV (weakest ω spread %.0f deg/s)\n",
      100 * s_budget, axis_budget_deg, 1e6 * o_budget_v, gyro->rate_excitation_deg_s[2]);
  EXPECT_LT(e.sensitivity_std_rel_rms, s_budget);
  EXPECT_LT(e.axis_std_deg_rms, axis_budget_deg);
  EXPECT_LT(Rms(z.offset_std_v), o_budget_v);
  EXPECT_LT(e.sensitivity_rel_rms, band.hi * s_budget);
  EXPECT_LT(e.axis_deg_rms, band.hi * axis_budget_deg);
  EXPECT_LT(e.offset_v_rms, band.hi * o_budget_v);
  // No single channel far off its σ either (the largest seen was ≈ 3 σ).
  EXPECT_LT(e.max_normalised_error, 5.0);
  // The encoder-derived ω is biased by < 3e-5 (10 Hz low-pass at ≤ 2.7 Hz) and by the
  // central difference's (ωh)²/6 ≤ 5e-5 (see the noise-free test): within the budget.
}

TEST(CalibrateGyro, SingleAxisMotionIsRefusedNamingWhatIsNotExcited) {
  sim::CampaignOptions options = ShortCampaign(0.01, 32);
  options.truth.dp_dynamic = sim::DpMotion(sim::DpMotionPreset::kSvvpSingleAxis);
  StatusOr<SimulatedSession> s = SimulateSession(options, "gyro_single");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<GyroResult> gyro = CalibrateGyro(s->session, GyroOptions(), nullptr);
  ASSERT_FALSE(gyro.ok());
  const std::string& m = gyro.status().message();
  std::printf("refused: %s\n", m.c_str());
  EXPECT_NE(m.find("dp_dynamic.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("not excited"), std::string::npos) << m;
}

TEST(CalibrateGyro, NoiseFreeRecoversTheGyros) {
  sim::CampaignOptions options = ShortCampaign(0.01, 33);
  options.noise = sim::NoiseOptions::NoiseFree();
  StatusOr<SimulatedSession> s = SimulateSession(options, "gyro_clean");
  ASSERT_TRUE(s.ok()) << s.status().message();
  StatusOr<GyroResult> gyro = CalibrateGyro(s->session, GyroOptions(), nullptr);
  ASSERT_TRUE(gyro.ok()) << gyro.status().message();
  const ChannelErrors e = GyroscopeErrors(gyro->calibration, s->truth);
  std::printf("gyro noise-free: S %.3g rel rms, axis %.3g deg rms, O %.3g V rms\n",
              e.sensitivity_rel_rms, e.axis_deg_rms, e.offset_v_rms);
  // Noise-free, only the differentiation of θ remains: (ωh)²/6 ≤ 5e-5 at 2.7 Hz and
  // 1 kHz (the stencil under-reads high frequencies), and the 10 Hz filter's < 3e-5.
  EXPECT_LT(e.sensitivity_rel_rms, 1e-4);
  EXPECT_LT(e.axis_deg_rms, 0.005);
}

TEST(GyroOptions, CheckRejectsInconsistentValues) {
  EXPECT_TRUE(GyroOptions().Check().ok());
  GyroOptions o;
  o.warn_rate_excitation_deg_s = 0.1;  // below the refusal level
  EXPECT_FALSE(o.Check().ok());
  o = GyroOptions();
  o.lowpass.cutoff_hz = -1;
  EXPECT_FALSE(o.Check().ok());
}

}  // namespace
}  // namespace shct
