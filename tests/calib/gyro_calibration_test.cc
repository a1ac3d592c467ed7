#include "calib/gyro_calibration.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "sim/campaign.h"
#include "tests/calib/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ChannelErrors;
using testing_util::GyroscopeErrors;
using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

TEST(CalibrateGyro, DefaultCampaignMeetsTheAccuracyTargets) {
  // duration_scale 0.3: a 6 s dynamic trial, 5400 frames kept.
  StatusOr<SimulatedSession> s =
      SimulateSession(ShortCampaign(0.3, /*seed=*/31), "gyro_default");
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
      "predicted std: S %.4f %%, axis %.4f deg, r %.3f mm\n",
      100 * e.sensitivity_rel_rms, e.axis_deg_rms, e.offset_v_rms, e.max_normalised_error,
      100 * e.sensitivity_std_rel_rms, e.axis_std_deg_rms, e.position_std_mm_rms);
  // Targets of the issue: 0.05 % and 0.05°. Noise budget: 0.3 mV on ~76 mV per rad/s
  // (4 mrad/s), ω spread ≳ 0.5 rad/s rms along every direction over 5400 frames →
  // ≈ 0.004 / (0.5 √5400) ≈ 0.01 % along the weakest direction; the regression predicts
  // 0.005 % and 0.004° rms (measured 0.002–0.01 %, 0.001–0.008° over six seeds). The
  // encoder-derived ω is biased by < 3e-5 (10 Hz low-pass at ≤ 2.7 Hz) and by the
  // central difference's (ωh)²/6 ≤ 5e-5 (see the noise-free test).
  EXPECT_LT(e.sensitivity_rel_rms, 5e-4);
  EXPECT_LT(e.axis_deg_rms, 0.05);
  // Offsets: predicted and measured ~4 µV; 0.1 mV ≈ 1.3 mrad/s would catch a bias of ω.
  EXPECT_LT(e.offset_v_rms, 1e-4);
  EXPECT_LT(e.max_normalised_error, 5.0);
  ASSERT_EQ(gyro->rate_excitation_deg_s.size(), 3u);
  EXPECT_GT(gyro->rate_excitation_deg_s[2], 10.0);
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
