// Rest trials that must be refused (health/rest_check.h): one that moves, one too short;
// and no false alarm on proper ones. Simulated with the project's simulator.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "health/rest_check.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics.h"
#include "sim/campaign.h"

namespace shct {
namespace {

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::vector<std::string> Channels(const Calibration& c) {
  std::vector<std::string> out;
  for (const auto& a : c.accelerometers) out.push_back(a.channel);
  for (const auto& g : c.gyroscopes) out.push_back(g.channel);
  return out;
}

// The first `frames` frames of a trial.
Trial Head(const Trial& t, size_t frames) {
  Trial h = t;
  for (auto& col : h.columns) col.resize(std::min(frames, col.size()));
  return h;
}

sim::CampaignOptions ShortCampaign(uint64_t seed) {
  sim::CampaignOptions options;
  options.seed = seed;
  options.duration_scale = 0.05;  // rest 1 s (its floor), dp_verify 3 s
  return options;
}

TEST(RestCheckTest, OptionsStateTheirLimits) {
  const RestCheckOptions o;
  EXPECT_EQ(o.MinFrames(), 100u);  // (1 / 0.1)²
  // r_max = 1/√(1 − 6/√N) at N = 100, then the floor 1.5 (header).
  EXPECT_NEAR(o.MaxRatio(100), 1.0 / std::sqrt(0.4), 1e-12);
  EXPECT_EQ(o.MaxRatio(1000), 1.5);
  RestCheckOptions bad;
  bad.max_noise_ratio = 0.9;
  EXPECT_FALSE(bad.Check().ok());
  EXPECT_TRUE(Has(bad.Check().message(), "rest_max_noise_ratio"));
}

// The dp_verify trial given as the rest trial (the issue: 568× the a₀ − g error, then
// accepted): refused, naming the trial, the worst channel and what was measured.
TEST(RestCheckTest, MovingRestIsRefused) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(ShortCampaign(1));
  ASSERT_TRUE(campaign.ok());
  sim::SimulatedTrial dp = campaign->Simulate(campaign->FindTrial(0, "dp_verify.csv"));
  dp.trial.path = "dp_verify.csv";
  const Calibration truth = campaign->TrueCalibration();
  std::vector<RestChannelStats> stats;
  const Status st = CheckRestTrial(dp.trial, Channels(truth), RestCheckOptions(), &stats);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.message().rfind("dp_verify.csv: not at rest: ", 0), 0u) << st.message();
  EXPECT_TRUE(Has(st.message(), "mV rms")) << st.message();
  EXPECT_TRUE(Has(st.message(), "× its noise of")) << st.message();
  // Every channel moves; the worst by far more than 10× (hundreds).
  double worst = 0.0;
  for (const RestChannelStats& s : stats) worst = std::max(worst, s.ratio);
  EXPECT_GT(worst, 10.0);
  // Gyros alone too (a helmet turning at constant attitude would fool accelerometers
  // less than gyros; both are checked).
  std::vector<std::string> gyros;
  for (const auto& g : truth.gyroscopes) gyros.push_back(g.channel);
  const Status gst = CheckRestTrial(dp.trial, gyros, RestCheckOptions());
  ASSERT_FALSE(gst.ok());
  EXPECT_TRUE(Has(gst.message(), "gyro_")) << gst.message();
  // HelmetKinematics::Create alone does not judge (tests use tiny synthetic rests);
  // ComputeKinematicsFile does, before writing anything: see the file test below.
}

// Five frames (the issue: 3.9× the error, accepted): refused with the frames found and
// needed.
TEST(RestCheckTest, ShortRestIsRefused) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(ShortCampaign(1));
  ASSERT_TRUE(campaign.ok());
  sim::SimulatedTrial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
  const Trial five = Head(rest.trial, 5);
  Trial named = five;
  named.path = "rest.csv";
  const Status st =
      CheckRestTrial(named, Channels(campaign->TrueCalibration()), RestCheckOptions());
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.message().rfind("rest.csv: only 5 frame(s) at rest; at least 100 ", 0), 0u)
      << st.message();
  EXPECT_TRUE(Has(st.message(), "0.10 σ")) << st.message();
  // 99 still refused, 100 accepted.
  EXPECT_FALSE(
      CheckRestTrial(Head(rest.trial, 99), Channels(campaign->TrueCalibration()), {})
          .ok());
  EXPECT_TRUE(
      CheckRestTrial(Head(rest.trial, 100), Channels(campaign->TrueCalibration()), {})
          .ok());
}

// No false alarm on proper rests: seeds 1–20, at the shortest accepted length (100
// frames, where the white-noise bound is loosest relative to its scatter) and at the
// campaign's 1001 frames (1 s). 23 channels × 20 seeds × 2 lengths = 920 channel-trials;
// the bound is ≥ 6σ of ρ̂ (≈ 1e-9 each), so the expected false alarms are 1e-6. The
// largest ratio seen is printed (measured: see the test output).
TEST(RestCheckTest, ProperRestsPassOnSeeds1To20) {
  int alarms = 0;
  double largest[2] = {0.0, 0.0};
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(ShortCampaign(seed));
    ASSERT_TRUE(campaign.ok());
    const sim::SimulatedTrial rest =
        campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
    ASSERT_GE(rest.trial.frames(), 1000u);  // 1 s at 1 kHz
    const std::vector<std::string> channels = Channels(campaign->TrueCalibration());
    for (int l = 0; l < 2; ++l) {
      const Trial t = l == 0 ? Head(rest.trial, 100) : rest.trial;
      std::vector<RestChannelStats> stats;
      const Status st = CheckRestTrial(t, channels, RestCheckOptions(), &stats);
      if (!st.ok()) {
        ++alarms;
        ADD_FAILURE() << "seed " << seed << ": " << st.message();
      }
      for (const RestChannelStats& s : stats) largest[l] = std::max(largest[l], s.ratio);
    }
  }
  std::printf(
      "false alarms %d of 40 trials; largest ratio %.3f at 100 frames (limit %.3f), "
      "%.3f at 1000 (limit %.3f)\n",
      alarms, largest[0], RestCheckOptions().MaxRatio(100), largest[1],
      RestCheckOptions().MaxRatio(1000));
  EXPECT_EQ(alarms, 0);
}

// Spikes are neither motion nor noise: a rest trial with 1 % of its accelerometer
// samples spiked by ±0.5 V (≈ 1000 σ) passes the check (its two plain spreads rise
// alike: a spiked channel's std and frame-to-frame spread agree), and the noise σ given
// to the consumers (noise_v, the rest-noise estimator) is the simulator's truth,
// sqrt(σ² + q²/12), to 4 sampling σ of that estimator (sqrt(1/(2N)) = 2.2 % at
// N = 1001: 9 %) for every channel, spiked or not.
TEST(RestCheckTest, SpikesAreNeitherMotionNorNoise) {
  sim::CampaignOptions options = ShortCampaign(3);
  options.noise.acc_spike_fraction = 0.01;
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  const sim::SimulatedTrial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
  const Calibration truth = campaign->TrueCalibration();
  std::vector<RestChannelStats> stats;
  const Status st =
      CheckRestTrial(rest.trial, Channels(truth), RestCheckOptions(), &stats);
  ASSERT_TRUE(st.ok()) << st.message();
  const double q = options.noise.AdcStepV() / std::sqrt(12.0);
  const double tolerance = 4.0 * std::sqrt(1.0 / (2.0 * rest.trial.frames()));
  size_t spiked = 0;
  for (const RestChannelStats& s : stats) {
    const bool gyro = s.channel.rfind("gyro_", 0) == 0;
    const double sigma =
        std::hypot(gyro ? options.noise.gyro_noise_v : options.noise.acc_noise_v, q);
    EXPECT_NEAR(s.noise_v / sigma, 1.0, tolerance) << s.channel;
    if (s.difference_v > 10.0 * sigma) {
      ++spiked;
      EXPECT_NEAR(s.ratio, 1.0, 0.1) << s.channel;  // spikes raise both spreads alike
    }
  }
  // 1 % of 1001 samples: ~10 spikes per accelerometer; every one of the 20 is spiked.
  EXPECT_EQ(spiked, truth.accelerometers.size());
}

// Noise-free and quantised rests: nothing divides by zero; a channel that never moves
// (or moves by one ADC step once) is at rest, a perfectly smooth ramp (σ_d = 0 exactly
// but a std) is not.
TEST(RestCheckTest, NoiseFreeAndQuantisedRests) {
  sim::CampaignOptions options = ShortCampaign(1);
  options.noise = sim::NoiseOptions::NoiseFree();
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  const sim::SimulatedTrial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
  const std::vector<std::string> channels = Channels(campaign->TrueCalibration());
  std::vector<RestChannelStats> stats;
  ASSERT_TRUE(CheckRestTrial(rest.trial, channels, RestCheckOptions(), &stats).ok());
  for (const RestChannelStats& s : stats)
    EXPECT_TRUE(std::isfinite(s.ratio)) << s.channel;

  const double q = 5.0 / 65536.0;  // a 16-bit step over 5 V
  Trial t;
  t.path = "rest.csv";
  std::vector<double> time(200), one_step(200, 2.5), ramp(200);
  for (size_t f = 0; f < 200; ++f) {
    time[f] = 1e-3 * f;
    if (f >= 120) one_step[f] = 2.5 + q;  // a drift of one code, once
    ramp[f] = 2.5 + 1e-4 * f;             // 0.1 mV per frame, no noise: moving
  }
  t.SetColumn("t", time);
  t.SetColumn("acc_1", one_step);
  t.SetColumn("acc_2", std::vector<double>(200, 2.5));
  t.SetColumn("acc_3", ramp);
  t.sample_rate_hz = 1000.0;
  ASSERT_TRUE(CheckRestTrial(t, {"acc_1", "acc_2"}, RestCheckOptions(), &stats).ok());
  EXPECT_EQ(stats[1].ratio, 0.0);  // never varies
  const Status st = CheckRestTrial(t, {"acc_1", "acc_2", "acc_3"}, RestCheckOptions());
  ASSERT_FALSE(st.ok());
  EXPECT_TRUE(Has(st.message(), "not at rest: acc_3 varies 5.77 mV rms")) << st.message();
}

// On files: `kinematics --rest=dp_verify.csv` and a 5-frame rest are refused by
// ComputeKinematicsFile before anything is written; the proper rest works.
TEST(RestCheckTest, KinematicsFileRefusesBadRestsAndWritesNothing) {
  const std::string dir =
      ::testing::TempDir() + "/kin_rest_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str()), 0);
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(ShortCampaign(2));
  ASSERT_TRUE(campaign.ok());
  const sim::SimulatedTrial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
  const sim::SimulatedTrial dp =
      campaign->Simulate(campaign->FindTrial(0, "dp_verify.csv"));
  ASSERT_TRUE(WriteTrialCsv(dir + "/rest.csv", rest.trial).ok());
  ASSERT_TRUE(WriteTrialCsv(dir + "/rest5.csv", Head(rest.trial, 5)).ok());
  ASSERT_TRUE(WriteTrialCsv(dir + "/dp_verify.csv", dp.trial).ok());
  const Calibration truth = campaign->TrueCalibration();
  const Eigen::Vector3d up(0, 0, -1);
  const std::string out = dir + "/K.csv";
  Status st = ComputeKinematicsFile(truth, dir + "/dp_verify.csv", up,
                                    dir + "/dp_verify.csv", out, nullptr);
  ASSERT_FALSE(st.ok());
  EXPECT_TRUE(Has(st.message(), "dp_verify.csv: not at rest")) << st.message();
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
  st = ComputeKinematicsFile(truth, dir + "/rest5.csv", up, dir + "/dp_verify.csv", out,
                             nullptr);
  ASSERT_FALSE(st.ok());
  EXPECT_TRUE(Has(st.message(), "rest5.csv: only 5 frame(s)")) << st.message();
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
  st = ComputeKinematicsFile(truth, dir + "/rest.csv", up, dir + "/dp_verify.csv", out,
                             nullptr);
  EXPECT_TRUE(st.ok()) << st.message();
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace shct
