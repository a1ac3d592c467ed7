// `shct impact`: simulated impacts at 20 kHz (sim/, the independent witness: the
// truth kinematics), the metrics against the same definitions applied to the truth, σ
// from the σ file's parts (common, per frame), output order, plots, errors naming the
// trial and
// --out left alone.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/units.h"
#include "impact/impact_metrics.h"
#include "impact_batch/impact_batch.h"
#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics.h"
#include "models/geometry.h"
#include "records/calibration_json.h"
#include "sim/campaign.h"
#include "sim/trial_simulation.h"
#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::ParseCsv;
using testing_util::ReadFile;
using testing_util::RunShct;

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A head impact: a sin² pulse of linear acceleration (peak `peak_g` along `u`, D =
// 10 ms from 30 ms) and a sin² pulse of angular velocity about a fixed axis n (peak Ω,
// 20 ms from 32 ms), both closed forms integrated by hand:
//   a(t) = A sin²(πs/D), v = A(s/2 − D sin(2πs/D)/(4π)),
//   p = A(s²/4 + D²(cos(2πs/D) − 1)/(8π²)),  s = t − t0 ∈ [0, D];
//   afterwards p = A D²/4 + (A D/2)(s − D); θ likewise from ω = Ω sin²(π s'/D').
// Peaks chosen so that no accelerometer reaches its rail (±125 g along its axis with
// the simulated 2.04 mV/g ... : 60 g linear + ω̇ r ≈ 24 g + ω² r ≈ 2 g).
struct Pulse {
  double peak_g;
  Eigen::Vector3d u, n;
  double omega;  // rad/s
};

double SinSquaredIntegral2(double s, double d) {  // ∫∫ sin²(π s/d), 0 ≤ s ≤ d
  return s * s / 4 + d * d * (std::cos(2 * kPi * s / d) - 1) / (8 * kPi * kPi);
}
double SinSquaredIntegral(double s, double d) {  // ∫ sin²(π s/d), 0 ≤ s ≤ d
  return s / 2 - d * std::sin(2 * kPi * s / d) / (4 * kPi);
}

sim::PoseFunction ImpactPose(const Pulse& p) {
  return [p](double t) {
    const double a = p.peak_g * kDefaultGravityMmS2, d = 0.010, t0 = 0.030;
    double s = t - t0, x = 0;
    if (s > 0)
      x = s < d ? a * SinSquaredIntegral2(s, d) : a * d * d / 4 + a * d / 2 * (s - d);
    const double d2 = 0.020, t1 = 0.032;
    double s2 = t - t1, th = 0;
    if (s2 > 0) th = p.omega * (s2 < d2 ? SinSquaredIntegral(s2, d2) : d2 / 2);
    RigidTransform pose;
    pose.R = RotationAboutAxis(p.n, th);
    pose.t = p.u * x;
    return pose;
  };
}

// The 4-pole zero-phase CFC filter's white-noise variance ratio, by quadrature of its
// power response |H|⁴ = 1/(1 + (tan(πf/fs)/ω_a)⁴)² over 0..fs/2 (independent of the
// filter's code): var_out/var_in = (2/fs) ∫ |H|⁴ df.
double NoiseRatio(double cfc, double fs) {
  const double wa = std::tan(2 * kPi * cfc * 2.0775 / fs / 2);
  const int n = 200000;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double f = (i + 0.5) * (fs / 2) / n;
    const double x = std::pow(std::tan(kPi * f / fs) / wa, 4);
    sum += 1 / ((1 + x) * (1 + x));
  }
  return 2.0 / fs * sum * (fs / 2) / n;
}

class ImpactCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("cli_impact"));
    truth_ = new std::vector<KinematicsSeries>();
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(sim::CampaignOptions());
    ASSERT_TRUE(campaign.ok()) << campaign.status().message();
    sim::SensorSetup setup;
    setup.helmet = &campaign->helmet();
    setup.offsets = campaign->session_offsets()[0];
    // The stencils' step well below the 50 µs frames of 20 kHz.
    setup.diff_step_s = 1e-5;
    const sim::NoiseOptions noise = campaign->options().noise;
    ASSERT_TRUE(
        WriteCalibrationJson(*dir_ + "/truth.json", campaign->TrueCalibration()).ok());
    const sim::SimulatedTrial rest =
        sim::SimulateTrial(sim::StillPlan(RigidTransform(), 1000, 1.0), setup, noise, 11);
    ASSERT_TRUE(WriteTrialCsv(*dir_ + "/rest.csv", rest.trial).ok());
    // The per-frame noise of the kinematics this helmet gives (kinematics/kinematics.h,
    // from the sensors' σ; the ADC's q/√12 = 22 µV is negligible beside them).
    StatusOr<HelmetKinematics> kin =
        HelmetKinematics::Create(campaign->TrueCalibration(), rest.trial);
    ASSERT_TRUE(kin.ok()) << kin.status().message();
    noise_ = new KinematicsNoise(PredictKinematicsNoise(
        *kin,
        Eigen::VectorXd::Constant(kin->accelerometer_channels().size(),
                                  noise.acc_noise_v),
        Eigen::VectorXd::Constant(kin->gyroscope_channels().size(), noise.gyro_noise_v)));
    const Pulse pulses[] = {
        {60, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1), 15},
        {45, Eigen::Vector3d(0, 0.6, 0.8), Eigen::Vector3d(2, -1, 2) / 3.0, 12}};
    for (int k = 0; k < 2; ++k) {
      sim::TrialPlan plan = sim::StillPlan(RigidTransform(), 20000, 0.1);
      plan.world_from_helmet = ImpactPose(pulses[k]);
      const sim::SimulatedTrial t = sim::SimulateTrial(plan, setup, noise, 21 + k);
      ASSERT_TRUE(WriteTrialCsv(TrialPath(k), t.trial).ok());
      truth_->push_back(t.truth_kinematics);
    }
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete truth_;
    delete noise_;
  }
  static std::string TrialPath(int k) {
    return *dir_ + "/impact_" + std::to_string(k + 1) + ".csv";
  }
  static std::string Calibrated() {
    return " --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ + "/rest.csv";
  }
  static std::string* dir_;
  static std::vector<KinematicsSeries>* truth_;
  static KinematicsNoise* noise_;
};
std::string* ImpactCli::dir_ = nullptr;
std::vector<KinematicsSeries>* ImpactCli::truth_ = nullptr;
KinematicsNoise* ImpactCli::noise_ = nullptr;

double Value(const std::map<std::string, std::string>& row, const std::string& name) {
  const auto it = row.find(name);
  EXPECT_NE(it, row.end()) << name;
  return it == row.end() ? NAN : std::stod(it->second);
}

TEST_F(ImpactCli, MetricsMatchTheTruthsInInputOrder) {
  const std::string out = *dir_ + "/impacts.csv";
  const std::string plots = *dir_ + "/plots";
  auto r = RunShct("impact" + Calibrated() + " --sigma_draws=0 --trial=" + TrialPath(1) +
                   "," + TrialPath(0) + " --out=" + out + " --plots=" + plots);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "σ: none")) << r.out;
  const auto rows = ParseCsv(ReadFile(out));
  ASSERT_EQ(rows.size(), 2u);
  for (int row = 0; row < 2; ++row) {
    const int k = 1 - row;  // given as trial 2, trial 1
    SCOPED_TRACE(::testing::Message() << "impact_" << k + 1);
    EXPECT_EQ(rows[row].at("trial"), TrialPath(k));
    // The same definitions on the simulator's truth kinematics.
    StatusOr<ImpactMetrics> truth =
        ComputeImpactMetrics((*truth_)[k], ImpactOptions(), nullptr);
    ASSERT_TRUE(truth.ok()) << truth.status().message();
    // Tolerances from the noise: the helmet's per-frame σ (largest axis) through each
    // quantity's CFC filter (white-noise amplitude ratio √NoiseRatio), 5σ for a peak;
    // HIC ∝ a^2.5 moves by 2.5 times the relative error of a; BrIC by that of ω over
    // the smallest critical velocity. (Measured: all within 2e-4 relative.)
    const double sa =
        5 * noise_->a_mm_s2.maxCoeff() / 9806.65 * std::sqrt(NoiseRatio(1000, 20000));
    const double sw = 5 * noise_->w_rad_s.maxCoeff() * std::sqrt(NoiseRatio(60, 20000));
    const double swd =
        5 * noise_->wdot_rad_s2.maxCoeff() * std::sqrt(NoiseRatio(180, 20000));
    EXPECT_NEAR(Value(rows[row], "peak_a_g"), truth->peak_a_g, sa);
    EXPECT_NEAR(Value(rows[row], "hic15"), truth->hic15.value,
                2.5 * sa / truth->peak_a_g * truth->hic15.value);
    EXPECT_NEAR(Value(rows[row], "hic36"), truth->hic36.value,
                2.5 * sa / truth->peak_a_g * truth->hic36.value);
    // Times: the window's ends move by the error of a over its slope there (≳ 10 g/ms
    // for these pulses): sa / 10 ms, plus a frame (0.05 ms) for the peaks' sampling.
    EXPECT_NEAR(Value(rows[row], "hic15_t1_ms"), truth->hic15.t1 * 1e3, sa / 10 + 0.05);
    EXPECT_NEAR(Value(rows[row], "hic15_t2_ms"), truth->hic15.t2 * 1e3, sa / 10 + 0.05);
    EXPECT_NEAR(Value(rows[row], "peak_w_rad_s"), truth->peak_w_rad_s, sw);
    EXPECT_NEAR(Value(rows[row], "peak_wdot_rad_s2"), truth->peak_wdot_rad_s2, swd);
    EXPECT_NEAR(Value(rows[row], "bric"), truth->bric, std::sqrt(3.0) * sw / 42.87);
    EXPECT_EQ(rows[row].at("sigma_source"), "none");
    EXPECT_EQ(rows[row].at("sigma_draws"), "0");
    EXPECT_EQ(rows[row].count("hic15_sigma"), 0u);
  }
  // The truth itself against the pulse's closed forms (60 g along x, Ω = 15 rad/s about
  // z), unfiltered; CFC 60 lowers this 20 ms pulse's peak ω by 1.3 % (its content
  // reaches ~100 Hz), which the filtered truth above carries too.
  ImpactOptions raw;
  raw.a_cfc = raw.w_cfc = raw.wdot_cfc = 0;
  StatusOr<ImpactMetrics> t0 = ComputeImpactMetrics((*truth_)[0], raw, nullptr);
  ASSERT_TRUE(t0.ok());
  EXPECT_NEAR(t0->w_rad_s[2].value, 15, 1e-3);
  EXPECT_NEAR(t0->bric, 15 / 42.87, 1e-4);
  EXPECT_NEAR(t0->peak_wdot_rad_s2, 15 * kPi / 0.020, 0.5);
  EXPECT_NEAR(t0->a_g[0].value, 60 * kDefaultGravityMmS2 / 9806.65, 0.01);
  // One page per trial, self-contained (uPlot inlined, no network).
  for (const char* name : {"/impact_1.html", "/impact_2.html"}) {
    ASSERT_TRUE(FileExists(plots + name)) << name;
    const std::string page = ReadFile(plots + name);
    EXPECT_TRUE(Has(page, "uPlot")) << name;
    EXPECT_TRUE(Has(page, "id=\"impact-data\"")) << name;
    EXPECT_TRUE(Has(page, "default-src 'none'")) << name;
  }
}

// Issue 23: the same command gives the same bytes whatever --threads (default: one per
// core), for both estimators, with and without σ draws, run after run. Before the fix
// `--method=ml` shared the estimator's per-frame scratch between the workers.
TEST_F(ImpactCli, OneThreadAndAllCoresGiveTheSameFile) {
  const std::string a = *dir_ + "/one.csv", b = *dir_ + "/all.csv";
  const std::string trials =
      " --trial=" + TrialPath(0) + "," + TrialPath(1) + "," + TrialPath(0);
  for (const char* method : {"pinv", "ml"}) {
    for (const char* draws : {"0", "10"}) {
      SCOPED_TRACE(std::string(method) + ", " + draws + " draws");
      const std::string common = std::string(" --method=") + method +
                                 " --sigma_draws=" + draws + Calibrated() + trials;
      ASSERT_EQ(RunShct("impact --quiet --threads=1" + common + " --out=" + a).exit_code,
                0);
      EXPECT_EQ(ParseCsv(ReadFile(a)).size(), 3u);
      for (const char* threads :
           {"", " --threads=2", " --threads=8", "", " --threads=8"}) {
        ASSERT_EQ(
            RunShct("impact --quiet" + std::string(threads) + common + " --out=" + b)
                .exit_code,
            0);
        EXPECT_EQ(ReadFile(a), ReadFile(b)) << "--threads" << threads;
      }
    }
  }
}

// With --calibration the σ is drawn by default: truth.json has no covariance, so the
// draws are the channels' noise (the rest trial's σ per frame, and the offsets' error
// from the rest mean). Peak |a| at 60 g along x ≫ the noise: its σ is the estimator's
// a_x noise through CFC 1000 at 20 kHz (PredictKinematicsNoise for the pinv, computed
// independently in SetUpTestSuite), within 25 % (200 draws: 5 % standard error; the
// peak's argmax wander adds a little). The ML estimator's a₀ − g noise is lower (the
// Cramér–Rao bound, kinematics/kinematics_ml.h), so is its σ.
TEST_F(ImpactCli, CalibratedTrialsGetTheirSigmaFromTheNoiseModel) {
  const std::string out = *dir_ + "/sigma_pinv.csv", ml = *dir_ + "/sigma_ml.csv";
  auto r =
      RunShct("impact" + Calibrated() + " --trial=" + TrialPath(0) + " --out=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = ParseCsv(ReadFile(out));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].at("sigma_draws"), "200");
  EXPECT_TRUE(Has(rows[0].at("sigma_source"), "calibration covariance drawn once"))
      << rows[0].at("sigma_source");
  const double expected =
      noise_->a_mm_s2.x() / 9806.65 * std::sqrt(NoiseRatio(1000, 20000));
  EXPECT_NEAR(Value(rows[0], "peak_a_g_sigma"), expected, 0.25 * expected);
  EXPECT_GT(Value(rows[0], "hic15_sigma"), 0.0);
  EXPECT_GT(Value(rows[0], "bric_sigma"), 0.0);
  r = RunShct("impact --method=ml" + Calibrated() + " --trial=" + TrialPath(0) +
              " --out=" + ml);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto ml_rows = ParseCsv(ReadFile(ml));
  ASSERT_EQ(ml_rows.size(), 1u);
  EXPECT_TRUE(Has(ml_rows[0].at("sigma_source"), "method ml"));
  EXPECT_LT(Value(ml_rows[0], "peak_a_g_sigma"), 0.9 * Value(rows[0], "peak_a_g_sigma"));
  // Both estimate the same impact: peaks within 5 of their σ of each other.
  EXPECT_NEAR(Value(ml_rows[0], "peak_a_g"), Value(rows[0], "peak_a_g"),
              5 * Value(rows[0], "peak_a_g_sigma"));
}

TEST_F(ImpactCli, KinematicsWithPerFrameSigmaGiveSigmaColumns) {
  // The truth kinematics of impact 1 with the σ columns of `kinematics --sigma`: noise
  // 0.5 g on each a axis, 20 rad/s² on ω̇, 0.05 rad/s on ω per frame, and a
  // calibration part on a of 1 % of |a| on each axis, uncorrelated between axes — the
  // same error in every frame: δa = 0.01 |a| z with one z ∈ R³ per draw, so
  // δ|a| = 0.01 |a| (â·z) has σ 0.01 |a| at the peak.
  const std::string k = *dir_ + "/k_sigma.csv", old = *dir_ + "/k_sigma_old.csv";
  for (const std::string& path : {k, old}) {
    std::ofstream f(path);
    f << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z";
    for (const char* c : kKinematicsSigmaColumns) f << "," << c;
    if (path == k)
      for (const char* c : kKinematicsSigmaSplitColumns) f << "," << c;
    f << "\n";
    f.precision(17);
    for (const KinematicsSample& s : (*truth_)[0]) {
      const double noise_a = 0.5 * 9806.65, cal_a = 0.01 * s.a.norm();
      const double total_a = std::hypot(noise_a, cal_a);
      f << s.t << "," << s.wdot.x() << "," << s.wdot.y() << "," << s.wdot.z() << ","
        << s.a.x() << "," << s.a.y() << "," << s.a.z() << "," << s.w.x() << "," << s.w.y()
        << "," << s.w.z() << ",20,20,20," << total_a << "," << total_a << "," << total_a
        << ",0.05,0.05,0.05";
      if (path == k) {
        f << ",0,0,0," << cal_a << "," << cal_a << "," << cal_a << ",0,0,0";  // cal
        f << ",20,20,20," << noise_a << "," << noise_a << "," << noise_a
          << ",0.05,0.05,0.05";     // noise
        f << ",0,0,0,0,0,0,0,0,0";  // correlations
      }
      f << "\n";
    }
  }
  const std::string out = *dir_ + "/k_sigma_impacts.csv";
  auto r = RunShct("impact --kinematics=" + k + "," + TrialPath(0) + " --out=" + out);
  // The second "kinematics" file is a voltage trial: refused, naming it.
  ASSERT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, TrialPath(0))) << r.err;
  EXPECT_FALSE(FileExists(out));
  r = RunShct("impact --kinematics=" + k + " --out=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(
      r.out, std::string("σ: ") + kKinematicsFileSigmaSource + ", 200 Monte Carlo draws"))
      << r.out;
  const auto rows = ParseCsv(ReadFile(out));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].at("sigma_draws"), "200");
  // The source holds commas: quoted in the file (ParseCsv here does not unquote); then
  // the consistency column: "unknown", the file has no verdict line (after the quoted
  // source, so ParseCsv's columns are off there: checked in the text).
  EXPECT_TRUE(Has(ReadFile(out),
                  std::string(",200,\"") + kKinematicsFileSigmaSource + "\",unknown\n"));
  // Peak |a| at 60 g ≫ the noise: its σ² is the common part's (0.01 · peak)² plus the
  // filtered noise along a, (0.5 g)² · ratio (CFC 1000 at 20 kHz); 200 draws: 5 %
  // standard error, the peak's argmax wander adds a little: 25 %.
  const double peak = Value(rows[0], "peak_a_g");
  const double expected =
      std::hypot(0.01 * peak, 0.5 * std::sqrt(NoiseRatio(1000, 20000)));
  EXPECT_NEAR(Value(rows[0], "peak_a_g_sigma"), expected, 0.25 * expected);
  EXPECT_GT(Value(rows[0], "hic15_sigma"), 0.0);
  EXPECT_GT(Value(rows[0], "bric_sigma"), 0.0);
  // A file with the nine sigma_* only (before issue 18's split): no σ, and why.
  r = RunShct("impact --kinematics=" + old + " --out=" + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "do not say which part of the σ is common to its frames"))
      << r.err;
  const auto old_rows = ParseCsv(ReadFile(out));
  ASSERT_EQ(old_rows.size(), 1u);
  EXPECT_EQ(old_rows[0].at("sigma_source"), "none");
  EXPECT_EQ(old_rows[0].count("hic15_sigma"), 0u);
}

TEST_F(ImpactCli, ErrorsNameTheTrialAndLeaveOutAlone) {
  const std::string out = *dir_ + "/kept.csv";
  std::ofstream(out) << "previous\n";
  // A trial at 1 kHz: CFC 1000 cannot be run on it.
  const std::string slow = *dir_ + "/slow.csv";
  std::filesystem::copy_file(*dir_ + "/rest.csv", slow,
                             std::filesystem::copy_options::overwrite_existing);
  auto r = RunShct("impact" + Calibrated() + " --trial=" + TrialPath(0) + "," + slow +
                   " --out=" + out + " --plots=" + *dir_ + "/no_plots");
  ASSERT_NE(r.exit_code, 0);
  EXPECT_TRUE(
      Has(r.err, "shct impact: " + slow + ": linear acceleration: CFC 1000 needs"))
      << r.err;
  EXPECT_EQ(ReadFile(out), "previous\n");
  EXPECT_FALSE(FileExists(*dir_ + "/no_plots"));
  // A missing trial.
  r = RunShct("impact" + Calibrated() + " --trial=" + TrialPath(0) + "," + *dir_ +
              "/nope.csv --out=" + out);
  ASSERT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "nope.csv")) << r.err;
  EXPECT_EQ(ReadFile(out), "previous\n");
  // --out checked before any work; the two kinds of input are exclusive.
  r = RunShct("impact" + Calibrated() + " --trial=" + TrialPath(0) + " --out=" + *dir_ +
              "/missing_folder/x.csv");
  ASSERT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "--out")) << r.err;
  r = RunShct("impact --kinematics=x.csv" + Calibrated() + " --trial=" + TrialPath(0) +
              " --out=" + out);
  ASSERT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "either --calibration")) << r.err;
  r = RunShct("impact --cfc_standard=nhtsa --kinematics=x.csv --out=" + out);
  EXPECT_TRUE(Has(r.err, "expected sae or iso")) << r.err;
  EXPECT_EQ(ReadFile(out), "previous\n");
}

}  // namespace
}  // namespace shct
