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
// clock (issue 18: no rig error drawn, none stated), $SHCT_CONSISTENCY_RIG_BUDGET=0
// leaves the rig components out of calibrate-gyro's σ; with both the linear gyro is
// the code before issue 18's rig budget) and compared with
// sim::TrueCalibration. The same campaign is also calibrated by the linear
// `calibrate-gyro` (rig/gyro_calibration.h): classes "lin gS" and "lin gn". For every
// channel, error e against the truth and reported σ, per parameter class:
//   acc S, gyro S   e = S − S_true, as % of S_true;      σ = std.sensitivity (same unit)
//   acc n, gyro n   e = angle(n, n_true), deg (≥ 0, a 2-D error); σ = std.axis_deg =
//                   sqrt(trace of the 2×2 tangent covariance) (SPEC §5.4), so that
//                   E[e²] = σ² when consistent
//   acc r_x/y/z     e = r − r_true per coordinate, mm;    σ = std.position_mm
//   acc O, gyro O   e = O − O_true, mV;                   σ = std.offset
// Columns of the table:
//   n         number of (campaign, channel) samples
//   rms_e     sqrt(mean e²)
//   mean_σ    mean reported σ
//   bias_z    mean e/σ (scalars; "-" for the axis angle)
//   ratio     spread/σ = rms_e / sqrt(mean σ²) (pooled over channels of different σ, so
//             the comparison is with the rms σ)               target 0.75 – 1.33
//   mean_z²   mean (e/σ)²                                     target 0.7 – 1.4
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

#include "core/calibration.h"
#include "core/session.h"
#include "estimators/channel_fit.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "rig/gyro_calibration.h"
#include "sim/campaign.h"
#include "sim/options.h"

namespace shct {
namespace {

struct ClassStats {
  const char* name;
  const char* unit;
  bool angle = false;
  size_t n = 0;
  double e2 = 0.0, s = 0.0, s2 = 0.0, z = 0.0, z2 = 0.0;
  void Add(double e, double sigma) {
    ++n;
    e2 += e * e;
    s += sigma;
    s2 += sigma * sigma;
    z += e / sigma;
    z2 += (e / sigma) * (e / sigma);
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
  const int campaigns = EnvInt("SHCT_CONSISTENCY_CAMPAIGNS", 30);
  const double scale = EnvDouble("SHCT_CONSISTENCY_SCALE", 0.25);
  const int bin_frames = EnvInt("SHCT_CONSISTENCY_BIN_FRAMES", 0);
  const bool match_gyro = EnvInt("SHCT_CONSISTENCY_MATCH_GYRO", 1) != 0;
  const double encoder_res = EnvDouble("SHCT_CONSISTENCY_ENCODER_RES_DEG", -1.0);
  const int adc_bits = EnvInt("SHCT_CONSISTENCY_ADC_BITS", -1);
  const bool exact_rigs = EnvInt("SHCT_CONSISTENCY_EXACT_RIGS", 0) != 0;
  const bool rig_budget = EnvInt("SHCT_CONSISTENCY_RIG_BUDGET", 1) != 0;
  CHECK_GT(campaigns, 0);
  const std::string root = "/tmp/shct_refine_consistency_" + std::to_string(::getpid());
  std::filesystem::create_directories(root);

  enum {
    kAccS,
    kAccN,
    kAccRx,
    kAccRy,
    kAccRz,
    kAccO,
    kGyroS,
    kGyroN,
    kGyroO,
    kLinGyroS,
    kLinGyroN,
    kCount
  };
  std::vector<ClassStats> stats = {
      {"acc S", "%"},    {"acc n", "deg", true},  {"acc r_x", "mm"},
      {"acc r_y", "mm"}, {"acc r_z", "mm"},       {"acc O", "mV"},
      {"gyro S", "%"},   {"gyro n", "deg", true}, {"gyro O", "mV"},
      {"lin gS", "%"},   {"lin gn", "deg", true}};
  double gyro_seconds = 0.0;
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

    // The linear calibrate-gyro on the same campaign.
    start = std::chrono::steady_clock::now();
    {
      GyroOptions go;
      go.budget.enabled = rig_budget;
      StatusOr<GyroResult> lin = CalibrateGyro(*m, go, nullptr);
      CHECK(lin.ok()) << lin.status().message();
      for (const auto& g : lin->calibration.gyroscopes) {
        const GyroscopeCalibration* t = truth.FindGyroscope(g.channel);
        CHECK(t != nullptr && g.std) << g.channel;
        stats[kLinGyroS].Add(100.0 * (g.sensitivity - t->sensitivity) / t->sensitivity,
                             100.0 * g.std->sensitivity / t->sensitivity);
        stats[kLinGyroN].Add(AngleBetweenDeg(g.axis, t->axis), g.std->axis_deg);
      }
    }
    gyro_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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
    for (const auto& a : c.accelerometers) {
      const AccelerometerCalibration* t = truth.FindAccelerometer(a.channel);
      CHECK(t != nullptr) << a.channel;
      if (!a.std || !a.std->position_mm) {
        ++no_std;
        continue;
      }
      const AccelerometerStd& s = *a.std;
      stats[kAccS].Add(100.0 * (a.sensitivity - t->sensitivity) / t->sensitivity,
                       100.0 * s.sensitivity / t->sensitivity);
      stats[kAccN].Add(AngleBetweenDeg(a.axis, t->axis), s.axis_deg);
      for (int k = 0; k < 3; ++k)
        stats[kAccRx + k].Add(a.position_mm[k] - t->position_mm[k], (*s.position_mm)[k]);
      stats[kAccO].Add(1e3 * (a.offset - t->offset), 1e3 * s.offset);
    }
    for (const auto& g : c.gyroscopes) {
      const GyroscopeCalibration* t = truth.FindGyroscope(g.channel);
      CHECK(t != nullptr) << g.channel;
      if (!g.std) {
        ++no_std;
        continue;
      }
      const GyroscopeStd& s = *g.std;
      stats[kGyroS].Add(100.0 * (g.sensitivity - t->sensitivity) / t->sensitivity,
                        100.0 * s.sensitivity / t->sensitivity);
      stats[kGyroN].Add(AngleBetweenDeg(g.axis, t->axis), s.axis_deg);
      stats[kGyroO].Add(1e3 * (g.offset - t->offset), 1e3 * s.offset);
      std::fprintf(stderr, "seed %d %s: z(S) %+.2f z(O) %+.2f\n", seed, g.channel.c_str(),
                   (g.sensitivity - t->sensitivity) / s.sensitivity,
                   (g.offset - t->offset) / s.offset);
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
      "default RefineOptions but bin_frames %d, match_gyro_transfer %d; exact rigs %d, "
      "calibrate-gyro rig budget %d (%.1f s)\n",
      campaigns, campaigns, scale, bin_frames, match_gyro ? 1 : 0, exact_rigs ? 1 : 0,
      rig_budget ? 1 : 0, gyro_seconds);
  std::printf(
      "failed %d, channels without std %d, unobservable reports %d; "
      "simulate %.1f s, refine %.1f s (solve %.1f s), total %.1f s\n",
      failed, no_std, unobservable, sim_seconds, refine_seconds, solve_seconds, total);
  std::printf("%-8s %-4s %5s %12s %12s %8s %7s %8s  %s\n", "class", "unit", "n", "rms_e",
              "mean_σ", "bias_z", "ratio", "mean_z²", "verdict");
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
    std::printf("%-8s %-4s %5zu %12.4g %12.4g %s %7.3f %8.3f  %s\n", s.name, s.unit, s.n,
                rms_e, mean_s, bias, ratio, mz2, ok ? "ok" : "OUT OF TARGET");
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
