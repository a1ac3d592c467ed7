// The cross-channel modes of the rig calibrations (issue 18; core/calibration.h
// CalibrationMode, rig/rig_regression.h AddRigBudget) against the simulator's truth.
// A stated rig parameter (a joint point, the mount, an encoder zero, g₀, the clock) is
// ONE error shared by every channel a rig procedure calibrates: the kinematics' σ must
// draw it once for all of them (kinematics/kinematics_ml.h, (b)). Checked where it
// matters: |a₀ − g| at an impact's peak (the positions' common shift, through ω̇ × δr,
// would average out over 20 channels if drawn per channel: σ too small) and |ω| at its
// peak (a rig rotation turns the three gyros together and leaves |ω| unchanged: drawn
// per gyro, σ too large). One sample per seed: the calibration's error is common to
// every frame and impact of a campaign.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cluster/cluster.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics_ml.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ZStatistics;

constexpr double kPi = 3.14159265358979323846;

// The DP calibration and gyro calibration of one short campaign (dp_static, dp_dynamic
// only), merged, with its rest and impact trials simulated in memory.
struct Seed {
  Calibration helmet;
  Trial rest;
  Eigen::Vector3d gravity_in_helmet;
  sim::SimulatedTrial impact;
};

// The rig description's σ ×`k` of their default (joint axes, points, encoder zeros,
// mount rotation and origin), g₀ and the clock at theirs; no encoder quantisation (its
// dither component is per channel and not what this test is about; left out it saves
// the draws).
Seed Calibrate(uint64_t seed, double k) {
  sim::CampaignOptions o = testing_util::ShortCampaign(0.15, seed);
  o.impact_trials = 1;
  o.noise.rig_axis_std_deg *= k;
  o.noise.rig_point_std_mm *= k;
  o.noise.rig_zero_std_deg *= k;
  o.noise.rig_mount_rotation_std_deg *= k;
  o.noise.rig_mount_origin_std_mm *= k;
  o.noise.encoder_resolution_deg = 0.0;
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
  EXPECT_TRUE(campaign.ok()) << campaign.status().message();
  const std::string dir = ::testing::TempDir() + "/shct_rig_modes_" +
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
    EXPECT_TRUE(WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial).ok());
    session.trials.push_back(entry);
  }
  DpOptions dpo;
  dpo.budget.resolution_draws = 0;
  StatusOr<DpResult> dp = CalibrateDp(session, dpo, nullptr);
  EXPECT_TRUE(dp.ok()) << dp.status().message();
  GyroOptions go;
  go.budget.resolution_draws = 0;
  StatusOr<GyroResult> gyro = CalibrateGyro(session, go, nullptr);
  EXPECT_TRUE(gyro.ok()) << gyro.status().message();
  std::filesystem::remove_all(dir);
  StatusOr<Calibration> merged = MergeClusters(dp->calibration, gyro->calibration);
  EXPECT_TRUE(merged.ok()) << merged.status().message();
  Seed out;
  out.helmet = *merged;
  const sim::PlannedTrial rest = campaign->FindTrial(0, "rest.csv");
  out.rest = campaign->Simulate(rest).trial;
  out.gravity_in_helmet = rest.entry.gravity_in_helmet;
  // The impact noise-free: its error is then the calibration's alone (the rest trial's
  // noise included: the offsets' error), against the σ's calibration part.
  sim::NoiseOptions none = sim::NoiseOptions::NoiseFree();
  none.adc_bits = 0;
  out.impact = campaign->Simulate(campaign->FindTrial(0, "impact_1.csv"), none);
  return out;
}

// The error and σ of |a₀ − g| at the frame of the largest true |a₀ − g|, and of |ω| at
// the frame of the largest true |ω| of the noise-free impact: the norm's σ² = uᵀ C u,
// u the unit true vector, C the frame's calibration part (SigmaParts: the calibration's
// parameters with their modes, and the rest offsets' error).
struct NormErrors {
  double a_error = 0, a_sigma = 0, w_error = 0, w_sigma = 0;
};
NormErrors AtThePeaks(const Seed& s, const Calibration& helmet, KinematicsMethod method) {
  KinematicsEstimatorOptions eo;
  eo.method = method;
  StatusOr<KinematicsEstimator> est =
      KinematicsEstimator::Create(helmet, s.rest, s.gravity_in_helmet, eo);
  EXPECT_TRUE(est.ok()) << est.status().message();
  const Trial& t = s.impact.trial;
  const KinematicsSeries& truth = s.impact.truth_kinematics;
  size_t fa = 0, fw = 0;
  for (size_t f = 0; f < truth.size(); ++f) {
    if (truth[f].a.norm() > truth[fa].a.norm()) fa = f;
    if (truth[f].w.norm() > truth[fw].w.norm()) fw = f;
  }
  NormErrors out;
  KinematicsWorkspace ws;
  for (const auto& [frame, is_a] : {std::pair<size_t, bool>{fa, true}, {fw, false}}) {
    std::vector<double> av, gv;
    for (const std::string& c : est->pinv().accelerometer_channels())
      av.push_back(t.Column(c)[frame]);
    for (const std::string& c : est->pinv().gyroscope_channels())
      gv.push_back(t.Column(c)[frame]);
    KinematicsLinearisation lin;
    const KinematicsSample k =
        est->Apply(t.Column("t")[frame], av.data(), gv.data(), &ws, &lin);
    const KinematicsEstimator::SigmaPartsResult parts =
        est->SigmaParts(k, lin, std::nullopt);
    const KinematicsCovariance& C = parts.calibration;
    const int at = is_a ? 3 : 6;
    const Eigen::Vector3d x = is_a ? k.a : k.w,
                          x0 = is_a ? truth[frame].a : truth[frame].w;
    const Eigen::Vector3d u = x0.normalized();
    const double sigma = std::sqrt(u.dot(C.block<3, 3>(at, at) * u));
    (is_a ? out.a_error : out.w_error) = x.norm() - x0.norm();
    (is_a ? out.a_sigma : out.w_sigma) = sigma;
  }
  return out;
}

void ExpectHonest(const char* what, const ZStatistics& z) {
  std::printf("%s: %s\n", what, z.Text().c_str());
  EXPECT_TRUE(z.InBand(1e-3)) << what << ": " << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << what << ": " << z.Text();
}

// Without modes the per-channel std is drawn channel by channel (what `kinematics` did
// before): the same calibration otherwise.
Calibration WithoutModes(Calibration c) {
  c.modes.clear();
  return c;
}

TEST(RigModes, ImpactPeakNormsAreHonestOverSeeds) {
  // 20 seeds (duration_scale 0.15), the rig description's σ 6× their default (lengths
  // 0.3 mm, angles 0.03°: the common shift of the positions then dominates |a|'s
  // calibration part at an impact's peak, the mount's turn of the gyros their axes').
  // Per seed one |a| and one |ω| (ML estimator), each error against the simulator's
  // truth over its σ; the χ² band both sides at p = 1e-3, failing at σ ×3 and ÷3.
  // Without the modes (each channel's std drawn alone, what `kinematics` did before)
  // |a|'s σ is too small (the shift averages out over 20 channels) and |ω|'s too large
  // (the mount rotation and encoder zeros turn the three gyros together: no change of
  // |ω|).
  ZStatistics za, zw, za_without, zw_without;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const Seed s = Calibrate(1900 + seed, 6.0);
    ASSERT_FALSE(s.helmet.modes.empty());
    const NormErrors with = AtThePeaks(s, s.helmet, KinematicsMethod::kMl);
    const NormErrors without =
        AtThePeaks(s, WithoutModes(s.helmet), KinematicsMethod::kMl);
    za.Add(with.a_error, with.a_sigma);
    zw.Add(with.w_error, with.w_sigma);
    za_without.Add(without.a_error, without.a_sigma);
    zw_without.Add(without.w_error, without.w_sigma);
  }
  ExpectHonest("|a| at the impact's peak", za);
  ExpectHonest("|w| at the impact's peak", zw);
  // The same calibrations drawn per channel: out of the band (the defect fixed here).
  std::printf("without modes: |a| %s; |w| %s\n", za_without.Text().c_str(),
              zw_without.Text().c_str());
  EXPECT_FALSE(za_without.InBand(1e-3));
  EXPECT_FALSE(zw_without.InBand(1e-3));
}

TEST(RigModes, ModesAndIndependentPartHoldEveryStd) {
  // Rule (kinematics/kinematics_ml.h CalibrationUncertainty): block + Σ_m d dᵀ holds
  // each std's variance, on every channel of a merged DP + gyro calibration; and the
  // DP rig's mount rotation moves the accelerometers and the gyros as ONE mode.
  const Seed s = Calibrate(1950, 1.0);
  StatusOr<CalibrationUncertainty> u = CalibrationUncertainty::FromCalibration(s.helmet);
  ASSERT_TRUE(u.ok()) << u.status().message();
  EXPECT_TRUE(u->missing.empty());
  const auto rad2 = [](double deg) { return std::pow(deg * kPi / 180.0, 2); };
  for (size_t i = 0; i < s.helmet.accelerometers.size(); ++i) {
    const AccelerometerCalibration& a = s.helmet.accelerometers[i];
    ASSERT_TRUE(a.std && a.std->position_mm);
    Eigen::Matrix<double, 7, 1> total = u->acc[i].diagonal();
    for (const auto& m : u->modes) total += m.acc[i].cwiseAbs2();
    EXPECT_NEAR(total[0], std::pow(a.std->sensitivity, 2), 1e-9 * total[0]) << a.channel;
    EXPECT_NEAR(total.segment<3>(1).sum(), rad2(a.std->axis_deg),
                1e-3 * rad2(a.std->axis_deg))
        << a.channel;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(total[4 + k], std::pow((*a.std->position_mm)[k], 2),
                  1e-9 * total[4 + k])
          << a.channel << " r" << k;
  }
  for (size_t j = 0; j < s.helmet.gyroscopes.size(); ++j) {
    const GyroscopeCalibration& g = s.helmet.gyroscopes[j];
    Eigen::Vector4d total = u->gyro[j].diagonal();
    for (const auto& m : u->modes) total += m.gyro[j].cwiseAbs2();
    EXPECT_NEAR(total[0], std::pow(g.std->sensitivity, 2), 1e-9 * total[0]) << g.channel;
    EXPECT_NEAR(total.segment<3>(1).sum(), rad2(g.std->axis_deg),
                1e-3 * rad2(g.std->axis_deg))
        << g.channel;
  }
  // No mode lists a channel it does not move at all, and none is empty
  // (rig/rig_regression.h AddRigBudget).
  for (const CalibrationMode& m : s.helmet.modes) {
    EXPECT_FALSE(m.channels.empty()) << m.name;
    for (const auto& [channel, d] : m.channels)
      EXPECT_TRUE(d.sensitivity != 0.0 || d.offset != 0.0 || !d.axis.isZero(0.0) ||
                  !d.position_mm.isZero(0.0))
          << m.name << ": " << channel;
  }
  // One mode of the DP rig's mount rotation about x lists all 20 + 3 channels.
  const CalibrationMode* rot = nullptr;
  for (const CalibrationMode& m : s.helmet.modes)
    if (m.name.find("mount rotation x") != std::string::npos) rot = &m;
  ASSERT_NE(rot, nullptr);
  EXPECT_EQ(rot->component, "rig_geometry");
  EXPECT_EQ(rot->channels.size(),
            s.helmet.accelerometers.size() + s.helmet.gyroscopes.size());
}

}  // namespace
}  // namespace shct
