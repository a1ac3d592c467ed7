// calibrate-mp with the positions calibrate-so measured (issue 18), not the truth: the
// positions' error, common to every frame, propagated into S, n, O (rig/mp_calibration.h
// step 5: C_θ = C_stat + G C_r Gᵀ), and Monte Carlo confirming it.
//
// What the simulator draws (sim/options.h): each element N(0, (2 mm)²) per coordinate
// from the site centre the wand touches, each session's wand tip N(0, (0.5 mm)²) off
// its stated length; helmet.yaml and the session state both, and calibrate-so's
// std.position_mm carries them (so/so_calibration.h step 2).
//
// Independence (tests/support/consistency.h): an MP channel's S and n errors come
// mostly from its own element offset (one draw per element), but the tip and the
// marker model are one draw per campaign; as for SO, they are ≤ 6 % of a position
// coordinate's variance, so the z's of one campaign are close to independent, and 3
// campaigns are pooled. The axis z is angle / std.axis_deg (the rms angle, 2-D): its
// square has mean 1 and a variance at most that of χ²₁, so the χ²ₙ band is
// conservative for it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/uncertainty_budget.h"
#include "io/trial_csv.h"
#include "models/geometry.h"
#include "rig/mp_calibration.h"
#include "sim/campaign.h"
#include "so/so_calibration.h"
#include "tests/support/consistency.h"

namespace shct {
namespace {

using testing_util::ZStatistics;

class ScopedDir {
 public:
  explicit ScopedDir(const std::string& name)
      : path_(::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid())) {
    std::system(("rm -rf " + path_ + " && mkdir -p " + path_).c_str());
  }
  ~ScopedDir() { std::system(("rm -rf " + path_).c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

TEST(MpPositionBudget, SensitivityAndAxisSigmaAreHonestWithSoPositions) {
  ScopedDir dir("mp_budget");
  ZStatistics z_s, z_axis, z_s_stat_only;
  for (uint64_t seed : {41, 42, 43}) {
    sim::CampaignOptions o;
    o.seed = seed;
    o.duration_scale = 0.25;  // SO 1 s / 12 s, MP 3 s per mounting
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
    ASSERT_TRUE(campaign.ok()) << campaign.status().message();
    SessionManifest session = campaign->Manifest(0);
    session.path = dir.path() + "/session.yaml";
    session.helmet_description.path = dir.path() + "/helmet.yaml";
    std::vector<TrialEntry> kept;
    for (const sim::PlannedTrial& planned : campaign->Plan(0)) {
      const TrialKind k = planned.entry.kind;
      if (k != TrialKind::kSoReference && k != TrialKind::kSoWand &&
          k != TrialKind::kSoMotion && k != TrialKind::kMp)
        continue;
      TrialEntry entry;
      for (const TrialEntry& e : session.trials)
        if (e.file == planned.entry.file) entry = e;  // with its rig attached
      entry.file_path = dir.path() + "/" + entry.file;
      const Status w = WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial);
      ASSERT_TRUE(w.ok()) << w.message();
      kept.push_back(entry);
    }
    session.trials = kept;
    StatusOr<SoResult> so = CalibrateSo(session, SoOptions(), nullptr);
    ASSERT_TRUE(so.ok()) << so.status().message();
    StatusOr<MpResult> mp = CalibrateMp(session, so->calibration, MpOptions(), nullptr);
    ASSERT_TRUE(mp.ok()) << mp.status().message();
    const std::vector<ChannelBudget> budgets =
        BudgetFromJson(mp->calibration.provenance["uncertainty_budget"]);
    for (const sim::AccelerometerTruth& t : campaign->helmet().accelerometers) {
      const AccelerometerCalibration* a = mp->calibration.FindAccelerometer(t.channel);
      ASSERT_NE(a, nullptr);
      ASSERT_TRUE(a->std.has_value());
      const ChannelBudget* b = nullptr;
      for (const ChannelBudget& x : budgets)
        if (x.channel == t.channel) b = &x;
      ASSERT_NE(b, nullptr);
      const QuantityBudget* qs = b->Find(budget::kSensitivity);
      const QuantityBudget* qa = b->Find(budget::kAxisDeg);
      ASSERT_TRUE(qs && qa);
      // The reported std is the budget's total (exactly: both maps are linear in Σ).
      EXPECT_NEAR(qs->Sigma(), a->std->sensitivity, 1e-9 * a->std->sensitivity);
      EXPECT_NEAR(qa->Sigma(), a->std->axis_deg, 1e-9 * a->std->axis_deg);
      // The positions dominate (~0.3 % for 2 mm, against ~0.06 % statistical).
      EXPECT_GT(qs->Of(budget::kSoPositions), qs->Of(budget::kStatistical));
      // The position's budget comes along from calibrate-so.
      ASSERT_NE(b->Find(budget::kPositionMm[0]), nullptr);
      EXPECT_GT(b->Find(budget::kPositionMm[0])->Of(budget::kElementLocation), 0.0);
      const double ds = a->sensitivity - t.sensitivity;
      z_s.Add(ds, a->std->sensitivity);
      z_s_stat_only.Add(ds, qs->Of(budget::kStatistical));
      z_axis.Add(AngleDeg(a->axis, t.axis), a->std->axis_deg);
    }
  }
  std::printf(
      "  MP S with SO positions: %s\n  MP axis: %s\n  (S against the "
      "statistical σ alone, as before issue 18: %s)\n",
      z_s.Text().c_str(), z_axis.Text().c_str(), z_s_stat_only.Text().c_str());
  EXPECT_TRUE(z_s.InBand(1e-3)) << z_s.Text();
  EXPECT_TRUE(z_s.BandFailsWhenScaled(1e-3)) << z_s.Text();
  EXPECT_TRUE(z_axis.InBand(1e-3)) << z_axis.Text();
  EXPECT_TRUE(z_axis.BandFailsWhenScaled(1e-3)) << z_axis.Text();
  // The regression's σ alone is what the issue found too small.
  EXPECT_FALSE(z_s_stat_only.InBand(1e-3)) << z_s_stat_only.Text();
}

// G = ∂θ̂/∂r against finite differences: the same data regressed at positions moved by
// ±h along each axis (no noise: the design alone changes) change S n and O as
// InputJacobian predicts, to first order. Checked through the std: a position σ of
// σ_r per coordinate must give σ_S² = Σ_c (∂S/∂r_c)² σ_r².
TEST(MpPositionBudget, PropagationMatchesFiniteDifferencesOfTheRegression) {
  ScopedDir dir("mp_budget_fd");
  sim::CampaignOptions o;
  o.seed = 44;
  o.duration_scale = 0.25;
  o.noise = sim::NoiseOptions::NoiseFree();
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
  ASSERT_TRUE(campaign.ok());
  SessionManifest session = campaign->Manifest(0);
  session.path = dir.path() + "/session.yaml";
  std::vector<TrialEntry> kept;
  for (const sim::PlannedTrial& planned : campaign->Plan(0)) {
    if (planned.entry.kind != TrialKind::kMp) continue;
    TrialEntry entry;
    for (const TrialEntry& e : session.trials)
      if (e.file == planned.entry.file) entry = e;
    entry.file_path = dir.path() + "/" + entry.file;
    ASSERT_TRUE(WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial).ok());
    kept.push_back(entry);
  }
  session.trials = kept;
  Calibration positions = campaign->TrueCalibration();
  const double sigma_r = 1.0;  // mm, per coordinate
  for (AccelerometerCalibration& a : positions.accelerometers) {
    AccelerometerStd s;
    s.position_mm = Eigen::Vector3d::Constant(sigma_r);
    a.std = s;
  }
  StatusOr<MpResult> base = CalibrateMp(session, positions, MpOptions(), nullptr);
  ASSERT_TRUE(base.ok()) << base.status().message();
  const double h = 0.5;  // mm: small against |r| ≈ 110 mm, large against rounding
  const size_t channel = 4;
  const std::string name = positions.accelerometers[channel].channel;
  double var_s = 0.0;
  for (int c = 0; c < 3; ++c) {
    double s_pm[2];
    for (int k = 0; k < 2; ++k) {
      Calibration moved = positions;
      moved.accelerometers[channel].position_mm[c] += (k == 0 ? h : -h);
      StatusOr<MpResult> r = CalibrateMp(session, moved, MpOptions(), nullptr);
      ASSERT_TRUE(r.ok());
      s_pm[k] = r->calibration.FindAccelerometer(name)->sensitivity;
    }
    const double ds_dr = (s_pm[0] - s_pm[1]) / (2 * h);
    var_s += ds_dr * ds_dr * sigma_r * sigma_r;
  }
  const std::vector<ChannelBudget> budgets =
      BudgetFromJson(base->calibration.provenance["uncertainty_budget"]);
  double predicted = -1.0;
  for (const ChannelBudget& b : budgets)
    if (b.channel == name)
      predicted = b.Find(budget::kSensitivity)->Of(budget::kSoPositions);
  // First order in h/|r| and δS/S: agreement to a few % (noise-free data).
  EXPECT_NEAR(predicted, std::sqrt(var_s), 0.03 * std::sqrt(var_s));
  std::printf("  σ_S from positions: predicted %.4g, finite differences %.4g V/(mm/s²)\n",
              predicted, std::sqrt(var_s));
}

}  // namespace
}  // namespace shct
