// Seed script VI on long trials: is the kinematics as cheap as reading the trial, and is
// its memory independent of the trial's length?
//
//   BM_ParseOnly/<frames>           TrialCsvStream over the whole file, chunks discarded
//   BM_KinematicsEndToEnd/<frames>  ComputeKinematicsFile (rest + stream + M⁺ per frame +
//                                   kinematics CSV written atomically), default options
//                                   (pinv, the seed's estimator)
//   BM_KinematicsEndToEndMl/<frames> the same with --method=ml (kinematics_ml.h)
// for two trial lengths (500k and 2M frames of t + 20 acc + 3 gyro at 1 kHz). Counters:
//   ratio      E2E wall time / ParseOnly wall time for the same file (issue 19's target
//              for pinv: ≤ 1.3; E2E runs on every core, ParseOnly on one)
//   cpu_s      CPU seconds of the process per iteration, all threads (the work done,
//              which the machine's load inflates less than the wall time)
//   maxrss_MB  peak resident memory of the process so far (ru_maxrss): it must not grow
//              from the short trial to the long one.
// The trials are synthetic voltages of the simulator's true calibration for a known
// rigid motion (+ white noise, 16-bit-like 6-decimal volts), written once per length by
// a fast std::to_chars writer into a temporary folder removed at exit.
#include <benchmark/benchmark.h>
#include <glog/logging.h>
#include <sys/resource.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>

#include "io/trial_csv.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics.h"
#include "models/geometry.h"
#include "sim/campaign.h"

namespace shct {
namespace {

const std::string& Dir() {
  static const std::string dir = [] {
    const std::string d = "/tmp/shct_kinematics_benchmark_" + std::to_string(::getpid());
    CHECK_EQ(std::system(("mkdir -p " + d).c_str()), 0);
    return d;
  }();
  return dir;
}

const Calibration& TrueCalibration() {
  static const Calibration c = sim::TrueCalibration(sim::CampaignOptions());
  return c;
}

// Writes `frames` rows of t, acc_*, gyro_* (moving when `moving`, else still upright).
void WriteSyntheticTrial(const std::string& path,
                         size_t frames,
                         bool moving,
                         uint64_t seed) {
  const Calibration& c = TrueCalibration();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise_acc(0.0, 0.4e-3), noise_gyro(0.0, 0.3e-3);
  FILE* f = std::fopen(path.c_str(), "wb");
  CHECK(f != nullptr) << path;
  std::string header = "t";
  for (const auto& a : c.accelerometers) header += "," + a.channel;
  for (const auto& g : c.gyroscopes) header += "," + g.channel;
  header += "\n";
  std::fputs(header.c_str(), f);
  std::string buf;
  buf.reserve(1 << 21);
  char num[64];
  const auto put = [&](double v, int precision) {
    const std::to_chars_result r =
        std::to_chars(num, num + sizeof(num), v, std::chars_format::fixed, precision);
    buf.append(num, r.ptr);
  };
  for (size_t k = 0; k < frames; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    Eigen::Vector3d w = Eigen::Vector3d::Zero(), wd = Eigen::Vector3d::Zero(),
                    a(0, 0, 9810.0);
    if (moving) {
      const double s = std::sin(2 * M_PI * 0.9 * t), co = std::cos(2 * M_PI * 1.7 * t);
      w = Eigen::Vector3d(2.0 * s, 1.5 * co, 0.3 * s * co);
      wd = Eigen::Vector3d(11.3 * co, -16.0 * s, 4.0 * s);
      a += Eigen::Vector3d(3000.0 * s, -2000.0 * co, 1500.0 * s * co);
    }
    const Eigen::Matrix3d W = Skew(wd) + Skew(w) * Skew(w);
    put(t, 3);
    for (const auto& x : c.accelerometers) {
      buf += ',';
      put(x.sensitivity * x.axis.dot(a + W * x.position_mm) + x.offset + noise_acc(rng),
          6);
    }
    for (const auto& x : c.gyroscopes) {
      buf += ',';
      put(x.sensitivity * x.axis.dot(w) + x.offset + noise_gyro(rng), 6);
    }
    buf += '\n';
    if (buf.size() > (1 << 20)) {
      std::fwrite(buf.data(), 1, buf.size(), f);
      buf.clear();
    }
  }
  std::fwrite(buf.data(), 1, buf.size(), f);
  CHECK_EQ(std::fclose(f), 0);
}

const std::string& RestFile() {
  static const std::string path = [] {
    const std::string p = Dir() + "/rest.csv";
    WriteSyntheticTrial(p, 5000, false, 7);
    return p;
  }();
  return path;
}

const std::string& TrialFile(size_t frames) {
  static std::map<size_t, std::string> files;
  auto it = files.find(frames);
  if (it == files.end()) {
    const std::string p = Dir() + "/trial_" + std::to_string(frames) + ".csv";
    WriteSyntheticTrial(p, frames, true, frames);
    it = files.emplace(frames, p).first;
  }
  return it->second;
}

// CPU seconds of the whole process so far (every thread, user + system).
double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double MaxRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

std::map<size_t, double>& ParseSeconds() {
  static std::map<size_t, double> s;
  return s;
}

void BM_ParseOnly(benchmark::State& state) {
  const size_t frames = static_cast<size_t>(state.range(0));
  const std::string& path = TrialFile(frames);
  double seconds = 0.0;
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    auto stream = TrialCsvStream::Open(path, TrialReadOptions());
    CHECK(stream.ok()) << stream.status().message();
    Trial chunk;
    size_t total = 0;
    for (;;) {
      StatusOr<size_t> n = (*stream)->Next(kKinematicsChunkFrames, &chunk);
      CHECK(n.ok()) << n.status().message();
      if (*n == 0) break;
      total += *n;
    }
    CHECK_EQ(total, frames);
    benchmark::DoNotOptimize(chunk.columns.data());
    seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  ParseSeconds()[frames] = seconds / static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * frames));
  state.counters["cpu_s"] =
      (ProcessCpuSeconds() - cpu0) / static_cast<double>(state.iterations());
  state.counters["maxrss_MB"] = MaxRssMb();
}

void EndToEnd(benchmark::State& state, KinematicsMethod method) {
  const size_t frames = static_cast<size_t>(state.range(0));
  KinematicsFileOptions options;
  options.method = method;
  const std::string& path = TrialFile(frames);
  const std::string& rest = RestFile();
  const std::string out = Dir() + "/K_" + std::to_string(frames) + ".csv";
  double seconds = 0.0;
  const double cpu0 = ProcessCpuSeconds();
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    Warnings warnings;
    ConsistencyVerdict verdict;
    const Status st = ComputeKinematicsFile(
        TrueCalibration(), rest, Eigen::Vector3d(0, 0, -1), path, out, &warnings,
        /*progress=*/nullptr, kDefaultMaxTimeJitter, RestCheckOptions(), options,
        /*rest_attitude=*/nullptr, &verdict);
    CHECK(st.ok()) << st.message();
    // The consistency verdict (issue 19): an inconsistent trial is read twice.
    static bool said = false;
    if (!said) std::fprintf(stderr, "%s\n", verdict.Summary().c_str());
    said = true;
    seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  seconds /= static_cast<double>(state.iterations());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * frames));
  const auto parse = ParseSeconds().find(frames);
  if (parse != ParseSeconds().end()) state.counters["ratio"] = seconds / parse->second;
  state.counters["cpu_s"] =
      (ProcessCpuSeconds() - cpu0) / static_cast<double>(state.iterations());
  state.counters["maxrss_MB"] = MaxRssMb();
}

void BM_KinematicsEndToEnd(benchmark::State& state) {
  EndToEnd(state, KinematicsMethod::kPinv);
}
void BM_KinematicsEndToEndMl(benchmark::State& state) {
  EndToEnd(state, KinematicsMethod::kMl);
}

// Short trial first, then the long one: maxrss after the long runs shows any growth.
BENCHMARK(BM_ParseOnly)
    ->Arg(500000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();
BENCHMARK(BM_KinematicsEndToEnd)
    ->Arg(500000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();
BENCHMARK(BM_KinematicsEndToEndMl)
    ->Arg(500000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();
BENCHMARK(BM_ParseOnly)
    ->Arg(2000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();
BENCHMARK(BM_KinematicsEndToEnd)
    ->Arg(2000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();
BENCHMARK(BM_KinematicsEndToEndMl)
    ->Arg(2000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::system(("rm -rf " + shct::Dir()).c_str());
  return 0;
}
