// Consistency of the σ of `kinematics --sigma` and of `impact --kinematics` (issue 18):
// over N seeds, are the reported σ the actual spread of the errors against the
// simulator's truth? A tool, not a CI test (minutes); it registers no Google Benchmark
// and has its own main(). tests/kinematics/kinematics_sigma_test.cc and
// tests/impact_batch/impact_sigma_test.cc run the same on one impact.
//
// For seeds 1..N (N = $SHCT_KIN_CAMPAIGNS, default 200): the default campaign with one
// impact (sim/impact.h: 100 ms at 20 kHz; each seed its own helmet, offsets, impact
// and noise, the campaign's noise model, ADC included), its rest trial and impact_1
// written to a temporary folder; a calibration drawn about the truth within a stated
// covariance, which it carries (sensitivities 1 %, accelerometer axes 0.5°, positions
// 1 mm per coordinate, gyro axes 0.3°; the size of a typical calibration's budget, so
// that the calibration part dominates at the peak as it does in use); then
// ComputeKinematicsFile (--sigma, method $SHCT_KIN_METHOD = pinv or ml, default pinv)
// and RunImpactBatch on the σ file (KinematicsFileSource, $SHCT_KIN_SIGMA_DRAWS draws,
// default 100: each σ itself uncertain by 7 %, which raises mean z² by ≈ 1.5 %).
// Classes (e = estimate − truth, σ the reported 1-σ):
//   kin <output> rest   the σ file's sigma_* per axis 2 ms before the pulse (noise and
//                       the rest offsets' error) — 3 samples per seed
//   kin <output> peak   the same at the frame of the truth's peak |a| (the calibration
//                       part dominates) — 3 samples per seed
//   <metric>            an impact metric of the σ file against the same metric of the
//                       simulator's truth kinematics (same filters), σ from the file's
//                       split (common part once per trial, noise per frame)
//   <metric> indep.     the same error against the σ a frame-independent draw of the
//                       file's total σ gives (what `impact --kinematics` did before)
// Columns (as benchmarks/refine_consistency_benchmark.cc): n, rms_e, rms_σ, ratio =
// rms_e / rms_σ (target 0.8–1.25), mean_z² (target 0.7–1.4), max|z|. Samples of one
// seed share its calibration: the z's are independent between seeds, not within.
#include <glog/logging.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "impact/impact_metrics.h"
#include "impact_batch/impact_batch.h"
#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics.h"
#include "kinematics/kinematics_ml.h"
#include "sim/campaign.h"

namespace shct {
namespace {

constexpr double kRelS = 0.01, kAccAxisDeg = 0.5, kPosMm = 1.0, kGyroAxisDeg = 0.3;
constexpr double kPi = 3.14159265358979323846;

struct ClassStats {
  std::string name;
  size_t n = 0;
  double e2 = 0.0, s2 = 0.0, z2 = 0.0, zmax = 0.0;
  void Add(double e, double sigma) {
    if (!(sigma > 0.0)) return;
    ++n;
    e2 += e * e;
    s2 += sigma * sigma;
    z2 += (e / sigma) * (e / sigma);
    zmax = std::max(zmax, std::abs(e / sigma));
  }
};

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

// The stated covariance as "shct-covariance/1" blocks, and a calibration drawn from it
// about the truth (as tests/impact_batch/impact_sigma_test.cc).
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
    const double s = deg * kPi / 180.0;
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

Calibration DrawCalibration(const Calibration& truth, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  const auto tilt = [&](const Eigen::Vector3d& axis, double deg) {
    const Eigen::Vector3d n = axis.normalized();
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const double s = deg * kPi / 180.0 / std::sqrt(2.0);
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

int Run() {
  const int seeds = EnvInt("SHCT_KIN_CAMPAIGNS", 200);
  const int draws = EnvInt("SHCT_KIN_SIGMA_DRAWS", 100);
  const char* method_env = std::getenv("SHCT_KIN_METHOD");
  StatusOr<KinematicsMethod> method =
      ParseKinematicsMethod(method_env && *method_env ? method_env : "pinv");
  CHECK(method.ok()) << method.status().message();
  CHECK_GT(seeds, 0);
  CHECK_GT(draws, 1);
  const std::string root =
      "/tmp/shct_kinematics_impact_consistency_" + std::to_string(::getpid());
  std::filesystem::create_directories(root);

  const char* kOutput[3] = {"ω̇", "a₀ − g", "ω"};
  std::vector<ClassStats> kin(6);
  for (int q = 0; q < 3; ++q) {
    kin[q].name = std::string("kin ") + kOutput[q] + " rest";
    kin[3 + q].name = std::string("kin ") + kOutput[q] + " peak";
  }
  const std::vector<std::string> metrics = {"hic15", "peak_a_g", "peak_w_rad_s",
                                            "peak_wdot_rad_s2", "bric"};
  std::vector<ClassStats> split(metrics.size()), indep(metrics.size());
  std::vector<size_t> index;
  for (size_t k = 0; k < metrics.size(); ++k) {
    split[k].name = metrics[k];
    indep[k].name = metrics[k] + " indep.";
    const auto& names = ImpactMetricNames();
    index.push_back(static_cast<size_t>(
        std::find(names.begin(), names.end(), metrics[k]) - names.begin()));
  }
  const auto t0 = std::chrono::steady_clock::now();
  int failed = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    sim::CampaignOptions options;
    options.seed = static_cast<uint64_t>(seed);
    options.impact_trials = 1;
    options.duration_scale = 0.05;
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
    CHECK(campaign.ok()) << campaign.status().message();
    const sim::SimulatedTrial rest =
        campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
    const sim::SimulatedTrial impact =
        campaign->Simulate(campaign->FindTrial(0, "impact_1.csv"));
    const std::string dir = root + "/seed_" + std::to_string(seed) + "/";
    std::filesystem::create_directories(dir);
    CHECK(WriteTrialCsv(dir + "rest.csv", rest.trial).ok());
    CHECK(WriteTrialCsv(dir + "impact_1.csv", impact.trial).ok());
    std::mt19937_64 rng(1000 + static_cast<uint64_t>(seed));
    const Calibration c = DrawCalibration(campaign->TrueCalibration(), rng);
    KinematicsFileOptions ko;
    ko.method = *method;
    ko.sigma = true;
    Warnings warnings;
    const Status k = ComputeKinematicsFile(
        c, dir + "rest.csv", {0, 0, -1}, dir + "impact_1.csv", dir + "K.csv", &warnings,
        nullptr, kDefaultMaxTimeJitter, RestCheckOptions(), ko);
    if (!k.ok()) {
      std::fprintf(stderr, "seed %d: kinematics failed: %s\n", seed, k.message().c_str());
      ++failed;
      std::filesystem::remove_all(dir);
      continue;
    }
    KinematicsSeries sigma;
    StatusOr<KinematicsSeries> x = ReadKinematicsCsv(
        dir + "K.csv", std::numeric_limits<double>::infinity(), nullptr, &sigma);
    CHECK(x.ok()) << x.status().message();
    const KinematicsSeries& truth = impact.truth_kinematics;
    CHECK_EQ(truth.size(), x->size());
    size_t peak = 0;
    for (size_t f = 0; f < truth.size(); ++f)
      if (truth[f].a.norm() > truth[peak].a.norm()) peak = f;
    const double rate = (x->size() - 1) / (x->back().t - x->front().t);
    const size_t before =
        static_cast<size_t>(std::max(0.0, campaign->impacts()[0].start_s - 0.002) * rate);
    for (int a = 0; a < 9; ++a) {
      kin[a / 3].Add(
          KinematicsComponent((*x)[before], a) - KinematicsComponent(truth[before], a),
          KinematicsComponent(sigma[before], a));
      kin[3 + a / 3].Add(
          KinematicsComponent((*x)[peak], a) - KinematicsComponent(truth[peak], a),
          KinematicsComponent(sigma[peak], a));
    }
    ImpactBatchOptions io;
    io.monte_carlo.draws = draws;
    io.threads = 1;
    StatusOr<std::vector<ImpactTrialResult>> r =
        RunImpactBatch({dir + "K.csv"}, KinematicsFileSource(), io);
    CHECK(r.ok()) << r.status().message();
    StatusOr<ImpactMetrics> m_truth = ComputeImpactMetrics(truth, io.impact, nullptr);
    CHECK(m_truth.ok()) << m_truth.status().message();
    MonteCarloOptions mc;
    mc.draws = draws;
    StatusOr<std::vector<double>> s_indep =
        MonteCarloImpactSigma(MakeIndependentFrameDraw(*x, sigma), io.impact, mc);
    CHECK(s_indep.ok()) << s_indep.status().message();
    const std::vector<double> got = FlattenImpactMetrics((*r)[0].metrics);
    const std::vector<double> expected = FlattenImpactMetrics(*m_truth);
    for (size_t k2 = 0; k2 < metrics.size(); ++k2) {
      const size_t i = index[k2];
      split[k2].Add(got[i] - expected[i], (*r)[0].sigma[i]);
      indep[k2].Add(got[i] - expected[i], (*s_indep)[i]);
    }
    std::filesystem::remove_all(dir);
    if (seed % 20 == 0) std::fprintf(stderr, "%d seeds\n", seed);
  }
  std::filesystem::remove_all(root);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "kinematics --sigma (method %s) and impact --kinematics σ against the "
      "truth: %d seeds (%d failed), %d draws per impact σ, %.0f s\n",
      KinematicsMethodName(*method), seeds, failed, draws, seconds);
  std::printf("%-22s %6s %12s %12s %7s %8s %7s\n", "class", "n", "rms_e", "rms_σ",
              "ratio", "mean_z²", "max|z|");
  const auto row = [](const ClassStats& s) {
    if (s.n == 0) return;
    const double rms_e = std::sqrt(s.e2 / s.n), rms_s = std::sqrt(s.s2 / s.n);
    std::printf("%-22s %6zu %12.4g %12.4g %7.3f %8.3f %7.2f\n", s.name.c_str(), s.n,
                rms_e, rms_s, rms_e / rms_s, s.z2 / s.n, s.zmax);
  };
  for (const ClassStats& s : kin) row(s);
  for (const ClassStats& s : split) row(s);
  for (const ClassStats& s : indep) row(s);
  return failed == 0 ? 0 : 1;
}

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  (void)argc;
  google::InitGoogleLogging(argv[0]);
  return shct::Run();
}
