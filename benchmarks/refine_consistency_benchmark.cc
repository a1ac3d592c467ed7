// Consistency of the covariance of `shct refine` (refine/refine.h): over N simulated
// campaigns, are the reported σ the actual spread of the errors? A tool, not a CI test
// (it takes minutes); it registers no Google Benchmark and has its own main().
//
// For seeds 1..N (N = $SHCT_CONSISTENCY_CAMPAIGNS, default 30), the default one-session
// campaign (sim::CampaignOptions) with duration_scale $SHCT_CONSISTENCY_SCALE (default
// 0.25, to keep it practical; the floors of sim/campaign.h keep every trial usable) is
// simulated into a temporary folder, refined with default RefineOptions (Huber 3σ,
// num_threads 2; $SHCT_CONSISTENCY_BIN_FRAMES sets bin_frames, default 0 = automatic,
// $SHCT_CONSISTENCY_MATCH_GYRO=0 turns match_gyro_transfer off;
// $SHCT_CONSISTENCY_ENCODER_RES_DEG overrides the simulated encoder quantisation, deg,
// and $SHCT_CONSISTENCY_ADC_BITS the ADC resolution (0 = none), to measure their
// share; $SHCT_CONSISTENCY_EXACT_RIGS=1 simulates exact rig descriptions, g₀ and
// clock: no rig error drawn, none stated, issue 18) and compared with
// sim::TrueCalibration. (The linear calibrate-gyro of the same campaigns is measured by
// consistency_benchmark.cc, SHCT_CONSISTENCY_COMMANDS=gyro.) For every channel, error e
// against the truth and reported σ, per parameter class:
//   acc S, gyro S   e = S − S_true, as % of S_true;      σ = std.sensitivity (same unit)
//   acc n, gyro n   e = angle(n, n_true), deg (≥ 0, a 2-D error); σ = std.axis_deg =
//                   sqrt(trace of the 2×2 tangent covariance) (SPEC §5.4), so that
//                   E[e²] = σ² when consistent
//   acc r_x/y/z     e = r − r_true per coordinate, mm;    σ = std.position_mm
//   acc O, gyro O   e = O − O_true, mV;                   σ = std.offset
// The table and its columns are benchmarks/consistency_table.h's (shared with
// consistency_benchmark.cc, which measures refine among every other command, with the
// same comparison): n, seeds, rms_e, rms_s, ratio = rms_e / rms_s (target 0.8 – 1.25),
// mean_z2 (target 0.7 – 1.4), its +- from the seeds, bias_z, max|z|, verdict. The
// per-gyro z of S and O go to stderr, one line per seed and gyro.
#include <glog/logging.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "benchmarks/consistency_table.h"
#include "core/calibration.h"
#include "core/session.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "sim/campaign.h"
#include "sim/options.h"

namespace shct {
namespace {

using bench::EnvDouble;
using bench::EnvInt;

int Run() {
  const int campaigns = EnvInt("SHCT_CONSISTENCY_CAMPAIGNS", 30);
  const double scale = EnvDouble("SHCT_CONSISTENCY_SCALE", 0.25);
  const int bin_frames = EnvInt("SHCT_CONSISTENCY_BIN_FRAMES", 0);
  const bool match_gyro = EnvInt("SHCT_CONSISTENCY_MATCH_GYRO", 1) != 0;
  const double encoder_res = EnvDouble("SHCT_CONSISTENCY_ENCODER_RES_DEG", -1.0);
  const int adc_bits = EnvInt("SHCT_CONSISTENCY_ADC_BITS", -1);
  CHECK_GT(campaigns, 0);
  const std::string root = "/tmp/shct_refine_consistency_" + std::to_string(::getpid());
  std::filesystem::create_directories(root);

  const bool exact_rigs = EnvInt("SHCT_CONSISTENCY_EXACT_RIGS", 0) != 0;
  bench::ConsistencyTable table;
  int failed = 0, no_std = 0, unobservable = 0;
  double refine_seconds = 0.0, solve_seconds = 0.0, sim_seconds = 0.0;
  const auto t0 = std::chrono::steady_clock::now();

  for (int seed = 1; seed <= campaigns; ++seed) {
    sim::CampaignOptions options;
    options.seed = static_cast<uint64_t>(seed);
    options.duration_scale = scale;
    if (encoder_res >= 0.0) options.noise.encoder_resolution_deg = encoder_res;
    if (adc_bits >= 0) options.noise.adc_bits = adc_bits;
    if (exact_rigs) {
      sim::NoiseOptions& n = options.noise;
      n.rig_axis_std_deg = n.rig_point_std_mm = n.rig_zero_std_deg = 0.0;
      n.rig_mount_rotation_std_deg = n.rig_mount_origin_std_mm = 0.0;
      n.gravity_std_mm_s2 = n.sample_rate_std_ppm = 0.0;
    }
    const std::string dir = root + "/seed_" + std::to_string(seed);
    sim::CampaignSummary summary;
    auto start = std::chrono::steady_clock::now();
    const Status st = sim::SimulateCampaign(options, dir, &summary);
    CHECK(st.ok()) << st.message();
    StatusOr<SessionManifest> m = ReadSessionYaml(dir + "/session.yaml");
    CHECK(m.ok()) << m.status().message();
    sim_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const Calibration truth = sim::TrueCalibration(options);

    start = std::chrono::steady_clock::now();
    Warnings warnings;
    RefineOptions ro;
    ro.bin_frames = bin_frames;
    ro.match_gyro_transfer = match_gyro;
    StatusOr<RefineResult> r = Refine({*m}, std::nullopt, ro, &warnings);
    refine_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    if (!r.ok()) {
      std::fprintf(stderr, "seed %d: Refine failed: %s\n", seed,
                   r.status().message().c_str());
      ++failed;
      continue;
    }
    solve_seconds += r->solve_seconds;
    unobservable += static_cast<int>(r->unobservable.size());
    const Calibration& c = r->calibration;
    no_std += bench::AddAccelerometerSamples(&table, "acc", seed, c, truth);
    no_std += bench::AddGyroscopeSamples(&table, "gyro", seed, c, truth);
    for (const auto& g : c.gyroscopes) {
      const GyroscopeCalibration* t = truth.FindGyroscope(g.channel);
      CHECK(t != nullptr) << g.channel;
      if (!g.std) continue;
      std::fprintf(stderr, "seed %d %s: z(S) %+.2f z(O) %+.2f\n", seed, g.channel.c_str(),
                   (g.sensitivity - t->sensitivity) / g.std->sensitivity,
                   (g.offset - t->offset) / g.std->offset);
    }
    std::fprintf(
        stderr, "seed %d/%d: %zu residuals, %d iterations, refine %.2f s\n", seed,
        campaigns, r->residual_count, r->iterations,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::printf(
      "refine consistency: %d campaigns (seeds 1..%d), duration_scale %g, "
      "default RefineOptions but bin_frames %d, match_gyro_transfer %d; exact rigs %d\n",
      campaigns, campaigns, scale, bin_frames, match_gyro ? 1 : 0, exact_rigs ? 1 : 0);
  std::printf(
      "failed %d, channels without std %d, unobservable reports %d; "
      "simulate %.1f s, refine %.1f s (solve %.1f s), total %.1f s\n",
      failed, no_std, unobservable, sim_seconds, refine_seconds, solve_seconds, total);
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
