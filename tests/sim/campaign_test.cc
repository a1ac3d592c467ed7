// The simulated campaign: helmet truth, SO geometry by hand, noise statistics,
// quantisation, seeds, and the files of the data contract read back by io/.

#include "sim/campaign.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "core/units.h"
#include "io/kinematics_csv.h"
#include "io/trial_reader.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"

namespace shct::sim {
namespace {

namespace fs = std::filesystem;
constexpr double kG = kDefaultGravityMmS2;

CampaignOptions QuickOptions() {
  CampaignOptions options;
  options.duration_scale = 0.05;
  options.truth.dp_static_move_s = 0.5;
  return options;
}

Campaign MustCreate(const CampaignOptions& options) {
  StatusOr<Campaign> c = Campaign::Create(options);
  EXPECT_TRUE(c.ok()) << c.status().message();
  return std::move(c).value();
}

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = (fs::temp_directory_path() / ("shct_sim_test_" + std::to_string(::getpid()) +
                                          "_" + std::to_string(counter++)))
                .string();
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(HelmetTruthTest, DefaultHelmetMatchesTheDesign) {
  const TruthOptions truth;
  const HelmetTruth h = MakeHelmetTruth(truth, 1);
  ASSERT_EQ(h.accelerometers.size(), 20u);
  ASSERT_EQ(h.gyroscopes.size(), 3u);
  ASSERT_EQ(h.sites.size(), 12u);
  int triaxial = 0;
  for (const Site& s : h.sites) triaxial += s.channels.size() == 3;
  EXPECT_EQ(triaxial, 4);
  size_t i = 0;
  for (const SiteSpec& spec : truth.sites) {
    for (const Eigen::Vector3d& nominal : spec.nominal_axes) {
      const AccelerometerTruth& a = h.accelerometers[i++];
      EXPECT_EQ(a.channel, "acc_" + std::to_string(i));
      EXPECT_EQ(a.site, spec.name);
      EXPECT_NEAR(a.axis.norm(), 1.0, 1e-12);
      const double tilt_deg =
          std::acos(std::min(1.0, a.axis.dot(nominal.normalized()))) * kRadToDeg;
      EXPECT_GE(tilt_deg, 1.0 - 1e-6);
      EXPECT_LE(tilt_deg, 2.0 + 1e-6);
      EXPECT_NEAR(a.sensitivity, 2.04e-6, 0.02 * 2.04e-6 + 1e-18);
      EXPECT_NEAR(a.offset_v, 2.5, 0.05 + 1e-12);
      // Element offset N(0, 2 mm) per coordinate: 5σ = 10 mm bounds every draw here.
      EXPECT_LT((a.position_mm - a.site_centre_mm).cwiseAbs().maxCoeff(), 10.0);
      EXPECT_GT((a.position_mm - a.site_centre_mm).norm(), 0.0);
      EXPECT_GT(a.site_centre_mm.norm(), 95.0);
      EXPECT_LT(a.site_centre_mm.norm(), 125.0);
    }
  }
  for (int j = 0; j < 3; ++j) {
    const GyroscopeTruth& g = h.gyroscopes[j];
    EXPECT_EQ(g.channel, "gyro_" + std::to_string(j + 1));
    EXPECT_LT(std::acos(g.axis.dot(Eigen::Vector3d::Unit(j))) * kRadToDeg, 1.0 + 1e-6);
    EXPECT_NEAR(g.sensitivity, 0.076, 0.02 * 0.076);
  }
  // Helmet markers non-coplanar: H4 ≈ 36 mm off the plane of H1, H2, H3.
  ASSERT_EQ(h.markers.size(), 4u);
  const Eigen::Vector3d normal =
      (h.markers[1].position_mm - h.markers[0].position_mm)
          .cross(h.markers[2].position_mm - h.markers[0].position_mm)
          .normalized();
  EXPECT_GT(std::abs(normal.dot(h.markers[3].position_mm - h.markers[0].position_mm)),
            30.0);
  // Different helmet seeds give different helmets.
  EXPECT_NE(MakeHelmetTruth(truth, 2).accelerometers[0].sensitivity,
            h.accelerometers[0].sensitivity);
}

// SPEC §4: M = [K Nᵀ], k*_i = row-major vec(n_i r_iᵀ), must have rank 12. Columns are
// scaled to unit norm first (positions are ~100 mm, axes ~1), then the condition
// number must be moderate: the helmet is not nearly degenerate.
TEST(HelmetTruthTest, KinematicsMatrixHasFullRank) {
  const HelmetTruth h = MakeHelmetTruth(TruthOptions{}, 1);
  Eigen::MatrixXd M(h.accelerometers.size(), 12);
  for (size_t i = 0; i < h.accelerometers.size(); ++i) {
    const auto& a = h.accelerometers[i];
    const Eigen::Matrix3d nr = a.axis * a.position_mm.transpose();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) M(i, 3 * r + c) = nr(r, c);
    M.block<1, 3>(i, 9) = a.axis.transpose();
  }
  for (int c = 0; c < 12; ++c) M.col(c).normalize();
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues();
  EXPECT_GT(sv(11) / sv(0), 0.02) << sv.transpose();
}

TEST(OptionsTest, CheckAcceptsDefaultsAndRejectsNonsense) {
  EXPECT_TRUE(CampaignOptions{}.Check().ok());
  auto bad = [](auto mutate) {
    CampaignOptions o;
    mutate(&o);
    return !o.Check().ok();
  };
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->sessions = 0; }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->duration_scale = 0.0; }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->noise.acc_noise_v = -1.0; }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->noise.marker_outlier_fraction = 1.5; }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->truth.so_rate_hz = 0.0; }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->truth.markers.resize(2); }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->truth.mp_amplitude_deg = 95.0; }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->truth.diff_step_s = 0.0; }));
  EXPECT_TRUE(bad([](CampaignOptions* o) { o->noise.adc_max_v = -1.0; }));
  EXPECT_FALSE(Campaign::Create([] {
                 CampaignOptions o;
                 o.sessions = -3;
                 return o;
               }())
                   .ok());
  // Accelerometer-only sessions: numbers of existing sessions, each once.
  auto sessions = [](int n, std::vector<int> only) {
    CampaignOptions o;
    o.sessions = n;
    o.accelerometer_only_sessions = std::move(only);
    return o.Check();
  };
  EXPECT_TRUE(sessions(2, {2}).ok());
  EXPECT_TRUE(sessions(3, {1, 3}).ok());
  EXPECT_FALSE(sessions(2, {3}).ok());
  EXPECT_NE(sessions(2, {3}).message().find("session 3 is not in [1, 2]"),
            std::string::npos)
      << sessions(2, {3}).message();
  EXPECT_FALSE(sessions(2, {0}).ok());
  EXPECT_FALSE(sessions(2, {2, 2}).ok());
}

// The reference cross by hand (SPEC §4): x̂ = (X−O)/|X−O|, ẑ = x̂ × (Y−O) normalised,
// ŷ = ẑ × x̂ reproduces the true {H} exactly, and the helmet markers come back at their
// {H} positions.
TEST(CampaignTest, ReferenceCrossReproducesTheHelmetFrame) {
  CampaignOptions options = QuickOptions();
  options.noise = NoiseOptions::NoiseFree();
  const Campaign c = MustCreate(options);
  const SimulatedTrial sim = c.Simulate(c.FindTrial(0, "so_reference.csv"));
  EXPECT_FALSE(sim.trial.Has("acc_1"));
  for (size_t k : {size_t{0}, sim.trial.frames() - 1}) {
    const Eigen::Vector3d o = sim.trial.Marker("CROSS_O", k);
    const Eigen::Vector3d x = sim.trial.Marker("CROSS_X", k);
    const Eigen::Vector3d y = sim.trial.Marker("CROSS_Y", k);
    const Eigen::Vector3d xh = (x - o).normalized();
    const Eigen::Vector3d zh = xh.cross(y - o).normalized();
    const Eigen::Vector3d yh = zh.cross(xh);
    const RigidTransform& truth = sim.world_from_helmet[k];
    // Rounding of ~1000 mm coordinates: ≈ 1e-13 mm; directions over 150 mm: ≈ 1e-15.
    EXPECT_NEAR((xh - truth.R.col(0)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((yh - truth.R.col(1)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((zh - truth.R.col(2)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((o - truth.t).norm(), 0.0, 1e-9);
    Eigen::Matrix3d R;
    R << xh, yh, zh;
    for (const MarkerSpec& m : c.helmet().markers)
      EXPECT_NEAR(
          (R.transpose() * (sim.trial.Marker(m.name, k) - o) - m.position_mm).norm(), 0.0,
          1e-9);
  }
}

// Wand (SPEC §4): tip = W₂ + d (W₂ − W₁)/|W₂ − W₁| is the site centre in {H} in every
// frame, while the wand direction changes (pivoting about the tip), with d the wand's
// TRUE length (Campaign::true_tip_mm); the entry states the nominal 100 mm and its σ.
TEST(CampaignTest, WandTipIsTheSiteCentre) {
  CampaignOptions options = QuickOptions();
  options.noise = NoiseOptions::NoiseFree();
  const Campaign c = MustCreate(options);
  const HelmetTruth& h = c.helmet();
  for (size_t s = 0; s < h.sites.size(); ++s) {
    const PlannedTrial planned = c.FindTrial(0, "wand_" + h.sites[s].name + ".csv");
    EXPECT_EQ(planned.entry.site, h.sites[s].name);
    EXPECT_EQ(planned.entry.tip_mm, 100.0);
    EXPECT_EQ(planned.entry.tip_std_mm, std::optional<double>(0.5));
    const double d = c.true_tip_mm(0);
    const SimulatedTrial sim = c.Simulate(planned);
    Eigen::Vector3d first_dir = Eigen::Vector3d::Zero();
    double max_angle = 0.0;
    for (size_t k = 0; k < sim.trial.frames(); ++k) {
      const Eigen::Vector3d w1 = sim.trial.Marker("WAND_1", k);
      const Eigen::Vector3d w2 = sim.trial.Marker("WAND_2", k);
      const Eigen::Vector3d dir = (w2 - w1).normalized();
      const Eigen::Vector3d tip = w2 + d * dir;
      const RigidTransform& pose = sim.world_from_helmet[k];
      ASSERT_NEAR((pose.R.transpose() * (tip - pose.t) - h.site_centres_mm[s]).norm(),
                  0.0, 1e-9);
      if (k == 0) first_dir = dir;
      max_angle = std::max(max_angle, std::acos(std::min(1.0, dir.dot(first_dir))));
      ASSERT_TRUE(sim.trial.HasMarker("H1"));
    }
    EXPECT_GT(max_angle * kRadToDeg, 10.0) << h.sites[s].name;
  }
}

// With the default noise, V − V_noise-free over all accelerometer samples of a trial has
// rms sqrt(σ² + q²/12) (white noise plus the ADC's uniform rounding error, q = 5/2¹⁶ V).
// The relative standard deviation of an rms estimate from N samples is 1/sqrt(2N);
// tolerances are 6 of those.
TEST(CampaignTest, NoiseHasTheStatedRms) {
  const CampaignOptions options = QuickOptions();
  const Campaign c = MustCreate(options);
  const PlannedTrial planned = c.FindTrial(0, "dp_dynamic.csv");
  const SimulatedTrial noisy = c.Simulate(planned);
  const SimulatedTrial clean = c.Simulate(planned, NoiseOptions::NoiseFree());
  const double q = 5.0 / 65536.0;
  auto check = [&](const std::vector<std::string>& channels, double sigma) {
    double sum = 0.0, sum2 = 0.0;
    size_t n = 0;
    for (const std::string& ch : channels) {
      const auto& a = noisy.trial.Column(ch);
      const auto& b = clean.trial.Column(ch);
      for (size_t k = 0; k < a.size(); ++k) {
        const double d = a[k] - b[k];
        sum += d;
        sum2 += d * d;
        ++n;
      }
    }
    const double expected = std::sqrt(sigma * sigma + q * q / 12.0);
    const double rms = std::sqrt(sum2 / n);
    EXPECT_NEAR(rms / expected, 1.0, 6.0 / std::sqrt(2.0 * n)) << "n=" << n;
    EXPECT_NEAR(sum / n, 0.0, 6.0 * expected / std::sqrt(n));
  };
  std::vector<std::string> acc, gyro;
  for (const auto& a : c.helmet().accelerometers) acc.push_back(a.channel);
  for (const auto& g : c.helmet().gyroscopes) gyro.push_back(g.channel);
  check(acc, 0.4e-3);
  check(gyro, 0.3e-3);
}

// ADC: every sample is an exact multiple of q = 5/65536 V, the smallest step between
// distinct values of a still channel is q; encoders are multiples of 0.01°.
TEST(CampaignTest, QuantisationSteps) {
  const Campaign c = MustCreate(QuickOptions());
  const SimulatedTrial rest = c.Simulate(c.FindTrial(0, "rest.csv"));
  const double q = 5.0 / 65536.0;
  for (const auto& a : c.helmet().accelerometers) {
    std::set<double> values;
    for (double v : rest.trial.Column(a.channel)) {
      ASSERT_EQ(std::round(v / q) * q, v);
      values.insert(v);
    }
    ASSERT_GE(values.size(), 3u);  // noise spans ≈ ±4σ/q ≈ ±20 codes
    double min_step = 1.0;
    for (auto it = std::next(values.begin()); it != values.end(); ++it)
      min_step = std::min(min_step, *it - *std::prev(it));
    EXPECT_DOUBLE_EQ(min_step, q);
  }
  const SimulatedTrial dp = c.Simulate(c.FindTrial(0, "dp_dynamic.csv"));
  for (const char* enc : {"enc_1", "enc_2"})
    for (double v : dp.trial.Column(enc))
      ASSERT_NEAR(v / 0.01, std::round(v / 0.01), 1e-6);
}

TEST(CampaignTest, ClippingAtTheRails) {
  NoiseOptions n;
  EXPECT_EQ(Digitise(7.0, n), 5.0 - 5.0 / 65536.0);  // top code 65535
  EXPECT_EQ(Digitise(-1.0, n), 0.0);
  n.adc_bits = 0;
  EXPECT_EQ(Digitise(7.0, n), 5.0);
  EXPECT_EQ(Digitise(2.123456789, n), 2.123456789);
}

// Marker noise 0.4 mm per coordinate, a few short gaps per marker, and the optional
// outliers and spikes at the requested fractions (binomial, 6σ tolerances).
TEST(CampaignTest, MarkerGapsOutliersAndSpikes) {
  CampaignOptions options = QuickOptions();
  options.noise.marker_outlier_fraction = 0.1;
  options.noise.acc_spike_fraction = 0.05;
  const Campaign c = MustCreate(options);
  const PlannedTrial planned = c.FindTrial(0, "so_motion.csv");
  const SimulatedTrial noisy = c.Simulate(planned);
  NoiseOptions no_gaps = options.noise;
  no_gaps.marker_gaps_per_trial = 0;
  no_gaps.marker_outlier_fraction = 0.0;
  no_gaps.acc_spike_fraction = 0.0;
  no_gaps.marker_noise_mm = 0.0;
  no_gaps.acc_noise_v = 0.0;
  const SimulatedTrial clean = c.Simulate(planned, no_gaps);
  const size_t n = noisy.trial.frames();
  size_t jumped_frames = 0;
  double sum2 = 0.0;
  size_t samples = 0;
  for (size_t k = 0; k < n; ++k) {
    bool jumped = false;
    for (const MarkerSpec& m : c.helmet().markers) {
      const Eigen::Vector3d d =
          noisy.trial.Marker(m.name, k) - clean.trial.Marker(m.name, k);
      if (!d.allFinite()) continue;
      if (d.norm() > 10.0) {
        jumped = true;
      } else {
        sum2 += d.squaredNorm();
        samples += 3;
      }
    }
    jumped_frames += jumped;
  }
  const double p = 0.1;
  EXPECT_NEAR(static_cast<double>(jumped_frames) / n, p,
              6.0 * std::sqrt(p * (1 - p) / n));
  EXPECT_NEAR(std::sqrt(sum2 / samples) / 0.4, 1.0, 6.0 / std::sqrt(2.0 * samples));
  for (const MarkerSpec& m : c.helmet().markers) {
    size_t gaps = 0;
    for (double v : noisy.trial.Column(m.name + "_x")) gaps += std::isnan(v);
    EXPECT_GE(gaps, 2u) << m.name;  // 2 gaps of ≥ 2 frames (they may overlap)
    EXPECT_LE(gaps, 30u) << m.name;
  }
  size_t spikes = 0, total = 0;
  for (const auto& a : c.helmet().accelerometers) {
    const auto& v1 = noisy.trial.Column(a.channel);
    const auto& v0 = clean.trial.Column(a.channel);
    for (size_t k = 0; k < n; ++k, ++total) spikes += std::abs(v1[k] - v0[k]) > 0.25;
  }
  const double ps = 0.05;
  EXPECT_NEAR(static_cast<double>(spikes) / total, ps,
              6.0 * std::sqrt(ps * (1 - ps) / total));
}

std::set<std::string> Files(const std::string& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.insert(fs::relative(e.path(), dir).string());
  return out;
}

TEST(SimulateCampaignTest, SameSeedSameFilesDifferentSeedDifferentFiles) {
  TempDir a, b, d;
  CampaignOptions options = QuickOptions();
  // Smaller still (the property does not depend on size): 400 Hz rigs, 4 attitudes.
  options.truth.rig_rate_hz = 400.0;
  options.truth.dp_static_attitudes.resize(4);
  ASSERT_TRUE(SimulateCampaign(options, a.path(), nullptr).ok());
  ASSERT_TRUE(SimulateCampaign(options, b.path(), nullptr).ok());
  options.seed = 2;
  ASSERT_TRUE(SimulateCampaign(options, d.path(), nullptr).ok());
  const std::set<std::string> files = Files(a.path());
  ASSERT_EQ(files, Files(b.path()));
  ASSERT_EQ(files, Files(d.path()));
  for (const std::string& f : files)
    EXPECT_EQ(Slurp(a.path() + "/" + f), Slurp(b.path() + "/" + f)) << f;
  for (const char* f : {"so_motion.csv", "dp_dynamic.csv", "wand_s1.csv", "truth.json"})
    EXPECT_NE(Slurp(a.path() + "/" + f), Slurp(d.path() + "/" + f)) << f;
}

TEST(SimulateCampaignTest, WritesTheWholeContractAndItReadsBack) {
  TempDir dir;
  CampaignOptions options = QuickOptions();
  options.sessions = 2;
  CampaignSummary summary;
  const Status st = SimulateCampaign(options, dir.path(), &summary);
  ASSERT_TRUE(st.ok()) << st.message();
  const Campaign c = MustCreate(options);

  std::set<std::string> expected = {"helmet.yaml", "mp_x.yaml", "mp_y.yaml", "dp.yaml",
                                    "truth.json"};
  const std::vector<std::string> trial_files = {
      "session.yaml",  "so_reference.csv",   "so_motion.csv",  "mp_x.csv",
      "mp_y.csv",      "dp_static.csv",      "dp_dynamic.csv", "rest.csv",
      "dp_verify.csv", "dp_verify_truth.csv"};
  for (const std::string& prefix : {std::string(), std::string("session_2/")}) {
    for (const std::string& f : trial_files) expected.insert(prefix + f);
    for (const Site& s : c.helmet().sites)
      expected.insert(prefix + "wand_" + s.name + ".csv");
  }
  EXPECT_EQ(Files(dir.path()), expected);
  EXPECT_EQ(summary.files_written.size(), expected.size());
  EXPECT_EQ(summary.trials.size(), 2 * (8 + c.helmet().sites.size()));

  for (const std::string& manifest :
       {dir.path() + "/session.yaml", dir.path() + "/session_2/session.yaml"}) {
    StatusOr<SessionManifest> session = ReadSessionYaml(manifest);
    ASSERT_TRUE(session.ok()) << session.status().message();
    EXPECT_EQ(session->helmet_description.accelerometers.size(), 20u);
    ASSERT_EQ(session->trials.size(), 8 + c.helmet().sites.size());
    const char* kinds[] = {"so_reference", "so_motion", "mp",       "dp_static",
                           "dp_dynamic",   "rest",      "dp_verify"};
    for (const char* k : kinds) {
      TrialKind kind;
      ASSERT_TRUE(ParseTrialKind(k, &kind));
      EXPECT_FALSE(session->TrialsOfKind(kind).empty()) << k;
    }
    EXPECT_EQ(session->TrialsOfKind(TrialKind::kSoWand).size(), c.helmet().sites.size());
    for (const TrialEntry& e : session->trials) {
      Warnings warnings;
      StatusOr<Trial> trial = ReadTrial(e.file_path, TrialReadOptions{}, &warnings);
      ASSERT_TRUE(trial.ok()) << trial.status().message();
      EXPECT_GE(trial->frames(), 2u);
      if (TrialKindNeedsRig(e.kind)) {
        ASSERT_TRUE(e.rig_description.has_value());
        for (const RevoluteJoint& j : e.rig_description->joints)
          EXPECT_TRUE(trial->Has(j.encoder)) << e.file;
      }
    }
    const std::string verify_truth =
        fs::path(manifest).parent_path() / "dp_verify_truth.csv";
    StatusOr<KinematicsSeries> kin = ReadKinematicsCsv(verify_truth);
    ASSERT_TRUE(kin.ok()) << kin.status().message();
    const SimulatedTrial verify = c.Simulate(c.FindTrial(0, "dp_verify.csv"));
    ASSERT_EQ(kin->size(), verify.truth_kinematics.size());
    EXPECT_NEAR(((*kin)[100].a - verify.truth_kinematics[100].a).norm(), 0.0, 1e-9);
  }
  // The DP rig as written: non-zero encoder zeros, perpendicular axes.
  StatusOr<SessionManifest> session = ReadSessionYaml(dir.path() + "/session.yaml");
  ASSERT_TRUE(session.ok());
  const RigDescription& dp =
      *session->TrialsOfKind(TrialKind::kDpDynamic)[0]->rig_description;
  ASSERT_EQ(dp.joints.size(), 2u);
  EXPECT_NE(dp.joints[0].zero_deg, 0.0);
  EXPECT_NE(dp.joints[1].zero_deg, 0.0);
  EXPECT_NEAR(dp.joints[0].axis.dot(dp.joints[1].axis), 0.0, 1e-12);

  StatusOr<Calibration> truth = ReadCalibrationJson(dir.path() + "/truth.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  const Calibration expected_truth = c.TrueCalibration();
  ASSERT_EQ(truth->accelerometers.size(), 20u);
  ASSERT_EQ(truth->session_offsets.size(), 2u);
  for (size_t i = 0; i < 20; ++i) {
    const auto& a = truth->accelerometers[i];
    const auto& h = c.helmet().accelerometers[i];
    EXPECT_EQ(a.channel, h.channel);
    EXPECT_DOUBLE_EQ(a.sensitivity, h.sensitivity);
    EXPECT_NEAR((a.position_mm - h.position_mm).norm(), 0.0, 1e-12);
    EXPECT_NEAR((a.axis - h.axis).norm(), 0.0, 1e-12);
    // Top-level offset = last session's; session 1 = the helmet's own; drift ≠ 0.
    EXPECT_DOUBLE_EQ(a.offset, c.session_offsets()[1].acc_v[i]);
    EXPECT_DOUBLE_EQ(truth->session_offsets[0].channels[i].second.offset, h.offset_v);
    EXPECT_NE(a.offset, h.offset_v);
  }
  EXPECT_EQ(truth->provenance["method"], "simulator truth");
  EXPECT_EQ(truth->provenance["seed"], 1);
}

}  // namespace
}  // namespace shct::sim

namespace shct::sim {
namespace {

// The column names of a trial CSV: its first line that is not a '#' comment.
std::vector<std::string> CsvHeader(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') {
  }
  std::vector<std::string> names;
  std::stringstream cells(line);
  for (std::string c; std::getline(cells, c, ',');) names.push_back(c);
  return names;
}

int CountPrefix(const std::vector<std::string>& names, const std::string& prefix) {
  return static_cast<int>(
      std::count_if(names.begin(), names.end(),
                    [&](const std::string& n) { return n.rfind(prefix, 0) == 0; }));
}

// SPEC §5.1, "a trial holds only the columns its rig produced": with
// accelerometer_only_sessions the mp and so_motion trials of those sessions are
// written without gyro columns (read from the files' own headers), every other trial
// keeps them, the accelerometer voltages are the same as with gyros (independent noise
// streams), and truth.json records the choice.
TEST(SimulateCampaignTest, AccelerometerOnlySessionsWriteMpAndSoMotionWithoutGyros) {
  TempDir with, without;
  CampaignOptions options = QuickOptions();
  options.truth.rig_rate_hz = 400.0;
  options.truth.dp_static_attitudes.resize(4);
  options.sessions = 2;
  ASSERT_TRUE(SimulateCampaign(options, with.path(), nullptr).ok());
  options.accelerometer_only_sessions = {2};
  CampaignSummary summary;
  const Status st = SimulateCampaign(options, without.path(), &summary);
  ASSERT_TRUE(st.ok()) << st.message();

  const std::set<std::string> accelerometer_only = {
      "session_2/so_motion.csv", "session_2/mp_x.csv", "session_2/mp_y.csv"};
  int checked = 0;
  for (const std::string& f : Files(without.path())) {
    if (f.size() < 4 || f.substr(f.size() - 4) != ".csv" ||
        f.find("dp_verify_truth") != std::string::npos)
      continue;
    const std::vector<std::string> header = CsvHeader(without.path() + "/" + f);
    const int acc = CountPrefix(header, "acc_"), gyro = CountPrefix(header, "gyro_");
    if (acc == 0) {  // so_reference, wands: markers only, as before
      EXPECT_EQ(gyro, 0) << f;
      continue;
    }
    ++checked;
    EXPECT_EQ(acc, 20) << f;
    EXPECT_EQ(gyro, accelerometer_only.count(f) ? 0 : 3) << f;
  }
  EXPECT_EQ(checked, 2 * 7);  // so_motion, mp ×2, dp ×3, rest per session
  for (const TrialSummary& t : summary.trials) {
    if (t.file.find("session_2/mp_x.csv") != std::string::npos) {
      EXPECT_EQ(t.columns, 1u + 1u + 20u) << "t, enc_1, acc_*";
    }
  }

  // The same accelerometer voltages, byte for byte, with and without the gyros.
  for (const std::string& f : accelerometer_only) {
    Warnings w;
    StatusOr<Trial> a = ReadTrial(with.path() + "/" + f, TrialReadOptions{}, &w);
    StatusOr<Trial> b = ReadTrial(without.path() + "/" + f, TrialReadOptions{}, &w);
    ASSERT_TRUE(a.ok() && b.ok()) << f;
    EXPECT_TRUE(a->Has("gyro_1")) << f;
    EXPECT_FALSE(b->Has("gyro_1")) << f;
    EXPECT_EQ(a->Column("acc_7"), b->Column("acc_7")) << f;
  }

  StatusOr<Calibration> truth = ReadCalibrationJson(without.path() + "/truth.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  EXPECT_EQ(truth->provenance["options"]["accelerometer_only_sessions"].dump(), "[2]");
  const std::vector<std::string> listed =
      truth->provenance["trials_without_gyro_columns"];
  EXPECT_EQ(std::set<std::string>(listed.begin(), listed.end()), accelerometer_only);
  StatusOr<Calibration> truth_with = ReadCalibrationJson(with.path() + "/truth.json");
  ASSERT_TRUE(truth_with.ok());
  EXPECT_TRUE(truth_with->provenance["trials_without_gyro_columns"].empty());
}

// issue 18: the wand's true length is drawn per session within the stated σ (its own
// stream: the other draws are unchanged), recorded in truth.json's provenance; the
// helmet file states the element-location tolerance the elements were drawn with.
TEST(CampaignTest, WandTipDrawAndElementToleranceAreStatedAndRecorded) {
  CampaignOptions options = QuickOptions();
  options.sessions = 2;
  const Campaign c = MustCreate(options);
  for (int s = 0; s < 2; ++s) {
    // |N(0, 0.5²)| < 2.5 mm (5σ) for any seed; two sessions, two draws.
    EXPECT_LT(std::abs(c.true_tip_mm(s) - 100.0), 2.5) << s;
    EXPECT_NE(c.true_tip_mm(s), 100.0) << s;
  }
  EXPECT_NE(c.true_tip_mm(0), c.true_tip_mm(1));
  const Calibration truth = c.TrueCalibration();
  const nlohmann::ordered_json& w = truth.provenance["wand_tip_mm"];
  EXPECT_EQ(w["stated"].get<double>(), 100.0);
  EXPECT_EQ(w["std"].get<double>(), 0.5);
  ASSERT_EQ(w["true"].size(), 2u);
  EXPECT_EQ(w["true"][1].get<double>(), c.true_tip_mm(1));
  const HelmetDescription h = c.HelmetFile();
  EXPECT_FALSE(h.element_location_tolerance_is_default);
  EXPECT_EQ(h.element_location_tolerance_mm,
            Eigen::Vector3d::Constant(options.truth.element_offset_mm));
  // The helmet's own draw does not depend on the tip's.
  CampaignOptions exact = options;
  exact.truth.tip_std_mm = 0.0;
  const Campaign e = MustCreate(exact);
  EXPECT_EQ(e.true_tip_mm(0), 100.0);
  EXPECT_EQ(e.helmet().accelerometers[5].position_mm,
            c.helmet().accelerometers[5].position_mm);
}

}  // namespace
}  // namespace shct::sim
