// The simulated multipos trial (issue 11, sim/multipos_trial.h): still where it must
// be, the hand's sway within its stated bounds, gravity directions spread over the
// sphere, the campaign unchanged without the switch, the sensitivity change.

#include "sim/multipos_trial.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "core/units.h"
#include "io/trial_reader.h"
#include "models/geometry.h"
#include "records/session_yaml.h"
#include "sim/campaign.h"

namespace shct::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kG = kDefaultGravityMmS2;

Campaign MustCreate(const CampaignOptions& options) {
  StatusOr<Campaign> c = Campaign::Create(options);
  EXPECT_TRUE(c.ok()) << c.status().message();
  return std::move(c).value();
}

CampaignOptions MultiposOptions() {
  CampaignOptions o;
  o.multipos_trial = true;
  o.noise = NoiseOptions::NoiseFree();
  return o;
}

// Frames whose stencils (t ± 4 h, h = 1 ms) lie inside [t0, t1], with 10 ms margin.
std::pair<size_t, size_t> InnerFrames(std::pair<double, double> hold, double rate) {
  return {static_cast<size_t>(std::ceil((hold.first + 0.01) * rate)),
          static_cast<size_t>(std::floor((hold.second - 0.01) * rate))};
}

TEST(MultiposTrialTest, RestIsExactlyStillAndTheHoldsSwayWithinTheStatedBounds) {
  const CampaignOptions options = MultiposOptions();
  const TruthOptions& tr = options.truth;
  const Campaign c = MustCreate(options);
  const MultiposMotion m = c.Multipos(0);
  const PlannedTrial p = c.FindTrial(0, "multipos.csv");
  const SimulatedTrial sim = c.Simulate(p);
  const double rate = sim.trial.sample_rate_hz;
  EXPECT_EQ(rate, 100.0);
  // Defaults: 6 s rest, 16 × (1.5 s move + 4 s hold) = 94 s.
  ASSERT_EQ(m.holds.size(), 17u);
  EXPECT_DOUBLE_EQ(m.duration_s, 94.0);
  EXPECT_EQ(sim.trial.frames(), 9401u);
  EXPECT_EQ(m.holds[0], std::make_pair(0.0, 6.0));
  EXPECT_DOUBLE_EQ(m.holds[1].first, 7.5);
  EXPECT_DOUBLE_EQ(m.holds[16].second, 94.0);

  // The rest on the table: exactly still (constant pose: the stencils give exact 0).
  for (size_t k = 0; k <= InnerFrames(m.holds[0], rate).second; ++k) {
    const KinematicsSample& s = sim.truth_kinematics[k];
    ASSERT_EQ(s.w.norm(), 0.0) << k;
    ASSERT_EQ(s.wdot.norm(), 0.0) << k;
    ASSERT_NEAR(s.a.norm(), kG, 1e-6) << k;
  }
  // Holds: the hand's sway only. Its bounds (sim/multipos_trial.h): the angle
  // sway_deg·w(t), |ẇ| ≤ 2π (0.6·0.23 + 0.4·0.41) Hz; the origin's acceleration
  // sway_mm (2π)² (0.6·0.19² + 0.4·0.31²); gravity within sway_deg of the hold's.
  const double sway = tr.multipos_sway_deg * kDegToRad;
  const double w_max = sway * 2.0 * kPi * (0.6 * 0.23 + 0.4 * 0.41);
  const double a_max =
      tr.multipos_sway_mm * 4.0 * kPi * kPi * (0.6 * 0.19 * 0.19 + 0.4 * 0.31 * 0.31);
  double w_seen = 0.0;
  for (size_t h = 1; h < m.holds.size(); ++h) {
    const auto [f0, f1] = InnerFrames(m.holds[h], rate);
    for (size_t k = f0; k <= f1; ++k) {
      const KinematicsSample& s = sim.truth_kinematics[k];
      w_seen = std::max(w_seen, s.w.norm());
      ASSERT_LE(s.w.norm(), w_max * (1 + 1e-6)) << "hold " << h << " frame " << k;
      const Eigen::Matrix3d& R = sim.world_from_helmet[k].R;
      const Eigen::Vector3d g_h = R.transpose() * Eigen::Vector3d(0, 0, -kG);
      // a = R₀ₕᵀ(a₀ − g), so |a₀| = |a + R₀ₕᵀ g|.
      ASSERT_LE((s.a + g_h).norm(), a_max * (1 + 1e-3) + 1e-6) << "hold " << h;
      ASSERT_LE(AngleBetweenDeg(g_h, m.gravity_in_helmet[h]),
                tr.multipos_sway_deg * (1 + 1e-6))
          << "hold " << h;
    }
  }
  EXPECT_GT(w_seen, 0.3 * w_max);  // the sway is there

  // Moves: a hand's pace (peak rate of the septic SmoothStep 35/16 of the mean, ≤ 180°
  // + 30° yaw over 1.5 s ≈ 5.3 rad/s), and the voltages inside the ADC range.
  double w_peak = 0.0;
  for (const KinematicsSample& s : sim.truth_kinematics)
    w_peak = std::max(w_peak, s.w.norm());
  EXPECT_GT(w_peak, 1.0);
  EXPECT_LT(w_peak, 5.5);
  for (size_t col = 0; col < sim.trial.names.size(); ++col) {
    if (sim.trial.names[col] == "t") continue;
    const auto [lo, hi] =
        std::minmax_element(sim.trial.columns[col].begin(), sim.trial.columns[col].end());
    EXPECT_GT(*lo, 0.5) << sim.trial.names[col];
    EXPECT_LT(*hi, 4.5) << sim.trial.names[col];
  }
}

TEST(MultiposTrialTest, WithoutSwayEveryHoldIsExactlyStill) {
  CampaignOptions options = MultiposOptions();
  options.truth.multipos_sway_mm = 0.0;
  options.truth.multipos_sway_deg = 0.0;
  options.truth.multipos_attitudes = 12;
  const Campaign c = MustCreate(options);
  const MultiposMotion m = c.Multipos(0);
  const SimulatedTrial sim = c.Simulate(c.FindTrial(0, "multipos.csv"));
  for (size_t h = 0; h < m.holds.size(); ++h) {
    const auto [f0, f1] = InnerFrames(m.holds[h], sim.trial.sample_rate_hz);
    for (size_t k = f0; k <= f1; ++k) {
      const KinematicsSample& s = sim.truth_kinematics[k];
      ASSERT_EQ(s.w.norm(), 0.0) << "hold " << h;
      ASSERT_EQ(s.wdot.norm(), 0.0) << "hold " << h;
      ASSERT_NEAR(s.a.norm(), kG, 1e-6) << "hold " << h;
    }
  }
}

// Gravity in {H} measured by the simulator (−a/|a| mid-hold, a = R₀ₕᵀ(a₀ − g)) for
// several seeds: consecutive holds 45–150° apart, and the set spans three directions
// (centred, weakest/strongest singular value ≥ 0.3).
TEST(MultiposTrialTest, GravityDirectionsSpanTheSphere) {
  for (uint64_t seed : {1, 2, 3, 4, 5}) {
    CampaignOptions options = MultiposOptions();
    options.seed = seed;
    const Campaign c = MustCreate(options);
    const MultiposMotion m = c.Multipos(0);
    const SimulatedTrial sim = c.Simulate(c.FindTrial(0, "multipos.csv"));
    Eigen::MatrixXd d(m.holds.size(), 3);
    for (size_t h = 0; h < m.holds.size(); ++h) {
      const size_t k = static_cast<size_t>(
          std::llround(0.5 * (m.holds[h].first + m.holds[h].second) * 100.0));
      d.row(h) = -sim.truth_kinematics[k].a.normalized().transpose();
      // The sway moves gravity by ≤ 0.03°: the drawn direction to that.
      EXPECT_LT(AngleBetweenDeg(d.row(h).transpose(), m.gravity_in_helmet[h]), 0.031);
      if (h > 0) {
        const double turn =
            AngleBetweenDeg(d.row(h).transpose(), d.row(h - 1).transpose());
        EXPECT_GT(turn, 45.0 - 0.07) << "seed " << seed << " hold " << h;
        EXPECT_LT(turn, 150.0 + 0.07) << "seed " << seed << " hold " << h;
      }
    }
    EXPECT_NEAR(d.row(0).dot(Eigen::Vector3d(0, 0, -1)), 1.0, 1e-12);  // upright rest
    const Eigen::MatrixXd centred = d.rowwise() - d.colwise().mean();
    const Eigen::VectorXd sv =
        Eigen::JacobiSVD<Eigen::MatrixXd>(centred).singularValues();
    EXPECT_GE(sv(2) / sv(0), 0.3) << "seed " << seed << ": " << sv.transpose();
    // Different seeds, different attitudes.
    if (seed == 2) {
      CampaignOptions o1 = MultiposOptions();
      EXPECT_GT(AngleBetweenDeg(MustCreate(o1).Multipos(0).gravity_in_helmet[1],
                                m.gravity_in_helmet[1]),
                1e-3);
    }
  }
}

TEST(MultiposTrialTest, TheSwitchAddsTheTrialLastAndChangesNothingElse) {
  CampaignOptions off;
  off.duration_scale = 0.05;
  CampaignOptions on = off;
  on.multipos_trial = true;
  const Campaign a = MustCreate(off), b = MustCreate(on);
  const std::vector<PlannedTrial> pa = a.Plan(0), pb = b.Plan(0);
  ASSERT_EQ(pb.size(), pa.size() + 1);
  for (const PlannedTrial& p : pa) EXPECT_NE(p.entry.kind, TrialKind::kMultipos);
  EXPECT_EQ(pb.back().entry.kind, TrialKind::kMultipos);
  EXPECT_EQ(pb.back().entry.file, "multipos.csv");
  EXPECT_EQ(pb.back().entry.channel_unit, "V");
  // Same noise streams: the rest trial's voltages are identical.
  const SimulatedTrial ra = a.Simulate(a.FindTrial(0, "rest.csv"));
  const SimulatedTrial rb = b.Simulate(b.FindTrial(0, "rest.csv"));
  EXPECT_EQ(ra.trial.Column("acc_1"), rb.trial.Column("acc_1"));
  EXPECT_EQ(ra.trial.Column("gyro_2"), rb.trial.Column("gyro_2"));
  // truth.json's options: no multipos key unless the switch is on (byte-identical
  // default campaign).
  EXPECT_FALSE(off.ToJson().contains("multipos_trial"));
  EXPECT_FALSE(off.ToJson()["truth"].contains("multipos"));
  EXPECT_FALSE(off.ToJson().contains("sensitivity_change"));
  EXPECT_TRUE(on.ToJson()["truth"].contains("multipos"));
  // Scaled durations are floored (campaign.h): rest 5 s, holds 2.5 s.
  const MultiposMotion m = b.Multipos(0);
  EXPECT_DOUBLE_EQ(m.holds[0].second, 5.0);
  EXPECT_DOUBLE_EQ(m.holds[1].second - m.holds[1].first, 2.5);
}

TEST(MultiposTrialTest, WrittenSessionReadsBackWithTheMultiposKind) {
  const std::string dir =
      (fs::temp_directory_path() / ("shct_multipos_sim_" + std::to_string(::getpid())))
          .string();
  fs::remove_all(dir);
  CampaignOptions options;
  options.truth.multipos_attitudes = 3;  // a small file; the property is the same
  ASSERT_TRUE(SimulateMultiposSession(options, dir).ok());
  StatusOr<SessionManifest> s = ReadSessionYaml(dir + "/session.yaml");
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->trials.size(), 1u);
  EXPECT_EQ(s->trials[0].kind, TrialKind::kMultipos);
  EXPECT_EQ(s->trials[0].channel_unit, "V");
  StatusOr<Trial> t = ReadTrial(s->trials[0].file_path, TrialReadOptions(), nullptr);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_EQ(t->frames(), static_cast<size_t>(std::llround((6.0 + 3 * 5.5) * 100.0)) + 1);
  EXPECT_TRUE(t->Has("acc_20"));
  EXPECT_TRUE(t->Has("gyro_3"));
  EXPECT_TRUE(fs::exists(dir + "/truth.json"));
  EXPECT_TRUE(fs::exists(dir + "/helmet.yaml"));
  fs::remove_all(dir);
}

TEST(MultiposTrialTest, SensitivityChangeScalesThatChannelOnly) {
  CampaignOptions base;
  CampaignOptions changed = base;
  changed.sensitivity_change = {"acc_5", 0.01};
  const Campaign a = MustCreate(base), b = MustCreate(changed);
  for (size_t i = 0; i < a.helmet().accelerometers.size(); ++i) {
    const double sa = a.helmet().accelerometers[i].sensitivity;
    const double sb = b.helmet().accelerometers[i].sensitivity;
    if (a.helmet().accelerometers[i].channel == "acc_5")
      EXPECT_DOUBLE_EQ(sb, 1.01 * sa);
    else
      EXPECT_EQ(sb, sa);
  }
  EXPECT_DOUBLE_EQ(b.TrueCalibration().FindAccelerometer("acc_5")->sensitivity,
                   1.01 * a.helmet().accelerometers[4].sensitivity);
  CampaignOptions gyro = base;
  gyro.sensitivity_change = {"gyro_2", -0.02};
  EXPECT_DOUBLE_EQ(MustCreate(gyro).helmet().gyroscopes[1].sensitivity,
                   0.98 * a.helmet().gyroscopes[1].sensitivity);
  CampaignOptions bad = base;
  bad.sensitivity_change = {"acc_99", 0.01};
  StatusOr<Campaign> c = Campaign::Create(bad);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("acc_99"), std::string::npos);
  bad.sensitivity_change = {"acc_1", 0.7};
  EXPECT_FALSE(bad.Check().ok());
}

}  // namespace
}  // namespace shct::sim
