// calibrate-so's position σ (issue 18): std.position_mm is the root sum of squares of
// its budget (statistical, element_location, tip_length, marker_model; so/so_
// calibration.h step 2), and Monte Carlo over the simulator's draws confirms it.
//
// What the simulator draws (sim/options.h, sim/helmet_truth.h): every element sits
// N(0, element_offset_mm²) per coordinate from the site centre the wand touches (its
// helmet.yaml states element_location_tolerance_mm = element_offset_mm), and each
// session's wand is truly tip_mm + N(0, tip_std_mm²) long (the session states tip_mm and
// tip_std_mm). The marker model's error and the tip frames' scatter come from the
// marker noise (0.4 mm per coordinate and frame).
//
// Independence (tests/support/consistency.h): the element offsets are one draw per
// element and coordinate, but the tip error is one draw per session (common to every
// site: one wand) and the marker model's error one per session too, so the z's of one
// campaign are not independent. Each test below either makes the independent part
// dominate (the default truth: element 2 mm against tip 0.5·|ū| and ~0.03 mm, so the
// common part is ≤ 6 % of any coordinate's variance and inflates the variance of Σz² by
// at most ~25 %, well inside the band's margin) or takes one z per campaign and pools
// over seeds.
#include <glog/logging.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "core/uncertainty_budget.h"
#include "io/trial_csv.h"
#include "models/geometry.h"
#include "sim/campaign.h"
#include "so/so_calibration.h"
#include "so/so_poses.h"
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

struct SoRun {
  SoResult so;
  sim::HelmetTruth truth;
  double tip_error_mm = 0.0;  // true − stated
};

// Simulates the SO trials of a short campaign (duration_scale 0.25: so_reference and
// so_wand 1 s, so_motion 12 s at 200 Hz) and calibrates them.
SoRun RunSo(sim::CampaignOptions options, const std::string& dir) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  CHECK(campaign.ok()) << campaign.status().message();
  SessionManifest session = campaign->Manifest(0);
  session.path = dir + "/session.yaml";
  session.helmet_description.path = dir + "/helmet.yaml";
  session.trials.clear();
  for (const sim::PlannedTrial& planned : campaign->Plan(0)) {
    const TrialKind k = planned.entry.kind;
    if (k != TrialKind::kSoReference && k != TrialKind::kSoWand &&
        k != TrialKind::kSoMotion)
      continue;
    TrialEntry entry = planned.entry;
    entry.file_path = dir + "/" + entry.file;
    const Status written =
        WriteTrialCsv(entry.file_path, campaign->Simulate(planned).trial);
    CHECK(written.ok()) << written.message();
    session.trials.push_back(entry);
  }
  StatusOr<SoResult> so = CalibrateSo(session, SoOptions(), nullptr);
  CHECK(so.ok()) << so.status().message();
  return {*so, campaign->helmet(), campaign->true_tip_mm(0) - options.truth.tip_mm};
}

sim::CampaignOptions Short(uint64_t seed) {
  sim::CampaignOptions o;
  o.seed = seed;
  o.duration_scale = 0.25;
  return o;
}

// The default truth (elements 2 mm rms per axis, tip σ 0.5 mm): every channel's
// position error against the element itself, per coordinate, pooled over 4 campaigns
// (240 z's; see the file comment on independence).
TEST(SoPositionBudget, ChannelPositionSigmaIsHonestWithElementOffsetsAndTipError) {
  ScopedDir dir("so_budget_default");
  ZStatistics z;
  double budget_mismatch = 0.0;
  for (uint64_t seed : {21, 22, 23, 24}) {
    const SoRun run = RunSo(Short(seed), dir.path());
    const nlohmann::ordered_json& budget_json =
        run.so.calibration.provenance["uncertainty_budget"];
    const std::vector<ChannelBudget> budgets = BudgetFromJson(budget_json);
    ASSERT_EQ(budgets.size(), run.truth.accelerometers.size());
    for (const sim::AccelerometerTruth& t : run.truth.accelerometers) {
      const AccelerometerCalibration* a = run.so.calibration.FindAccelerometer(t.channel);
      ASSERT_NE(a, nullptr);
      ASSERT_TRUE(a->std && a->std->position_mm);
      const ChannelBudget* b = nullptr;
      for (const ChannelBudget& x : budgets)
        if (x.channel == t.channel) b = &x;
      ASSERT_NE(b, nullptr) << t.channel;
      for (int c = 0; c < 3; ++c) {
        const double sigma = (*a->std->position_mm)[c];
        z.Add(a->position_mm[c] - t.position_mm[c], sigma);
        const QuantityBudget* q = b->Find(budget::kPositionMm[c]);
        ASSERT_NE(q, nullptr);
        // The reported std is the budget's total; the stated tolerance is in it.
        budget_mismatch = std::max(budget_mismatch, std::abs(q->Sigma() - sigma));
        EXPECT_DOUBLE_EQ(q->Of(budget::kElementLocation), 2.0);
        EXPECT_GT(q->Of(budget::kStatistical), 0.0);
        EXPECT_GT(q->Of(budget::kMarkerModel), 0.0);
      }
    }
  }
  std::printf("  SO channel positions, default truth: %s\n", z.Text().c_str());
  EXPECT_LT(budget_mismatch, 1e-12);
  EXPECT_TRUE(z.InBand(1e-3)) << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << z.Text();
}

// The tip length alone dominates: elements at the site centres, tip σ 2 mm. Every
// site's error is then ≈ δd·ū_s with one δd per campaign, so one z per campaign (the
// coordinate of the site whose tip component is largest, against the site centre and
// the channel's reported σ), pooled over 24 seeds.
TEST(SoPositionBudget, TipLengthComponentIsConfirmedOneZPerCampaign) {
  ScopedDir dir("so_budget_tip");
  ZStatistics z;
  for (uint64_t seed = 31; seed < 31 + 24; ++seed) {
    sim::CampaignOptions o = Short(seed);
    o.truth.element_offset_mm = 0.0;
    o.truth.tip_std_mm = 2.0;
    const SoRun run = RunSo(o, dir.path());
    const std::vector<ChannelBudget> budgets =
        BudgetFromJson(run.so.calibration.provenance["uncertainty_budget"]);
    double best = -1.0;
    double error = 0.0, sigma = 0.0;
    for (const sim::AccelerometerTruth& t : run.truth.accelerometers) {
      const AccelerometerCalibration* a = run.so.calibration.FindAccelerometer(t.channel);
      ASSERT_NE(a, nullptr);
      const ChannelBudget* b = nullptr;
      for (const ChannelBudget& x : budgets)
        if (x.channel == t.channel) b = &x;
      ASSERT_NE(b, nullptr) << t.channel;
      for (int c = 0; c < 3; ++c) {
        const QuantityBudget* q = b->Find(budget::kPositionMm[c]);
        ASSERT_NE(q, nullptr);
        EXPECT_EQ(q->Of(budget::kElementLocation), 0.0);  // helmet.yaml states 0
        if (q->Of(budget::kTipLength) > best) {
          best = q->Of(budget::kTipLength);
          error = a->position_mm[c] - t.site_centre_mm[c];
          sigma = (*a->std->position_mm)[c];
        }
      }
    }
    // The tip dominates the chosen coordinate's σ (2 mm × |ū_c| ≈ 1.5–1.8 mm).
    EXPECT_GT(best, 0.9 * sigma);
    z.Add(error, sigma);
  }
  std::printf("  SO tip-length component, one z per campaign: %s\n", z.Text().c_str());
  EXPECT_TRUE(z.InBand(1e-3)) << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << z.Text();
}

// MarkerModelPointCovariance against its definition, by Monte Carlo and against
// Fitzpatrick's closed form: a model of 4 non-coplanar markers, each perturbed by its
// own σ per coordinate, fitted back to the true observations by the rigid fit the
// procedure uses (models/geometry.h FitRigidTransform); the point mapped through the
// fit moves with the predicted covariance.
TEST(SoPositionBudget, MarkerModelCovarianceMatchesPerturbedRigidFits) {
  Eigen::Matrix3Xd model(3, 4);
  model.col(0) << 60, 0, 140;
  model.col(1) << -50, 70, 130;
  model.col(2) << -40, -80, 120;
  model.col(3) << 10, 10, 190;
  Eigen::Matrix3Xd std_mm(3, 4);
  std_mm << 0.05, 0.02, 0.04, 0.03,  //
      0.03, 0.05, 0.02, 0.04,        //
      0.04, 0.03, 0.05, 0.02;
  const Eigen::Vector3d p(105, -20, 40);  // a site, outside the markers' hull
  const Eigen::Matrix3d predicted = so::MarkerModelPointCovariance(model, std_mm, p);

  // The observations: the true markers in some pose.
  RigidTransform T;
  T.R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.t = Eigen::Vector3d(400, -300, 1000);
  Eigen::Matrix3Xd observed(3, 4);
  for (int k = 0; k < 4; ++k) observed.col(k) = T * Eigen::Vector3d(model.col(k));
  const Eigen::Vector3d p_world = T * p;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  constexpr int kDraws = 4000;
  Eigen::Matrix3d mc = Eigen::Matrix3d::Zero();
  for (int d = 0; d < kDraws; ++d) {
    Eigen::Matrix3Xd perturbed = model;
    for (int k = 0; k < 4; ++k)
      for (int c = 0; c < 3; ++c) perturbed(c, k) += std_mm(c, k) * n01(rng);
    double rms = 0.0;
    std::optional<RigidTransform> fit = FitRigidTransform(perturbed, observed, &rms);
    ASSERT_TRUE(fit.has_value());
    const Eigen::Vector3d dp = fit->Inverse() * p_world - p;
    mc += dp * dp.transpose();
  }
  mc /= kDraws;
  // Diagonal entries: a variance estimated from 4000 draws has a relative std of
  // sqrt(2/4000) ≈ 2.2 %; 10 % is 4.5 of those. Off-diagonal entries within 10 % of
  // the diagonal's scale.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(mc(i, i), predicted(i, i), 0.10 * predicted(i, i)) << i;
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(mc(i, j), predicted(i, j), 0.10 * predicted.diagonal().maxCoeff());
  }

  // Isotropic equal σ: Fitzpatrick's TRE covariance, σ²/N I + σ² [p−c]ₓ M⁻¹ [p−c]ₓᵀ,
  // M = Σ [m_k−c]ₓᵀ [m_k−c]ₓ.
  const double s = 0.04;
  const Eigen::Matrix3Xd iso = Eigen::Matrix3Xd::Constant(3, 4, s);
  const Eigen::Vector3d c = model.rowwise().mean();
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (int k = 0; k < 4; ++k) {
    const Eigen::Matrix3d X = Skew(Eigen::Vector3d(model.col(k)) - c);
    M += X.transpose() * X;
  }
  const Eigen::Matrix3d P = Skew(p - c);
  const Eigen::Matrix3d fitzpatrick =
      s * s / 4.0 * Eigen::Matrix3d::Identity() + s * s * P * M.inverse() * P.transpose();
  EXPECT_LT((so::MarkerModelPointCovariance(model, iso, p) - fitzpatrick).norm(),
            1e-12 * fitzpatrick.norm() + 1e-15);
}

}  // namespace
}  // namespace shct
