// Consistency of the σ of `calibrate-static` (multipos/multipos_calibration.h) on the
// simulator's multipos trial (sim/multipos_trial.h): over N seeds, are the reported σ
// the actual spread of the errors? A tool, not a CI test (minutes); it registers no
// Google Benchmark and has its own main(). tests/multipos/multipos_simulated_test.cc runs
// the same on 8 short trials.
//
// For seeds 1..N (N = $SHCT_MULTIPOS_CAMPAIGNS, default 100), the default multipos
// trial (sim::TruthOptions: 16 attitudes, 6 s rest, 4 s holds, 1.5 s moves, 100 Hz; each
// seed its own helmet, attitudes and noise; $SHCT_MULTIPOS_ATTITUDES and
// $SHCT_MULTIPOS_HOLD_S override) is simulated alone (sim::SimulateMultiposSession)
// into a temporary folder and calibrated with default MultiposOptions and the truth as
// the reference (so the frame is the truth's {H} and the truth has no σ). For every
// channel, error e against the truth and reported σ, per parameter class:
//   acc S, gyro S   e = S − S_true, as % of S_true;      σ = std.sensitivity (same unit)
//   acc n, gyro n   e = angle(n, n_true), deg (≥ 0, a 2-D error); σ = std.axis_deg =
//                   sqrt(trace of the axis covariance), so that E[e²] = σ² when
//                   consistent
//   acc O, gyro O   e = O − O_true, mV;                   σ = std.offset
// Columns of the table (as benchmarks/refine_consistency_benchmark.cc):
//   n         number of (seed, channel) samples
//   rms_e     sqrt(mean e²)
//   mean_σ    mean reported σ
//   bias_z    mean e/σ (scalars; "-" for the axis angle)
//   ratio     spread/σ = rms_e / sqrt(mean σ²)                target 0.75 – 1.33
//   mean_z²   mean (e/σ)²                                     target 0.7 – 1.4
//   max|z|    largest |e/σ|
#include <glog/logging.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/session.h"
#include "core/units.h"
#include "models/geometry.h"
#include "multipos/multipos_calibration.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "sim/campaign.h"
#include "sim/options.h"

namespace shct {
namespace {

struct ClassStats {
  const char* name;
  const char* unit;
  bool angle = false;
  size_t n = 0;
  double e2 = 0.0, s = 0.0, s2 = 0.0, z = 0.0, z2 = 0.0, zmax = 0.0;
  void Add(double e, double sigma) {
    ++n;
    e2 += e * e;
    s += sigma;
    s2 += sigma * sigma;
    z += e / sigma;
    z2 += (e / sigma) * (e / sigma);
    zmax = std::max(zmax, std::abs(e / sigma));
  }
};

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}
double EnvDouble(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}

int Run() {
  const int seeds = EnvInt("SHCT_MULTIPOS_CAMPAIGNS", 100);
  const int attitudes =
      EnvInt("SHCT_MULTIPOS_ATTITUDES", sim::TruthOptions().multipos_attitudes);
  const double hold_s =
      EnvDouble("SHCT_MULTIPOS_HOLD_S", sim::TruthOptions().multipos_hold_s);
  // To measure their share: the accelerometer and gyro noise (mV rms) and a factor
  // on the hand's sway (0 = none).
  const double acc_noise_mv = EnvDouble("SHCT_MULTIPOS_ACC_NOISE_MV", -1.0);
  const double gyro_noise_mv = EnvDouble("SHCT_MULTIPOS_GYRO_NOISE_MV", -1.0);
  const double sway_factor = EnvDouble("SHCT_MULTIPOS_SWAY_FACTOR", 1.0);
  CHECK_GT(seeds, 0);
  const std::string root = "/tmp/shct_multipos_consistency_" + std::to_string(::getpid());
  std::filesystem::create_directories(root);

  enum { kAccS, kAccN, kAccO, kGyroS, kGyroN, kGyroO, kCount };
  std::vector<ClassStats> stats = {{"acc S", "%"},          {"acc n", "deg", true},
                                   {"acc O", "mV"},         {"gyro S", "%"},
                                   {"gyro n", "deg", true}, {"gyro O", "mV"}};
  int failed = 0, no_std = 0, holds_mismatch = 0;
  double sim_seconds = 0.0, calib_seconds = 0.0, gyro_angle2 = 0.0;
  const auto t0 = std::chrono::steady_clock::now();

  for (int seed = 1; seed <= seeds; ++seed) {
    sim::CampaignOptions options;
    options.seed = static_cast<uint64_t>(seed);
    options.truth.multipos_attitudes = attitudes;
    options.truth.multipos_hold_s = hold_s;
    if (acc_noise_mv >= 0.0) options.noise.acc_noise_v = 1e-3 * acc_noise_mv;
    if (gyro_noise_mv >= 0.0) options.noise.gyro_noise_v = 1e-3 * gyro_noise_mv;
    options.truth.multipos_sway_mm *= sway_factor;
    options.truth.multipos_sway_deg *= sway_factor;
    const std::string dir = root + "/seed_" + std::to_string(seed);
    auto start = std::chrono::steady_clock::now();
    const Status st = sim::SimulateMultiposSession(options, dir);
    CHECK(st.ok()) << st.message();
    StatusOr<SessionManifest> m = ReadSessionYaml(dir + "/session.yaml");
    CHECK(m.ok()) << m.status().message();
    StatusOr<Calibration> truth_or = ReadCalibrationJson(dir + "/truth.json");
    CHECK(truth_or.ok()) << truth_or.status().message();
    const Calibration& truth = *truth_or;
    sim_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    start = std::chrono::steady_clock::now();
    Warnings warnings;
    StatusOr<MultiposResult> r =
        CalibrateMultipos(*m, MultiposOptions(), &truth, &warnings);
    calib_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    if (!r.ok()) {
      std::fprintf(stderr, "seed %d: calibrate-static failed: %s\n", seed,
                   r.status().message().c_str());
      ++failed;
      continue;
    }
    if (r->holds.size() != static_cast<size_t>(attitudes + 1)) ++holds_mismatch;
    gyro_angle2 += r->gyro_angle_rms_deg * r->gyro_angle_rms_deg;
    const Calibration& c = r->calibration;
    for (const auto& a : c.accelerometers) {
      const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
      CHECK(t != nullptr) << a.channel;
      if (!a.std) {
        ++no_std;
        continue;
      }
      stats[kAccS].Add(100.0 * (a.sensitivity - t->sensitivity) / t->sensitivity,
                       100.0 * a.std->sensitivity / t->sensitivity);
      stats[kAccN].Add(AngleBetweenDeg(a.axis, t->axis), a.std->axis_deg);
      stats[kAccO].Add(1e3 * (a.offset - t->offset), 1e3 * a.std->offset);
    }
    for (const auto& g : c.gyroscopes) {
      const GyroscopeCalibration* t = truth.FindGyroscope(g.channel);
      CHECK(t != nullptr) << g.channel;
      if (!g.std) {
        ++no_std;
        continue;
      }
      stats[kGyroS].Add(100.0 * (g.sensitivity - t->sensitivity) / t->sensitivity,
                        100.0 * g.std->sensitivity / t->sensitivity);
      stats[kGyroN].Add(AngleBetweenDeg(g.axis, t->axis), g.std->axis_deg);
      stats[kGyroO].Add(1e3 * (g.offset - t->offset), 1e3 * g.std->offset);
    }
    std::fprintf(stderr, "seed %d/%d: %zu holds, gyro angle rms %.3f deg\n", seed, seeds,
                 r->holds.size(), r->gyro_angle_rms_deg);
  }
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf(
      "multipos consistency: %d seeds (1..%d), %d attitudes, holds %.1f s, default "
      "MultiposOptions, truth as the reference; noise acc %.3g mV, gyro %.3g mV, sway "
      "%.3g mm, %.3g deg\n",
      seeds, seeds, attitudes, hold_s,
      acc_noise_mv >= 0 ? acc_noise_mv : 1e3 * sim::NoiseOptions().acc_noise_v,
      gyro_noise_mv >= 0 ? gyro_noise_mv : 1e3 * sim::NoiseOptions().gyro_noise_v,
      sway_factor * sim::TruthOptions().multipos_sway_mm,
      sway_factor * sim::TruthOptions().multipos_sway_deg);
  std::printf(
      "failed %d, channels without std %d, seeds with a hold count other than %d: %d; "
      "gyro angle rms %.3f deg; simulate %.1f s, calibrate %.1f s, total %.1f s\n",
      failed, no_std, attitudes + 1, holds_mismatch,
      std::sqrt(gyro_angle2 / std::max(1, seeds - failed)), sim_seconds, calib_seconds,
      total);
  std::printf("%-8s %-4s %5s %12s %12s %8s %7s %8s %7s  %s\n", "class", "unit", "n",
              "rms_e", "mean_σ", "bias_z", "ratio", "mean_z²", "max|z|", "verdict");
  bool all_ok = true;
  for (const ClassStats& s : stats) {
    if (s.n == 0) continue;
    const double nn = static_cast<double>(s.n);
    const double rms_e = std::sqrt(s.e2 / nn), mean_s = s.s / nn,
                 rms_s = std::sqrt(s.s2 / nn);
    const double ratio = rms_e / rms_s, mz2 = s.z2 / nn;
    const bool ok = ratio >= 0.75 && ratio <= 1.33 && mz2 >= 0.7 && mz2 <= 1.4;
    all_ok = all_ok && ok;
    char bias[32];
    if (s.angle)
      std::snprintf(bias, sizeof bias, "%8s", "-");
    else
      std::snprintf(bias, sizeof bias, "%+8.3f", s.z / nn);
    std::printf("%-8s %-4s %5zu %12.4g %12.4g %s %7.3f %8.3f %7.2f  %s\n", s.name, s.unit,
                s.n, rms_e, mean_s, bias, ratio, mz2, s.zmax,
                ok ? "ok" : "OUT OF TARGET");
  }
  std::printf("targets: ratio 0.75 – 1.33, mean_z² 0.7 – 1.4: %s\n",
              all_ok ? "all met" : "NOT all met");
  return 0;
}

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  (void)argc;
  google::InitGoogleLogging(argv[0]);
  return shct::Run();
}
