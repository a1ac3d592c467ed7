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
// The table and its columns are benchmarks/consistency_table.h's (shared with
// consistency_benchmark.cc, which measures calibrate-static among every other command,
// on a trial simulated with that campaign's duration_scale): n, seeds, rms_e, rms_s,
// ratio = rms_e / rms_s (target 0.8 – 1.25), mean_z2 (target 0.7 – 1.4), its +- from
// the seeds, bias_z, max|z|, verdict.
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

#include "benchmarks/consistency_table.h"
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

using bench::EnvDouble;
using bench::EnvInt;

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

  bench::ConsistencyTable table;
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
    no_std += bench::AddAccelerometerSamples(&table, "acc", seed, r->calibration, truth,
                                             bench::kNoPosition);
    no_std += bench::AddGyroscopeSamples(&table, "gyro", seed, r->calibration, truth);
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
  table.Print(stdout);
  return 0;
}

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  (void)argc;
  google::InitGoogleLogging(argv[0]);
  return shct::Run();
}
