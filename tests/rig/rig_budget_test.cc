// The rig description's part of the uncertainty budget (issue 18; rig/rig_regression.h
// AddRigBudget) against the simulator's truth: the simulator draws the rigs, g₀ and
// the clock within the σ its files state (sim/campaign.h "Rig descriptions"), so over
// seeds the errors of calibrate-gyro, -dp and -mp divided by their reported σ must be
// N(0, 1): Σ z² in the χ² band from both sides, and out of it when σ is ×3 or ÷3
// (tests/support/consistency.h). Errors common to the channels of one campaign (a rig
// or clock error) are one draw per seed, so where they dominate one channel per seed
// is used.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "core/uncertainty_budget.h"
#include "io/trial_csv.h"
#include "models/geometry.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "rig/rig_regression.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ZStatistics;

// A session of only the trials `files` of `options`' campaign (the manifest in memory,
// the trial files in a fresh folder): faster than the whole campaign.
struct Partial {
  std::shared_ptr<const std::string> dir;
  SessionManifest session;
  Calibration truth;
};
Partial SimulateOnly(const sim::CampaignOptions& options,
                     const std::vector<std::string>& files,
                     const std::string& name) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  EXPECT_TRUE(campaign.ok()) << campaign.status().message();
  const std::string dir = ::testing::TempDir() + "/shct_rig_budget_" + name + "_" +
                          std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Partial out;
  out.dir =
      std::shared_ptr<const std::string>(new std::string(dir), [](const std::string* d) {
        std::error_code ignored;
        std::filesystem::remove_all(*d, ignored);
        delete d;
      });
  out.truth = campaign->TrueCalibration();
  out.session = campaign->Manifest(0);
  out.session.path = dir + "/session.yaml";
  out.session.trials.clear();
  for (const std::string& file : files) {
    const sim::PlannedTrial planned = campaign->FindTrial(0, file);
    TrialEntry entry = planned.entry;
    entry.file_path = dir + "/" + entry.file;
    EXPECT_TRUE(WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial).ok());
    out.session.trials.push_back(entry);
  }
  return out;
}

// The truth's accelerometer positions as a "positions" calibration for MP (no std).
Calibration TruePositions(const Calibration& truth) {
  Calibration c = truth;
  for (AccelerometerCalibration& a : c.accelerometers) a.std.reset();
  c.gyroscopes.clear();
  return c;
}

// The stated σ of every rig parameter, g₀ and the clock multiplied by `k` (and the
// errors drawn with them).
sim::CampaignOptions ScaledRigSigma(sim::CampaignOptions o, double k) {
  o.noise.rig_axis_std_deg *= k;
  o.noise.rig_point_std_mm = k * sim::kRigLengthStdMm;
  o.noise.rig_zero_std_deg *= k;
  o.noise.rig_mount_rotation_std_deg *= k;
  o.noise.rig_mount_origin_std_mm = k * sim::kRigLengthStdMm;
  o.noise.gravity_std_mm_s2 *= k;
  o.noise.sample_rate_std_ppm *= k;
  return o;
}

double Component(const Calibration& c,
                 const std::string& channel,
                 const char* quantity,
                 const char* component) {
  for (const ChannelBudget& b : BudgetFromJson(c.provenance["uncertainty_budget"]))
    if (b.channel == channel)
      if (const QuantityBudget* q = b.Find(quantity)) return q->Of(component);
  return 0.0;
}

void ExpectHonest(const char* what, const ZStatistics& z) {
  std::printf("%s: %s\n", what, z.Text().c_str());
  EXPECT_TRUE(z.InBand(1e-3)) << what << ": " << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << what << ": " << z.Text();
}

TEST(RigBudget, GyroSensitivityIsHonestOverSeeds) {
  // The default noise and rig errors, the 4 s dp_dynamic trial of the duration floor;
  // 8 seeds × 3 gyros. Its S σ is the regression's (≈ 50 ppm here) with the time base
  // (2 ppm) and the quantisation (≲ 6 ppm) in it.
  ZStatistics z;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const Partial p = SimulateOnly(testing_util::ShortCampaign(0.25, 1800 + seed),
                                   {"dp_dynamic.csv"}, "gyro");
    StatusOr<GyroResult> g = CalibrateGyro(p.session, GyroOptions(), nullptr);
    ASSERT_TRUE(g.ok()) << g.status().message();
    for (const GyroscopeCalibration& c : g->calibration.gyroscopes) {
      const GyroscopeCalibration* t = p.truth.FindGyroscope(c.channel);
      ASSERT_TRUE(t && c.std);
      z.Add(c.sensitivity - t->sensitivity, c.std->sensitivity);
      EXPECT_GT(Component(g->calibration, c.channel, budget::kSensitivity,
                          budget::kEncoderResolution),
                0.0);
      EXPECT_GT(
          Component(g->calibration, c.channel, budget::kSensitivity, budget::kTimeBase),
          0.0);
    }
  }
  ExpectHonest("gyro S", z);
}

TEST(RigBudget, DpSensitivityAxisAndPositionsAreHonestOverSeeds) {
  // Default noise and rig errors, duration_scale 0.25; 2 seeds × 20 channels (S),
  // × 60 coordinates (positions). The rig's part is a fraction of the statistical σ
  // here, so the channels are nearly independent.
  ZStatistics zs, zr, zn;
  for (uint64_t seed = 1; seed <= 2; ++seed) {
    const Partial p = SimulateOnly(testing_util::ShortCampaign(0.25, 1810 + seed),
                                   {"dp_static.csv", "dp_dynamic.csv"}, "dp");
    StatusOr<DpResult> dp = CalibrateDp(p.session, DpOptions(), nullptr);
    ASSERT_TRUE(dp.ok()) << dp.status().message();
    for (const AccelerometerCalibration& a : dp->calibration.accelerometers) {
      const AccelerometerCalibration* t = p.truth.FindAccelerometer(a.channel);
      ASSERT_TRUE(t && a.std && a.std->position_mm);
      zs.Add(a.sensitivity - t->sensitivity, a.std->sensitivity);
      zn.Add(AngleBetweenDeg(a.axis, t->axis), a.std->axis_deg);
      for (int k = 0; k < 3; ++k)
        zr.Add(a.position_mm[k] - t->position_mm[k], (*a.std->position_mm)[k]);
      EXPECT_GT(
          Component(dp->calibration, a.channel, budget::kAxisDeg, budget::kEncoderZero),
          0.0);
      EXPECT_GT(Component(dp->calibration, a.channel, budget::kPositionMm[0],
                          budget::kRigGeometry),
                0.0);
    }
  }
  ExpectHonest("DP S", zs);
  ExpectHonest("DP axis", zn);
  ExpectHonest("DP position", zr);
}

TEST(RigBudget, MpSensitivityAndAxisAreHonestOverSeeds) {
  // Default noise and rig errors, the true positions (the SO positions' part is
  // so_positions, not this test's); 2 seeds × 20 channels.
  ZStatistics zs, zn;
  for (uint64_t seed = 1; seed <= 2; ++seed) {
    const Partial p = SimulateOnly(testing_util::ShortCampaign(0.25, 1820 + seed),
                                   {"mp_x.csv", "mp_y.csv"}, "mp");
    StatusOr<MpResult> mp =
        CalibrateMp(p.session, TruePositions(p.truth), MpOptions(), nullptr);
    ASSERT_TRUE(mp.ok()) << mp.status().message();
    for (const AccelerometerCalibration& a : mp->calibration.accelerometers) {
      const AccelerometerCalibration* t = p.truth.FindAccelerometer(a.channel);
      ASSERT_TRUE(t && a.std);
      zs.Add(a.sensitivity - t->sensitivity, a.std->sensitivity);
      zn.Add(AngleBetweenDeg(a.axis, t->axis), a.std->axis_deg);
      EXPECT_GT(
          Component(mp->calibration, a.channel, budget::kSensitivity, budget::kGravity),
          0.0);
    }
  }
  ExpectHonest("MP S", zs);
  ExpectHonest("MP axis", zn);
}

TEST(RigBudget, LargeStatedRigSigmaDominatesAndIsHonest) {
  // Every stated rig σ ×40 (axes, zeros, mount 0.2°, points and origin 2 mm, g₀ 20
  // mm/s²) and the clock ×200 (400 ppm), the errors drawn with them: the rig's
  // components dominate. Per seed the rig errors are common to the channels, so one
  // gyro per seed (S: the clock; axis: the geometry and zeros), 20 seeds of the
  // dp_dynamic trial; and the three coordinates of one DP channel per seed (the
  // origin's and points' errors per coordinate are independent draws), 7 seeds.
  auto large = [](uint64_t seed) {
    sim::CampaignOptions o =
        ScaledRigSigma(testing_util::ShortCampaign(0.25, seed), 40.0);
    o.noise.sample_rate_std_ppm *= 5.0;
    return o;
  };
  ZStatistics zgs, zgn, zr;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const Partial p = SimulateOnly(large(1830 + seed), {"dp_dynamic.csv"}, "large_g");
    StatusOr<GyroResult> g = CalibrateGyro(p.session, GyroOptions(), nullptr);
    ASSERT_TRUE(g.ok()) << g.status().message();
    const GyroscopeCalibration& c = g->calibration.gyroscopes[seed % 3];
    const GyroscopeCalibration* t = p.truth.FindGyroscope(c.channel);
    ASSERT_TRUE(t && c.std);
    zgs.Add(c.sensitivity - t->sensitivity, c.std->sensitivity);
    zgn.Add(AngleBetweenDeg(c.axis, t->axis), c.std->axis_deg);
    auto of = [&](const char* q, const char* comp) {
      return Component(g->calibration, c.channel, q, comp);
    };
    EXPECT_GT(of(budget::kSensitivity, budget::kTimeBase),
              of(budget::kSensitivity, budget::kStatistical));
    EXPECT_GT(std::hypot(of(budget::kAxisDeg, budget::kRigGeometry),
                         of(budget::kAxisDeg, budget::kEncoderZero)),
              of(budget::kAxisDeg, budget::kStatistical));
  }
  for (uint64_t seed = 1; seed <= 7; ++seed) {
    const Partial p =
        SimulateOnly(large(1860 + seed), {"dp_static.csv", "dp_dynamic.csv"}, "large_dp");
    StatusOr<DpResult> dp = CalibrateDp(p.session, DpOptions(), nullptr);
    ASSERT_TRUE(dp.ok()) << dp.status().message();
    const AccelerometerCalibration& a = dp->calibration.accelerometers[3 * seed % 20];
    const AccelerometerCalibration* ta = p.truth.FindAccelerometer(a.channel);
    ASSERT_TRUE(ta && a.std && a.std->position_mm);
    for (int k = 0; k < 3; ++k) {
      zr.Add(a.position_mm[k] - ta->position_mm[k], (*a.std->position_mm)[k]);
      EXPECT_GT(Component(dp->calibration, a.channel, budget::kPositionMm[k],
                          budget::kRigGeometry),
                Component(dp->calibration, a.channel, budget::kPositionMm[k],
                          budget::kStatistical));
    }
  }
  ExpectHonest("large rig σ: gyro S", zgs);
  ExpectHonest("large rig σ: gyro axis", zgn);
  ExpectHonest("large rig σ: DP position", zr);
}

TEST(RigBudget, ExactDescriptionsAddNothingButTheQuantisation) {
  // Noise-free sensors, the rig files exact (no σ stated) and unquantised encoders: the
  // budget is the statistical std alone, and the provenance says where the resolution
  // came from.
  sim::CampaignOptions o = testing_util::ShortCampaign(0.25, 1850);
  o.noise = sim::NoiseOptions::NoiseFree();
  o.noise.gyro_noise_v = 0.3e-3;
  const Partial p = SimulateOnly(o, {"dp_dynamic.csv"}, "exact");
  StatusOr<GyroResult> g = CalibrateGyro(p.session, GyroOptions(), nullptr);
  ASSERT_TRUE(g.ok()) << g.status().message();
  const nlohmann::ordered_json& prov = g->calibration.provenance;
  const nlohmann::ordered_json& joint =
      prov["rig_uncertainty"]["rigs"]["dp.yaml"]["joints"][0];
  EXPECT_EQ(joint["resolution_deg"].get<double>(), 0.0);
  EXPECT_EQ(joint["resolution_from"].get<std::string>(),
            "trial (no quantisation step seen)");
  for (const GyroscopeCalibration& c : g->calibration.gyroscopes) {
    for (const char* comp : {budget::kRigGeometry, budget::kEncoderZero,
                             budget::kEncoderResolution, budget::kTimeBase})
      EXPECT_EQ(Component(g->calibration, c.channel, budget::kSensitivity, comp), 0.0);
    EXPECT_DOUBLE_EQ(
        c.std->sensitivity,
        Component(g->calibration, c.channel, budget::kSensitivity, budget::kStatistical));
  }
}

TEST(RigBudget, EncoderResolutionFromTheColumn) {
  // A quantised column (0.01° steps, a slow swing with turning points): its step.
  std::vector<double> deg;
  for (int i = 0; i < 2000; ++i)
    deg.push_back(0.01 * std::round((3.2 + 20.0 * std::sin(0.003 * i)) / 0.01));
  EXPECT_NEAR(EncoderResolutionFromColumn(deg), 0.01, 1e-12);
  // A fast motion that never moves by one count: the grid is still found (d = 2..4).
  std::vector<double> fast;
  for (int i = 0; i < 200; ++i) fast.push_back(0.01 * (2 * i + (i % 3 == 0 ? 1 : 0)));
  EXPECT_NEAR(EncoderResolutionFromColumn(fast), 0.01, 1e-12);
  // Unquantised, still: none.
  std::vector<double> smooth;
  for (int i = 0; i < 2000; ++i) smooth.push_back(20.0 * std::sin(0.003 * i + 0.1));
  EXPECT_EQ(EncoderResolutionFromColumn(smooth), 0.0);
  EXPECT_EQ(EncoderResolutionFromColumn(std::vector<double>(100, 1.5)), 0.0);
}

}  // namespace
}  // namespace shct
