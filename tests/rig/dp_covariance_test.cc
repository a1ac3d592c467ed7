// calibrate-dp's per-channel covariance (issue 18, rig/dp_calibration.h step 6) where
// the impact σ uses it: the voltage error of each accelerometer at an impact-like frame.
// DP fits the positions at the static S n, so a position error absorbs part of the
// static error (dr = −A⁺F dp): the channel's S, axis and position errors are
// correlated. Drawn as independent (each from its std, what `kinematics` and `impact`
// did before the covariance.channels blocks), the σ of what they move together at an
// impact (HIC, peak |a|, peak |ω̇|) came out 5–13 % too large (benchmarks/README.md).
// Checked here channel by channel against the truth, with the power the issue asks
// (σ ×3, ÷3); a 5–13 % σ is beyond a few seconds' statistics (the benchmark sees it).
//
// Witness: the simulator's true S, n, r (sim::TrueCalibration). At a frame of specific
// force f = a + W r (a = a₀ − g, W = [ω̇]× + [ω]×², the kinematics drawn here: |a| ~
// 100 g, |ω̇| ~ 5 krad/s², |ω| ~ 20 rad/s in random directions), with the offset
// re-measured on a rest of specific force f_rest (as the kinematics do), the channel's
// voltage error is e = Ŝ n̂ᵀ(f(r̂) − f_rest) − S nᵀ(f(r) − f_rest) (exact), and its
// predicted σ² = j C jᵀ + Σₘ (j dₘ)², j = ∂e/∂(S, n, r) and C, dₘ what `kinematics`
// and `impact` draw from (kinematics/kinematics_ml.h CalibrationUncertainty). One frame
// per channel and seed: the channels' errors are independent but for the rig modes
// (small at the default rig σ: ≲ 5 % of each variance).
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "io/trial_csv.h"
#include "kinematics/kinematics_ml.h"
#include "models/geometry.h"
#include "rig/dp_calibration.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ZStatistics;

Eigen::Matrix3d Skew3(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  return Eigen::Vector3d(z(rng), z(rng), z(rng)).normalized();
}

// Adds every accelerometer of `estimate` (against `truth`) at one impact-like frame.
void AddChannels(const Calibration& estimate,
                 const Calibration& truth,
                 std::mt19937_64& rng,
                 ZStatistics* z) {
  StatusOr<CalibrationUncertainty> u = CalibrationUncertainty::FromCalibration(estimate);
  ASSERT_TRUE(u.ok()) << u.status().message();
  ASSERT_TRUE(u->missing.empty());
  const Eigen::Vector3d f_rest(0.0, 0.0, estimate.gravity_mm_s2);  // upright rest
  for (size_t i = 0; i < estimate.accelerometers.size(); ++i) {
    const AccelerometerCalibration& a = estimate.accelerometers[i];
    const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
    ASSERT_NE(t, nullptr);
    const Eigen::Vector3d acc = 100.0 * 9806.65 * RandomUnit(rng);
    const Eigen::Vector3d wdot = 5000.0 * RandomUnit(rng), w = 20.0 * RandomUnit(rng);
    const Eigen::Matrix3d W = Skew3(wdot) + Skew3(w) * Skew3(w);
    const Eigen::Vector3d n = a.axis.normalized();
    const Eigen::Vector3d df = acc + W * a.position_mm - f_rest;
    const double e =
        a.sensitivity * n.dot(df) -
        t->sensitivity * t->axis.normalized().dot(acc + W * t->position_mm - f_rest);
    Eigen::Matrix<double, 1, 7> j;
    j(0) = n.dot(df);
    j.segment<3>(1) = a.sensitivity * df.transpose();
    j.segment<3>(4) = a.sensitivity * n.transpose() * W;
    double var = (j * u->acc[i] * j.transpose())(0, 0);
    for (const CalibrationUncertainty::Mode& m : u->modes) {
      const double d = j.dot(m.acc[i]);
      var += d * d;
    }
    z->Add(e, std::sqrt(var));
  }
}

TEST(DpCovariance, ImpactVoltageErrorsAreHonestWithTheChannelBlocks) {
  // 8 short campaigns (duration_scale 0.15) × 20 accelerometers = 160 samples: the
  // χ² band both sides at p = 1e-3 (mean z² within ≈ [0.69, 1.38]); fails at σ ×3
  // and ÷3. The same calibrations with the blocks removed (S, axis and position drawn
  // independently from the std) print their mean z² for comparison.
  ZStatistics with, without;
  std::mt19937_64 rng(18);
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    // Only the two DP trials, written to a temp folder (as rig_modes_test).
    StatusOr<sim::Campaign> campaign =
        sim::Campaign::Create(testing_util::ShortCampaign(0.15, 2100 + seed));
    ASSERT_TRUE(campaign.ok()) << campaign.status().message();
    const std::string dir = ::testing::TempDir() + "/shct_dp_covariance_" +
                            std::to_string(::getpid()) + "_" + std::to_string(seed);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    SessionManifest session = campaign->Manifest(0);
    session.path = dir + "/session.yaml";
    session.trials.clear();
    for (const char* file : {"dp_static.csv", "dp_dynamic.csv"}) {
      const sim::PlannedTrial planned = campaign->FindTrial(0, file);
      TrialEntry entry = planned.entry;
      entry.file_path = dir + "/" + entry.file;
      ASSERT_TRUE(WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial).ok());
      session.trials.push_back(entry);
    }
    DpOptions o;
    o.budget.resolution_draws = 0;  // the dither's component: independent, not tested
    StatusOr<DpResult> dp = CalibrateDp(session, o, nullptr);
    std::filesystem::remove_all(dir);
    ASSERT_TRUE(dp.ok()) << dp.status().message();
    const Calibration& c = dp->calibration;
    ASSERT_TRUE(c.covariance.is_object() && c.covariance.contains("channels"));
    const Calibration truth = campaign->TrueCalibration();
    std::mt19937_64 same = rng;
    AddChannels(c, truth, rng, &with);
    Calibration no_blocks = c;
    no_blocks.covariance.erase("channels");
    AddChannels(no_blocks, truth, same, &without);
  }
  std::printf("with the blocks: %s\nwithout: %s\n", with.Text().c_str(),
              without.Text().c_str());
  EXPECT_TRUE(with.InBand(1e-3)) << with.Text();
  EXPECT_TRUE(with.BandFailsWhenScaled(1e-3)) << with.Text();
}

}  // namespace
}  // namespace shct
