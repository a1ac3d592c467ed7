// The kinematics estimators against the truth and the Cramér–Rao bound (issue 12):
// `--method=pinv` (the seed's 12-unknown pseudo-inverse) vs `--method=ml` (gyro-aided
// maximum likelihood, kinematics/kinematics_ml.h) on simulated trials of the simulator's
// default helmet (20 accelerometers, 3 gyros, 0.4 / 0.3 mV noise, 16-bit ADC):
//   - the three SVVP DP motions (sim/options.h kSvvpSingleAxis, kSvvpSame,
//     kSvvpDifferent), 10 s at 1 kHz, rest 5 s — the setup of tests/kinematics/
//     kinematics_end_to_end_test.cc SvvpTest, whose |ω̇| figure (Verify at 2 Hz) is the
//     pinv's 1.08 % on the single-axis motion;
//   - impact-like pulses (made here with sim's PoseFunction machinery: a rotation by
//     Θ·SmoothStep over 12 ms about a tilted axis and a translation by D·SmoothStep,
//     |ω| ≈ 20 rad/s, |ω̇| ≈ 5 krad/s², ≈ 50 g), 100 ms at 20 kHz; sim/impact.h of the
//     simulator's own impact trials can replace them once merged.
// Calibrations: "true" = the simulator's truth (truth.json: only the noise remains),
// "calibrated" = the seed's linear pipeline (calibrate-so, -mp, -dp, -gyro,
// save-cluster: pipeline/pipeline.h) on the same helmet's simulated campaign
// (duration_scale 0.5, seed 1) — its own calibration errors then add a bias that no
// estimator removes.
// Per motion, calibration and method: the per-frame rms error per axis against the
// truth (unfiltered), next to the CRB's rms σ (√ of the mean over frames of the CRB's
// diagonal at the true ω, noise σ measured on the rest trial); for the DP motions
// also the RMSE of |ω̇| in % of its rms after Verify's 2 Hz zero-phase filter (the
// SVVP figure). Printed as a Markdown table, then the per-frame cost of each method
// (Google Benchmark, BM_Apply).
#include <benchmark/benchmark.h>
#include <glog/logging.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "kinematics/kinematics_ml.h"
#include "models/geometry.h"
#include "pipeline/pipeline.h"
#include "sim/campaign.h"
#include "sim/motions.h"
#include "sim/trial_simulation.h"
#include "verify/verify.h"

namespace shct {
namespace {

struct Motion {
  std::string name;
  sim::SimulatedTrial trial;
  Trial rest;
  bool dp = false;
};

// Impact-like pulse k (axes and sizes vary with k).
sim::PoseFunction ImpactPose(int k) {
  const Eigen::Vector3d axes[4] = {
      {0.3, 1.0, -0.4}, {1.0, 0.2, 0.3}, {-0.2, 0.4, 1.0}, {0.7, -0.7, 0.2}};
  const Eigen::Vector3d dirs[4] = {
      {1.0, -0.5, 0.3}, {0.2, 1.0, 0.1}, {-1.0, 0.3, 0.4}, {0.1, 0.3, 1.0}};
  const Eigen::Vector3d axis = axes[k % 4].normalized(), dir = dirs[k % 4].normalized();
  // T = 12 ms: |ω| peaks at (35/16)·Θ/T, |ω̇| at ≈ 7.5·Θ/T², |a₀| at ≈ 7.5·D/T².
  const double t0 = 0.02, T = 0.012, theta = 0.11 * (1.0 + 0.1 * k), D = 9.0;
  return [=](double t) {
    const double s = sim::SmoothStep((t - t0) / T);
    RigidTransform x;
    x.R = Eigen::AngleAxisd(theta * s, axis).toRotationMatrix();
    x.t = Eigen::Vector3d(0, 0, 1500) + D * s * dir;
    return x;
  };
}

std::vector<Motion> Motions() {
  std::vector<Motion> out;
  const std::pair<sim::DpMotionPreset, const char*> presets[3] = {
      {sim::DpMotionPreset::kSvvpSingleAxis, "DP single axis"},
      {sim::DpMotionPreset::kSvvpSame, "DP same"},
      {sim::DpMotionPreset::kSvvpDifferent, "DP different"}};
  for (const auto& [preset, name] : presets) {
    sim::CampaignOptions options;  // seed 1: the helmet of the calibrated pipeline
    options.duration_scale = 0.05;
    options.truth.dp_verify = sim::DpMotion(preset);
    options.truth.rest_s = 100.0;       // × 0.05 = 5 s
    options.truth.dp_verify_s = 200.0;  // × 0.05 = 10 s
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
    CHECK(campaign.ok()) << campaign.status().message();
    Motion m;
    m.name = name;
    m.dp = true;
    m.rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial;
    m.trial = campaign->Simulate(campaign->FindTrial(0, "dp_verify.csv"));
    out.push_back(std::move(m));
  }
  // Impacts: 4 pulses of 100 ms at 20 kHz, pooled into one row.
  sim::CampaignOptions options;
  options.duration_scale = 0.05;
  options.truth.rest_s = 100.0;
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  CHECK(campaign.ok());
  sim::SensorSetup setup;
  setup.helmet = &campaign->helmet();
  setup.offsets = campaign->session_offsets()[0];
  setup.gravity_mm_s2 = options.truth.gravity_mm_s2;
  setup.diff_step_s =
      1e-4;  // the pulse's 12 ms time scale (tests/kinematics/kinematics_sigma)
  const Trial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial;
  for (int k = 0; k < 4; ++k) {
    sim::TrialPlan plan;
    plan.rate_hz = 20000.0;
    plan.frames = 2000;
    plan.world_from_helmet = ImpactPose(k);
    Motion m;
    m.name = "impact " + std::to_string(k + 1);
    m.rest = rest;
    m.trial = sim::SimulateTrial(plan, setup, options.noise, 100 + k);
    out.push_back(std::move(m));
  }
  return out;
}

Calibration CalibratedHelmet() {
  const std::string dir = "/tmp/shct_estimator_benchmark_" + std::to_string(::getpid());
  CHECK_EQ(std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str()), 0);
  sim::CampaignOptions options;
  options.duration_scale = 0.5;
  CHECK(sim::SimulateCampaign(options, dir, nullptr).ok());
  CHECK_EQ(std::system(("mkdir -p " + dir + "/out").c_str()), 0);
  StatusOr<PipelineResult> r = RunLinearPipeline(dir + "/session.yaml", dir + "/out");
  CHECK(r.ok()) << r.status().message();
  std::system(("rm -rf " + dir).c_str());
  return r->helmet;
}

KinematicsSeries Run(const KinematicsEstimator& est, const Trial& trial) {
  const auto& ac = est.pinv().accelerometer_channels();
  const auto& gc = est.pinv().gyroscope_channels();
  std::vector<const double*> a, g;
  for (const auto& ch : ac) a.push_back(trial.Column(ch).data());
  for (const auto& ch : gc) g.push_back(trial.Column(ch).data());
  std::vector<double> va(ac.size()), vg(gc.size());
  KinematicsWorkspace ws;
  KinematicsSeries out(trial.frames());
  for (size_t f = 0; f < trial.frames(); ++f) {
    for (size_t i = 0; i < a.size(); ++i) va[i] = a[i][f];
    for (size_t j = 0; j < g.size(); ++j) vg[j] = g[j][f];
    out[f] = est.Apply(trial.Column("t")[f], va.data(), vg.data(), &ws);
  }
  return out;
}

std::string Triple(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "%.3g / %.3g / %.3g", v.x(), v.y(), v.z());
  return b;
}

struct Row {
  KinematicsVector err2 = KinematicsVector::Zero(), crb = KinematicsVector::Zero();
  size_t frames = 0;
  double pct_wdot = -1.0;
};

void PrintTable() {
  const std::vector<Motion> motions = Motions();
  const std::pair<const char*, Calibration> calibrations[2] = {
      {"true", sim::TrueCalibration(sim::CampaignOptions())},
      {"calibrated", CalibratedHelmet()}};
  std::printf(
      "| motion | calibration | method | ω̇ rms error x / y / z (rad/s²) | CRB σ ω̇ "
      "(rad/s²) | \\|ω̇\\| 2 Hz | a₀ − g rms error (mm/s²) | CRB σ a₀ − g (mm/s²) | ω "
      "rms error (rad/s) | CRB σ ω (rad/s) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  const char* groups[4] = {"DP single axis", "DP same", "DP different", "impact"};
  for (const auto& [cal_name, cal] : calibrations) {
    for (const char* group : groups) {
      for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
        Row row;
        for (const Motion& m : motions) {
          if (m.name.rfind(group, 0) != 0) continue;
          KinematicsEstimatorOptions o;
          o.method = method;
          StatusOr<KinematicsEstimator> est =
              KinematicsEstimator::Create(cal, m.rest, {0, 0, -1}, o);
          CHECK(est.ok()) << est.status().message();
          const KinematicsSeries k = Run(*est, m.trial.trial);
          const KinematicsSeries& truth = m.trial.truth_kinematics;
          for (size_t f = 0; f < k.size(); ++f) {
            row.err2 += (ToVector(k[f]) - ToVector(truth[f])).cwiseAbs2();
            StatusOr<KinematicsCovariance> crb =
                KinematicsCrb(cal, est->noise(), truth[f].w);
            CHECK(crb.ok());
            row.crb += crb->diagonal();
          }
          row.frames += k.size();
          if (m.dp) {
            VerifyOptions v;
            v.cutoff_hz = 2.0;  // as SvvpTest
            VerificationResult ref;
            StatusOr<VerificationResult> r = Verify(k, truth, v, &ref);
            CHECK(r.ok()) << r.status().message();
            row.pct_wdot = 100.0 * r->wdot_norm / ref.wdot_norm;
          }
        }
        const KinematicsVector rms = (row.err2 / row.frames).cwiseSqrt();
        const KinematicsVector crb = (row.crb / row.frames).cwiseSqrt();
        char pct[32] = "—";
        if (row.pct_wdot >= 0) std::snprintf(pct, sizeof pct, "%.2f %%", row.pct_wdot);
        std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", group,
                    cal_name, KinematicsMethodName(method),
                    Triple(rms.segment<3>(0)).c_str(), Triple(crb.segment<3>(0)).c_str(),
                    pct, Triple(rms.segment<3>(3)).c_str(),
                    Triple(crb.segment<3>(3)).c_str(), Triple(rms.segment<3>(6)).c_str(),
                    Triple(crb.segment<3>(6)).c_str());
      }
    }
  }
  std::fflush(stdout);
}

// Per-frame cost of Apply (one impact trial, 2000 frames per iteration).
void BM_Apply(benchmark::State& state) {
  static const std::vector<Motion> motions = Motions();
  const Motion& m = motions.back();
  KinematicsEstimatorOptions o;
  o.method = state.range(0) == 0 ? KinematicsMethod::kPinv : KinematicsMethod::kMl;
  StatusOr<KinematicsEstimator> est = KinematicsEstimator::Create(
      sim::TrueCalibration(sim::CampaignOptions()), m.rest, {0, 0, -1}, o);
  CHECK(est.ok());
  for (auto _ : state) benchmark::DoNotOptimize(Run(*est, m.trial.trial));
  state.SetItemsProcessed(state.iterations() * m.trial.trial.frames());
  state.SetLabel(KinematicsMethodName(o.method));
}
BENCHMARK(BM_Apply)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  shct::PrintTable();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
