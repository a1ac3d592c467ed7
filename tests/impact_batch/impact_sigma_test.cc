// The impact metrics' σ (issue 18): `impact --kinematics` on a σ file draws the
// calibration part once per trial and the noise per frame, and gives the σ that
// `impact --calibration` gives on the same trial; both are the spread of the metrics'
// errors against the simulator's truth over calibrations drawn within their stated
// covariance; a draw independent between frames (what `impact` did before) is far too
// small. A simulated impact (sim/impact.h) of the default campaign, simulated
// noise-free; noise and calibration errors are drawn here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "impact_batch/impact_batch.h"
#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics_ml.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"

namespace shct {
namespace {

using testing_util::ZStatistics;

constexpr double kAccNoiseV = 0.4e-3, kGyroNoiseV = 0.3e-3;  // sim defaults
// The stated calibration uncertainty (1-σ), as tests/kinematics/kinematics_sigma_test:
// sensitivities 1 %, accelerometer axes 0.5°, positions 1 mm, gyro axes 0.3°.
constexpr double kRelS = 0.01, kAccAxisDeg = 0.5, kPosMm = 1.0, kGyroAxisDeg = 0.3;

// The stated covariance as the calibration's "shct-covariance/1" blocks.
Calibration WithCovariance(Calibration c) {
  nlohmann::ordered_json channels = nlohmann::ordered_json::object();
  const auto block = [](const Eigen::MatrixXd& m, const std::vector<std::string>& names) {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (int a = 0; a < m.rows(); ++a) {
      nlohmann::ordered_json row = nlohmann::ordered_json::array();
      for (int b = 0; b < m.cols(); ++b) row.push_back(m(a, b));
      rows.push_back(row);
    }
    return nlohmann::ordered_json{{"parameters", names}, {"matrix", rows}};
  };
  const auto axis_cov = [](const Eigen::Vector3d& n, double deg) {
    const double s = deg * M_PI / 180.0;
    return Eigen::Matrix3d(0.5 * s * s *
                           (Eigen::Matrix3d::Identity() - n * n.transpose()));
  };
  for (const AccelerometerCalibration& a : c.accelerometers) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(7, 7);
    m(0, 0) = std::pow(kRelS * a.sensitivity, 2);
    m.block<3, 3>(1, 1) = axis_cov(a.axis.normalized(), kAccAxisDeg);
    m.block<3, 3>(4, 4) = kPosMm * kPosMm * Eigen::Matrix3d::Identity();
    channels[a.channel] = block(m, {"S", "n_x", "n_y", "n_z", "r_x", "r_y", "r_z"});
  }
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(4, 4);
    m(0, 0) = std::pow(kRelS * g.sensitivity, 2);
    m.block<3, 3>(1, 1) = axis_cov(g.axis.normalized(), kGyroAxisDeg);
    channels[g.channel] = block(m, {"S", "n_x", "n_y", "n_z"});
  }
  c.covariance = {{"format", "shct-covariance/1"}, {"channels", channels}};
  return c;
}

// A calibration drawn here from the stated covariance about the truth (S·(1 + kRelS z),
// the axis tilted by a tangent Gaussian of the stated rms angle, positions + N(0,
// kPosMm²)), carrying the stated covariance.
Calibration DrawCalibration(const Calibration& truth, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  const auto tilt = [&](const Eigen::Vector3d& axis, double deg) {
    const Eigen::Vector3d n = axis.normalized();
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const double s = deg * M_PI / 180.0 / std::sqrt(2.0);
    return Eigen::Vector3d((n + s * z(rng) * t1 + s * z(rng) * t2).normalized());
  };
  Calibration c = truth;
  for (AccelerometerCalibration& a : c.accelerometers) {
    a.sensitivity *= 1.0 + kRelS * z(rng);
    a.axis = tilt(a.axis, kAccAxisDeg);
    for (int k = 0; k < 3; ++k) a.position_mm[k] += kPosMm * z(rng);
  }
  for (GyroscopeCalibration& g : c.gyroscopes) {
    g.sensitivity *= 1.0 + kRelS * z(rng);
    g.axis = tilt(g.axis, kGyroAxisDeg);
  }
  return WithCovariance(c);
}

Trial Noisy(const Trial& clean, const Calibration& c, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  Trial t = clean;
  for (const AccelerometerCalibration& a : c.accelerometers)
    for (double& v : t.MutableColumn(a.channel)) v += kAccNoiseV * z(rng);
  for (const GyroscopeCalibration& g : c.gyroscopes)
    for (double& v : t.MutableColumn(g.channel)) v += kGyroNoiseV * z(rng);
  return t;
}

struct ImpactTrialSetup {
  std::string dir;  // rest.csv, impact_1.csv (one noise realisation)
  Calibration truth;
  sim::SimulatedTrial rest, impact;  // noise-free
};

const ImpactTrialSetup& Simulated() {
  static const ImpactTrialSetup s = [] {
    sim::CampaignOptions options;
    options.impact_trials = 1;
    options.duration_scale = 0.05;
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
    EXPECT_TRUE(campaign.ok()) << campaign.status().message();
    sim::NoiseOptions none = sim::NoiseOptions::NoiseFree();
    none.adc_bits = 0;
    ImpactTrialSetup out;
    out.truth = campaign->TrueCalibration();
    out.rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"), none);
    out.impact = campaign->Simulate(campaign->FindTrial(0, "impact_1.csv"), none);
    out.dir = ::testing::TempDir() + "shct_impact_sigma/";
    std::filesystem::create_directories(out.dir);
    std::mt19937_64 rng(18);
    EXPECT_TRUE(
        WriteTrialCsv(out.dir + "rest.csv", Noisy(out.rest.trial, out.truth, rng)).ok());
    EXPECT_TRUE(
        WriteTrialCsv(out.dir + "impact_1.csv", Noisy(out.impact.trial, out.truth, rng))
            .ok());
    return out;
  }();
  return s;
}

// The metrics compared (the others are times, per-axis peaks and dwell).
const std::vector<std::string> kMetrics = {
    "hic15", "hic36", "peak_a_g", "peak_w_rad_s", "peak_wdot_rad_s2", "bric"};
size_t MetricIndex(const std::string& name) {
  const auto& names = ImpactMetricNames();
  return static_cast<size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

ImpactBatchOptions Options(int draws) {
  ImpactBatchOptions o;  // the default CFC filters
  o.monte_carlo.draws = draws;
  o.threads = 1;
  return o;
}

struct Sigmas {
  std::vector<double> from_file, from_calibration, frame_independent;
};

// σ of the metrics three ways on the same trial with calibration `c` and rest trial
// `rest` (in the setup's folder): the σ file through KinematicsFileSource, the trial
// through CalibratedTrialSource, and the file's total σ drawn independently per frame.
// `warnings` gets those of kinematics, of the calibrated source and of both batches.
Sigmas ThreeWays(const Calibration& c,
                 const std::string& rest,
                 const std::string& name,
                 KinematicsMethod method,
                 int draws,
                 Warnings* warnings) {
  const ImpactTrialSetup& s = Simulated();
  const std::string k_path = s.dir + name + ".csv";
  KinematicsFileOptions ko;
  ko.method = method;
  ko.sigma = true;
  Status written = ComputeKinematicsFile(
      c, s.dir + rest, {0, 0, -1}, s.dir + "impact_1.csv", k_path, warnings, nullptr,
      kDefaultMaxTimeJitter, RestCheckOptions(), ko);
  EXPECT_TRUE(written.ok()) << written.message();
  Sigmas out;
  StatusOr<std::vector<ImpactTrialResult>> file =
      RunImpactBatch({k_path}, KinematicsFileSource(), Options(draws));
  EXPECT_TRUE(file.ok()) << file.status().message();
  EXPECT_EQ((*file)[0].sigma_source, kKinematicsFileSigmaSource);
  out.from_file = (*file)[0].sigma;
  warnings->insert(warnings->end(), (*file)[0].warnings.begin(),
                   (*file)[0].warnings.end());

  CalibratedSourceOptions so;
  so.method = method;
  so.sigma = true;
  StatusOr<ImpactKinematicsSource> source =
      CalibratedTrialSource(c, s.dir + rest, {0, 0, -1}, kDefaultMaxTimeJitter,
                            RestCheckOptions(), warnings, so);
  EXPECT_TRUE(source.ok()) << source.status().message();
  StatusOr<std::vector<ImpactTrialResult>> trial =
      RunImpactBatch({s.dir + "impact_1.csv"}, *source, Options(draws));
  EXPECT_TRUE(trial.ok()) << trial.status().message();
  out.from_calibration = (*trial)[0].sigma;
  warnings->insert(warnings->end(), (*trial)[0].warnings.begin(),
                   (*trial)[0].warnings.end());

  KinematicsSeries total;
  StatusOr<KinematicsSeries> k =
      ReadKinematicsCsv(k_path, std::numeric_limits<double>::infinity(), nullptr, &total);
  EXPECT_TRUE(k.ok());
  MonteCarloOptions mc;
  mc.draws = draws;
  StatusOr<std::vector<double>> independent = MonteCarloImpactSigma(
      MakeIndependentFrameDraw(*k, total), Options(draws).impact, mc);
  EXPECT_TRUE(independent.ok());
  out.frame_independent = *independent;
  return out;
}

// The truth's calibration with the stated covariance, 400 draws, computed once per
// method for the tests below.
const Sigmas& WithStatedCovariance(KinematicsMethod method) {
  static std::map<KinematicsMethod, Sigmas> done;
  auto it = done.find(method);
  if (it == done.end()) {
    Warnings warnings;
    it = done.emplace(method, ThreeWays(WithCovariance(Simulated().truth), "rest.csv",
                                        std::string("K_") + KinematicsMethodName(method),
                                        method, 400, &warnings))
             .first;
    EXPECT_TRUE(warnings.empty()) << warnings[0].message;
  }
  return it->second;
}

bool HasWarning(const Warnings& w, const std::string& text) {
  return std::any_of(w.begin(), w.end(), [&](const Warning& x) {
    return x.message.find(text) != std::string::npos;
  });
}

// --kinematics against --calibration on the same trial: 400 draws each, so each σ is
// within ±3.5 % (1σ, 1/√(2·399)) and their ratio within ±5 %; 15 % is 3σ. The
// frame-independent draw of the same file's total σ must come out below half (it
// averages the calibration part away over a HIC window and misses it at a peak; were
// the common part drawn per frame, the first comparison would fail the same way).
TEST(ImpactSigmaTest, KinematicsFileGivesTheCalibrationRoutesSigma) {
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    const Sigmas& s = WithStatedCovariance(method);
    ASSERT_EQ(s.from_file.size(), ImpactMetricNames().size());
    ASSERT_EQ(s.from_calibration.size(), ImpactMetricNames().size());
    for (const std::string& name : kMetrics) {
      const size_t i = MetricIndex(name);
      const double ratio = s.from_file[i] / s.from_calibration[i];
      const double independent = s.frame_independent[i] / s.from_calibration[i];
      std::printf(
          "%-4s %-17s σ --kinematics %.4g, --calibration %.4g (ratio %.3f); "
          "frame-independent %.4g (%.3f of it)\n",
          KinematicsMethodName(method), name.c_str(), s.from_file[i],
          s.from_calibration[i], ratio, s.frame_independent[i], independent);
      EXPECT_GT(s.from_calibration[i], 0.0) << name;
      EXPECT_NEAR(ratio, 1.0, 0.15) << KinematicsMethodName(method) << " " << name;
      EXPECT_LT(independent, 0.5) << KinematicsMethodName(method) << " " << name;
    }
  }
}

// Against the truth: 200 realisations, each with its own calibration drawn within the
// stated covariance, rest noise and trial noise; each realisation's metrics minus the
// metrics of the simulator's truth kinematics (same filters), in units of the σ the
// σ file gives (one file, the truth's calibration with its stated covariance). The
// z's are independent between realisations: χ²₂₀₀ band per metric (p = 1e-3: mean z²
// within [0.70, 1.36]), which the same errors with σ ×3 or ÷3 must leave; the
// frame-independent σ must leave it too (the old draw, shown too small).
TEST(ImpactSigmaTest, KinematicsFileSigmaIsTheSpreadAgainstTheTruth) {
  const ImpactTrialSetup& s = Simulated();
  const Sigmas& sigmas = WithStatedCovariance(KinematicsMethod::kPinv);
  const ImpactOptions options = Options(2).impact;
  StatusOr<ImpactMetrics> truth =
      ComputeImpactMetrics(s.impact.truth_kinematics, options, nullptr);
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  const std::vector<double> expected = FlattenImpactMetrics(*truth);
  std::vector<ZStatistics> z(kMetrics.size()), z_independent(kMetrics.size());
  std::mt19937_64 rng(1820);
  for (int r = 0; r < 200; ++r) {
    const Calibration c = DrawCalibration(s.truth, rng);
    const Trial rest = Noisy(s.rest.trial, c, rng);
    const Trial trial = Noisy(s.impact.trial, c, rng);
    StatusOr<KinematicsPerturbation> p =
        KinematicsPerturbation::Create(c, rest, {0, 0, -1}, KinematicsMethod::kPinv);
    ASSERT_TRUE(p.ok()) << p.status().message();
    StatusOr<ImpactMetrics> m = ComputeImpactMetrics(p->Nominal(trial), options, nullptr);
    ASSERT_TRUE(m.ok()) << m.status().message();
    const std::vector<double> got = FlattenImpactMetrics(*m);
    for (size_t k = 0; k < kMetrics.size(); ++k) {
      const size_t i = MetricIndex(kMetrics[k]);
      z[k].Add(got[i] - expected[i], sigmas.from_file[i]);
      z_independent[k].Add(got[i] - expected[i], sigmas.frame_independent[i]);
    }
  }
  for (size_t k = 0; k < kMetrics.size(); ++k) {
    std::printf("%-17s truth %.4g: σ file %s; frame-independent σ: mean z² %.1f\n",
                kMetrics[k].c_str(), expected[MetricIndex(kMetrics[k])],
                z[k].Text().c_str(), z_independent[k].MeanZ2());
    EXPECT_TRUE(z[k].InBand(1e-3)) << kMetrics[k] << ": " << z[k].Text();
    EXPECT_TRUE(z[k].BandFailsWhenScaled(1e-3)) << kMetrics[k];
    EXPECT_FALSE(z_independent[k].InBand(1e-3)) << kMetrics[k];
  }
}

// What `kinematics --sigma` warns of its σ reaches `impact` by both routes: the truth's
// calibration without covariance or std (the calibration part is 0) and a noise-free
// rest trial (a common 1 mV assumed). The σ is then the noise alone, and the two routes
// still agree (the file drops the noise's correlations between axes: measured within
// 15 % here; 200 draws: ±7 % on the ratio, 1σ, so 30 % is 4σ).
TEST(ImpactSigmaTest, KinematicsWarningsReachImpactByBothRoutes) {
  const ImpactTrialSetup& s = Simulated();
  ASSERT_TRUE(WriteTrialCsv(s.dir + "rest_clean.csv", s.rest.trial).ok());
  Warnings warnings;
  const Sigmas sigmas = ThreeWays(s.truth, "rest_clean.csv", "K_nocov",
                                  KinematicsMethod::kPinv, 200, &warnings);
  for (const Warning& w : warnings) std::printf("warning: %s\n", w.message.c_str());
  // kinematics itself, the file route (named by the file), the calibrated route.
  const std::string k = s.dir + "K_nocov.csv: from kinematics: ";
  for (const std::string& who :
       {std::string("kinematics: "), k, std::string("impact: ")}) {
    EXPECT_TRUE(HasWarning(warnings, who + "the calibration has no covariance or std"))
        << who;
    EXPECT_TRUE(HasWarning(warnings, who + "the rest trial shows no noise")) << who;
  }
  for (const std::string& name : kMetrics) {
    const size_t i = MetricIndex(name);
    const double ratio = sigmas.from_file[i] / sigmas.from_calibration[i];
    std::printf("noise only: %-17s σ --kinematics %.4g, --calibration %.4g (%.3f)\n",
                name.c_str(), sigmas.from_file[i], sigmas.from_calibration[i], ratio);
    EXPECT_NEAR(ratio, 1.0, 0.3) << name;
  }
}

// A σ file written before the split (the nine sigma_* only): no σ, and a warning that
// says why, rather than a frame-independent draw called the metrics' σ.
TEST(ImpactSigmaTest, AnOldSigmaFileGivesNoSigmaAndSaysWhy) {
  const ImpactTrialSetup& s = Simulated();
  WithStatedCovariance(KinematicsMethod::kPinv);  // writes K_pinv.csv
  KinematicsSeries sigma;
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(
      s.dir + "K_pinv.csv", std::numeric_limits<double>::infinity(), nullptr, &sigma);
  ASSERT_TRUE(k.ok());
  const std::string old = s.dir + "K_old.csv";
  KinematicsCsvWriter w;
  ASSERT_TRUE(w.Open(old, KinematicsNumberFormat::kFixed, true, true).ok());
  for (size_t f = 0; f < k->size(); ++f) {
    double v[9];
    for (int a = 0; a < 9; ++a) v[a] = KinematicsComponent(sigma[f], a);
    w.Append((*k)[f], 0, v);
  }
  ASSERT_TRUE(w.Commit().ok());
  StatusOr<std::vector<ImpactTrialResult>> r =
      RunImpactBatch({old}, KinematicsFileSource(), Options(20));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE((*r)[0].sigma.empty());
  EXPECT_EQ(FormatImpactCsv(*r).find("_sigma,"), std::string::npos);
  EXPECT_TRUE(HasWarning((*r)[0].warnings,
                         old + ": impact: the file's sigma_* columns do not say which "
                               "part of the σ is common to its frames"));
}

}  // namespace
}  // namespace shct
