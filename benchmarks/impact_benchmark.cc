// `shct impact` at batch scale (issue 12): 1,000 impact trials of 100 ms at 20 kHz with
// the default simulated helmet's 23 channels (20 accelerometers + 3 gyros), through
// RunImpactBatch on every core.
//
//   BM_ImpactBatchInMemory   1,000 trials: voltages → HelmetKinematics → CFC filters →
//                            HIC15/36, peaks, dwell, BrIC (no σ); the voltages held in
//                            memory (no parsing), so this is the compute cost.
//   BM_ImpactBatchFromCsv    the same 1,000 trials read from CSV files (20 distinct
//                            files, each read 50 times) through CalibratedTrialSource,
//                            as `shct impact --trial=...` does.
//   BM_ImpactBatchWithSigma  20 trials with a Monte Carlo σ of 200 draws each (an
//                            independent-frame draw with the helmet's predicted
//                            per-frame noise, kinematics/ PredictKinematicsNoise).
// Counters: trials_per_s (wall clock), trials_per_cpu_s (per second of CPU time of the
// whole process, every thread: getrusage user + system; on an idle machine
// trials_per_s ≈ trials_per_cpu_s × cores, on a shared one the wall clock says little),
// maxrss_MB (peak resident memory of the process so far, getrusage ru_maxrss).
//
// The trials are simulated (sim/) once: 20 distinct impacts (a sin² pulse of 30–70 g
// over 6–14 ms and a rotation pulse of 8–16 rad/s over 15–25 ms, about varying axes,
// at 20 kHz, with the campaign's sensor noise), reused cyclically.
#include <benchmark/benchmark.h>
#include <glog/logging.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/units.h"
#include "impact_batch/impact_batch.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics.h"
#include "models/geometry.h"
#include "sim/campaign.h"
#include "sim/trial_simulation.h"

namespace shct {
namespace {

constexpr int kTrials = 1000;
constexpr int kDistinct = 20;
constexpr int kSigmaTrials = 20;

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec +
         1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double MaxRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

double Integral2(double s, double d) {  // ∫∫ sin²(π s/d) on [0, d]
  return s * s / 4 + d * d * (std::cos(2 * kPi * s / d) - 1) / (8 * kPi * kPi);
}
double Integral1(double s, double d) {  // ∫ sin²(π s/d) on [0, d]
  return s / 2 - d * std::sin(2 * kPi * s / d) / (4 * kPi);
}

sim::PoseFunction Impact(int k) {
  const double peak_g = 30 + 40 * (k % 5) / 4.0;   // 30–70 g
  const double d = 0.006 + 0.008 * (k % 3) / 2.0;  // 6–14 ms
  const double omega = 8 + 8 * (k % 4) / 3.0;      // 8–16 rad/s
  const double d2 = 0.015 + 0.010 * (k % 2);       // 15–25 ms
  const Eigen::Vector3d u =
      Eigen::Vector3d(1, 0.3 * (k % 3), -0.2 * (k % 4)).normalized();
  const Eigen::Vector3d n = Eigen::Vector3d(0.2 * (k % 5), 1, 0.5).normalized();
  return [=](double t) {
    const double a = peak_g * kDefaultGravityMmS2, t0 = 0.030, t1 = 0.032;
    const double s = t - t0, s2 = t - t1;
    RigidTransform pose;
    if (s > 0)
      pose.t = u * (s < d ? a * Integral2(s, d) : a * d * d / 4 + a * d / 2 * (s - d));
    if (s2 > 0)
      pose.R = RotationAboutAxis(n, omega * (s2 < d2 ? Integral1(s2, d2) : d2 / 2));
    return pose;
  };
}

struct Fixture {
  std::string dir;
  Calibration calibration;
  std::string rest_path;
  std::vector<Trial> trials;             // kDistinct, in memory
  std::vector<std::string> trial_paths;  // kDistinct CSV files
  std::unique_ptr<HelmetKinematics> kinematics;
  KinematicsNoise noise;
};

const Fixture& GetFixture() {
  static const Fixture* f = [] {
    auto* fx = new Fixture;
    fx->dir = "/tmp/shct_impact_benchmark_" + std::to_string(::getpid());
    CHECK_EQ(std::system(("mkdir -p " + fx->dir).c_str()), 0);
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(sim::CampaignOptions());
    CHECK(campaign.ok()) << campaign.status().message();
    fx->calibration = campaign->TrueCalibration();
    sim::SensorSetup setup;
    setup.helmet = &campaign->helmet();
    setup.offsets = campaign->session_offsets()[0];
    setup.diff_step_s = 1e-5;  // well below the 50 µs frames
    const sim::NoiseOptions noise = campaign->options().noise;
    const sim::SimulatedTrial rest =
        sim::SimulateTrial(sim::StillPlan(RigidTransform(), 1000, 1.0), setup, noise, 3);
    fx->rest_path = fx->dir + "/rest.csv";
    CHECK(WriteTrialCsv(fx->rest_path, rest.trial).ok());
    for (int k = 0; k < kDistinct; ++k) {
      sim::TrialPlan plan = sim::StillPlan(RigidTransform(), 20000, 0.1);
      plan.world_from_helmet = Impact(k);
      fx->trials.push_back(sim::SimulateTrial(plan, setup, noise, 100 + k).trial);
      fx->trial_paths.push_back(fx->dir + "/impact_" + std::to_string(k) + ".csv");
      CHECK(WriteTrialCsv(fx->trial_paths.back(), fx->trials.back()).ok());
    }
    CHECK_EQ(fx->trials[0].names.size(), 24u) << "t + 23 channels";
    StatusOr<HelmetKinematics> kin =
        HelmetKinematics::Create(fx->calibration, rest.trial);
    CHECK(kin.ok()) << kin.status().message();
    fx->kinematics = std::make_unique<HelmetKinematics>(std::move(*kin));
    const Eigen::VectorXd acc_sigma = Eigen::VectorXd::Constant(
        fx->kinematics->accelerometer_channels().size(), noise.acc_noise_v);
    const Eigen::VectorXd gyro_sigma = Eigen::VectorXd::Constant(
        fx->kinematics->gyroscope_channels().size(), noise.gyro_noise_v);
    fx->noise = PredictKinematicsNoise(*fx->kinematics, acc_sigma, gyro_sigma);
    return fx;
  }();
  return *f;
}

// Trials named "<k>" → the voltages of distinct trial k % kDistinct, in memory.
ImpactKinematicsSource InMemorySource(bool with_sigma) {
  return [with_sigma](const std::string& name, Warnings*) -> StatusOr<ImpactKinematics> {
    const Fixture& fx = GetFixture();
    const Trial& t = fx.trials[std::stoi(name) % kDistinct];
    const HelmetKinematics& k = *fx.kinematics;
    std::vector<const double*> acc, gyro;
    for (const std::string& c : k.accelerometer_channels())
      acc.push_back(t.Column(c).data());
    for (const std::string& c : k.gyroscope_channels())
      gyro.push_back(t.Column(c).data());
    std::vector<double> va(acc.size()), vg(gyro.size());
    const std::vector<double>& time = t.Column("t");
    ImpactKinematics out;
    out.series.reserve(t.frames());
    for (size_t f = 0; f < t.frames(); ++f) {
      for (size_t i = 0; i < acc.size(); ++i) va[i] = acc[i][f];
      for (size_t j = 0; j < gyro.size(); ++j) vg[j] = gyro[j][f];
      out.series.push_back(k.Apply(time[f], va.data(), vg.data()));
    }
    if (with_sigma) {
      KinematicsSample s;
      s.wdot = fx.noise.wdot_rad_s2;
      s.a = fx.noise.a_mm_s2;
      s.w = fx.noise.w_rad_s;
      out.draw =
          MakeIndependentFrameDraw(out.series, KinematicsSeries(out.series.size(), s));
      out.sigma_source = "predicted per-frame sensor noise, independent between frames";
    }
    return out;
  };
}

void Run(benchmark::State& state,
         int trials,
         const std::vector<std::string>& names,
         const ImpactKinematicsSource& source) {
  const double cpu0 = CpuSeconds();
  for (auto _ : state) {
    StatusOr<std::vector<ImpactTrialResult>> r =
        RunImpactBatch(names, source, ImpactBatchOptions());
    CHECK(r.ok()) << r.status().message();
    benchmark::DoNotOptimize(r->back().metrics.hic15.value);
  }
  state.counters["trials_per_s"] = benchmark::Counter(
      trials * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["trials_per_cpu_s"] =
      trials * static_cast<double>(state.iterations()) / (CpuSeconds() - cpu0);
  state.counters["maxrss_MB"] = MaxRssMb();
}

void BM_ImpactBatchInMemory(benchmark::State& state) {
  GetFixture();
  std::vector<std::string> names;
  for (int k = 0; k < kTrials; ++k) names.push_back(std::to_string(k));
  Run(state, kTrials, names, InMemorySource(false));
}
BENCHMARK(BM_ImpactBatchInMemory)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

void BM_ImpactBatchFromCsv(benchmark::State& state) {
  const Fixture& fx = GetFixture();
  std::vector<std::string> names;
  for (int k = 0; k < kTrials; ++k) names.push_back(fx.trial_paths[k % kDistinct]);
  StatusOr<ImpactKinematicsSource> source =
      CalibratedTrialSource(fx.calibration, fx.rest_path, Eigen::Vector3d(0, 0, -1),
                            kDefaultMaxTimeJitter, RestCheckOptions(), nullptr);
  CHECK(source.ok()) << source.status().message();
  Run(state, kTrials, names, *source);
}
BENCHMARK(BM_ImpactBatchFromCsv)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

void BM_ImpactBatchWithSigma(benchmark::State& state) {
  GetFixture();
  std::vector<std::string> names;
  for (int k = 0; k < kSigmaTrials; ++k) names.push_back(std::to_string(k));
  Run(state, kSigmaTrials, names, InMemorySource(true));
}
BENCHMARK(BM_ImpactBatchWithSigma)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  const std::string dir = "/tmp/shct_impact_benchmark_" + std::to_string(::getpid());
  std::system(("rm -rf " + dir).c_str());
  return 0;
}
