// `shct refine` (refine/refine.h) on the default simulated campaign: how long does the
// joint Ceres refinement take, and how does it grow with the length of the trials?
//
//   BM_Refine/<scale>   Refine(session, no init, default RefineOptions: Huber 3σ,
//                       num_threads = 2, covariance on) on the default one-session
//                       campaign (sim::CampaignOptions, seed 1) simulated with
//                       duration_scale = scale (1, 2, 4), i.e. ~scale × the frames.
// The simulation and the manifest read are done once per scale, outside the timed loop,
// into a temporary folder removed at exit; the timed region is the whole Refine call
// (data collection from the CSVs + kinematics + solve + covariance). Counters:
//   residuals      RefineResult::residual_count
//   iterations     solver iterations
//   solve_seconds  RefineResult::solve_seconds (the Ceres solve alone)
//   collect_s, init_s, build_s, covariance_s
//                  RefineResult::timing: data collection (incl. binning), linear
//                  initialisation, problem build, ceres::Covariance
// $SHCT_REFINE_BIN_FRAMES sets RefineOptions::bin_frames (default 0 = automatic; 1 =
// unbinned, the pre-binning behaviour).
//   maxrss_MB      peak resident memory of the process so far (ru_maxrss)
//   ratio          time / time at scale 1 (run in order 1, 2, 4)
// Target: ≤ 10 s for the default campaign (scale 1), and growth close to linear in the
// scale (ratio ≈ 2 at scale 2, ≈ 4 at scale 4).
//
//   BM_RefineSessions/<N>
//                       Refine of the N sessions (1, 3, 10) of the default campaign
//                       simulated with sim::CampaignOptions::sessions = N (seed 1), then
//                       the outputs: FormatRefineReport and the calibration JSON
//                       serialised ("report_s"). The simulation runs in a forked child
//                       process, so that maxrss_MB is the peak of Refine (and the
//                       manifest read) alone; run ONE case per process for an honest
//                       peak: --benchmark_filter='BM_RefineSessions/3$'. Counters as
//                       above plus solve_s, report_s, total_s (wall time of Refine and
//                       the report) and residuals_per_s. Targets (issue 13, 2 cores):
//                       N = 1 ≤ 1.5 s and ≤ 150 MB, N = 10 ≤ 15 s and ≤ 1 GB.
//                       benchmarks/README.md holds the measured figures.
#include <benchmark/benchmark.h>
#include <glog/logging.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/session.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "sim/campaign.h"
#include "sim/options.h"

namespace shct {
namespace {

const std::string& Dir() {
  static const std::string dir = [] {
    const std::string d = "/tmp/shct_refine_benchmark_" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

// The simulated session for `scale` (duration_scale = scale / 1), simulated once.
const SessionManifest& Session(int scale) {
  static std::map<int, SessionManifest> sessions;
  auto it = sessions.find(scale);
  if (it == sessions.end()) {
    sim::CampaignOptions options;
    options.seed = 1;
    options.duration_scale = static_cast<double>(scale);
    const std::string dir = Dir() + "/scale_" + std::to_string(scale);
    sim::CampaignSummary summary;
    const Status st = sim::SimulateCampaign(options, dir, &summary);
    CHECK(st.ok()) << st.message();
    StatusOr<SessionManifest> m = ReadSessionYaml(dir + "/session.yaml");
    CHECK(m.ok()) << m.status().message();
    it = sessions.emplace(scale, *m).first;
  }
  return it->second;
}

double MaxRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

std::map<int, double>& Seconds() {
  static std::map<int, double> s;
  return s;
}

void BM_Refine(benchmark::State& state) {
  const int scale = static_cast<int>(state.range(0));
  const std::vector<SessionManifest> sessions = {Session(scale)};
  RefineOptions options;  // Huber, num_threads = 2
  if (const char* b = std::getenv("SHCT_REFINE_BIN_FRAMES"); b && *b)
    options.bin_frames = std::atoi(b);
  double seconds = 0.0;
  RefineResult last;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    Warnings warnings;
    StatusOr<RefineResult> r = Refine(sessions, std::nullopt, options, &warnings);
    seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    CHECK(r.ok()) << r.status().message();
    last = std::move(*r);
  }
  seconds /= static_cast<double>(state.iterations());
  Seconds()[scale] = seconds;
  state.counters["residuals"] = static_cast<double>(last.residual_count);
  state.counters["solver_iterations"] = last.iterations;
  state.counters["solve_seconds"] = last.solve_seconds;
  state.counters["collect_s"] = last.timing.collect;
  state.counters["init_s"] = last.timing.init;
  state.counters["build_s"] = last.timing.build;
  state.counters["covariance_s"] = last.timing.covariance;
  state.counters["maxrss_MB"] = MaxRssMb();
  const auto base = Seconds().find(1);
  if (base != Seconds().end()) state.counters["ratio"] = seconds / base->second;
}

BENCHMARK(BM_Refine)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

// The manifests of the N-session default campaign (seed 1), simulated once in a forked
// child (its memory is not this process's ru_maxrss).
const std::vector<SessionManifest>& Sessions(int n) {
  static std::map<int, std::vector<SessionManifest>> all;
  auto it = all.find(n);
  if (it != all.end()) return it->second;
  const std::string dir = Dir() + "/sessions_" + std::to_string(n);
  const pid_t pid = ::fork();
  CHECK_GE(pid, 0) << "fork";
  if (pid == 0) {
    sim::CampaignOptions options;
    options.seed = 1;
    options.sessions = n;
    sim::CampaignSummary summary;
    const Status st = sim::SimulateCampaign(options, dir, &summary);
    if (!st.ok()) std::fprintf(stderr, "%s\n", st.message().c_str());
    std::_Exit(st.ok() ? 0 : 1);
  }
  int wstatus = 0;
  CHECK_EQ(::waitpid(pid, &wstatus, 0), pid);
  CHECK(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) << "simulation failed";
  std::vector<SessionManifest> sessions;
  for (int k = 1; k <= n; ++k) {
    const std::string yaml =
        k == 1 ? dir + "/session.yaml"
               : dir + "/session_" + std::to_string(k) + "/session.yaml";
    StatusOr<SessionManifest> m = ReadSessionYaml(yaml);
    CHECK(m.ok()) << m.status().message();
    sessions.push_back(*m);
  }
  return all.emplace(n, std::move(sessions)).first->second;
}

void BM_RefineSessions(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<SessionManifest>& sessions = Sessions(n);
  RefineOptions options;  // Huber, num_threads = 2
  if (const char* b = std::getenv("SHCT_REFINE_BIN_FRAMES"); b && *b)
    options.bin_frames = std::atoi(b);
  RefineResult last;
  double total = 0.0, report = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    Warnings warnings;
    StatusOr<RefineResult> r = Refine(sessions, std::nullopt, options, &warnings);
    CHECK(r.ok()) << r.status().message();
    const auto solved = std::chrono::steady_clock::now();
    const std::string text = FormatRefineReport(*r);
    StatusOr<std::string> json = FormatCalibrationJson("helmet.json", r->calibration);
    CHECK(json.ok()) << json.status().message();
    benchmark::DoNotOptimize(text.size() + json->size());
    const auto done = std::chrono::steady_clock::now();
    report += std::chrono::duration<double>(done - solved).count();
    total += std::chrono::duration<double>(done - start).count();
    last = std::move(*r);
  }
  const double iters = static_cast<double>(state.iterations());
  state.counters["residuals"] = static_cast<double>(last.residual_count);
  state.counters["solver_iterations"] = last.iterations;
  state.counters["collect_s"] = last.timing.collect;
  state.counters["init_s"] = last.timing.init;
  state.counters["build_s"] = last.timing.build;
  state.counters["solve_s"] = last.timing.solve;
  state.counters["covariance_s"] = last.timing.covariance;
  state.counters["report_s"] = report / iters;
  state.counters["total_s"] = total / iters;
  state.counters["residuals_per_s"] =
      static_cast<double>(last.residual_count) * iters / total;
  state.counters["maxrss_MB"] = MaxRssMb();
}

BENCHMARK(BM_RefineSessions)
    ->Arg(1)
    ->Arg(3)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace shct

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  std::filesystem::remove_all(shct::Dir(), ec);
  return 0;
}
