// Consistency of every σ SHCT reports (issue 18, "Measured, not asserted"): over N
// simulated campaigns, is each reported σ the actual spread of the errors against the
// simulator's truth? One table, every class of every command. A tool, not a CI test
// (minutes to an hour); it registers no Google Benchmark and has its own main().
//
// Run (from the build folder; everything by environment variable):
//   SHCT_CONSISTENCY_SEEDS=200 nice ./consistency_benchmark > table.txt 2> seeds.log
//   SHCT_CONSISTENCY_COMMANDS=gyro,refine ./consistency_benchmark      (a subset)
// Variables (default):
//   SHCT_CONSISTENCY_SEEDS       campaigns (10); seeds FIRST_SEED … FIRST_SEED + N − 1
//                                (SHCT_CONSISTENCY_CAMPAIGNS, refine_consistency_
//                                benchmark's name, is read when this one is unset)
//   SHCT_CONSISTENCY_FIRST_SEED  (1)
//   SHCT_CONSISTENCY_SCALE       duration_scale of the campaign (0.25; the floors of
//                                sim/campaign.h keep every trial usable)
//   SHCT_CONSISTENCY_COMMANDS    the subset to measure, comma-separated (all):
//                                so, mp, dp, gyro, refine, static, kinematics, impact.
//                                What a selected command needs runs too, unrecorded
//                                (mp needs so; kinematics and impact need dp and gyro)
//   SHCT_CONSISTENCY_IMPACTS     impact trials per campaign (2)
//   SHCT_CONSISTENCY_DRAWS       Monte Carlo draws of each impact's σ (200, `impact`'s)
//   SHCT_CONSISTENCY_METHODS     kinematics estimators, comma-separated (pinv,ml)
//   SHCT_CONSISTENCY_FRAME_STEP  k: every k-th frame of dp_verify is a sample (10)
//   SHCT_CONSISTENCY_SAMPLES     a CSV path: every sample as class,seed,e,sigma (none)
//
// Per seed s, the default campaign (sim::CampaignOptions, seed s, duration_scale above,
// impact_trials above when impacts are measured) is simulated into a temporary folder
// with the project's simulator (sim::SimulateCampaign), and the commands are called
// through their library functions in the order of the linear pipeline
// (pipeline/pipeline.h):
//   so      CalibrateSo              → so S, n, O; so r_x, r_y, r_z (each channel's
//                                      position per coordinate against the element's
//                                      true position)
//   mp      CalibrateMp(positions = calibrate-so's calibration, as the pipeline)
//                                    → mp S, n, O
//   dp      CalibrateDp              → dp S, n, O, r_x, r_y, r_z
//   gyro    CalibrateGyro            → gyro S, n, O
//   refine  Refine({session}), default RefineOptions
//                                    → refine acc S, n, O, r_x/y/z; refine gyro S, n, O
//   static  sim::SimulateMultiposSession (the same options and seed, its own trial),
//           CalibrateMultipos with default options and the truth as the reference
//           (benchmarks/multipos_consistency_benchmark.cc, which has more knobs)
//                                    → static acc S, n, O; static gyro S, n, O
//   kinematics  the pipeline's helmet (MergeClusters(dp, gyro), save-cluster in
//           memory), KinematicsEstimator on the rest trial for each method, every
//           FRAME_STEP-th frame of dp_verify.csv: error against dp_verify_truth.csv
//           and the per-frame Sigma (noise and calibration parts, kinematics_ml.h),
//           each of the 3 axes a sample
//                                    → kin <method> wdot (ω̇, rad/s2), a (a₀ − g,
//                                      mm/s2), w (ω, rad/s)
//   impact  the same helmet through CalibratedTrialSource (σ on: the calibration drawn
//           once per trial and the channels' noise per frame, DRAWS draws, as
//           `shct impact --calibration --rest`) and RunImpactBatch, per method; the
//           metrics against TruthImpactMetrics of impact_k_truth.csv (the same
//           filters and definitions)
//                                    → imp <method> hic15, hic36, peak_a (g),
//                                      peak_w (rad/s), peak_wdot (rad/s2), bric
//           (class names and units are ASCII so that the table's columns align)
// The truth of the calibrations is truth.json (sim::TrueCalibration: S, n, O of
// session 1, the elements' true positions). A command that fails on a seed is counted
// and named on stderr; its classes get no sample from that seed.
//
// The table (benchmarks/consistency_table.h): per class n, seeds, rms_e, rms_s, ratio =
// rms_e / rms_s, mean_z2, its +- from the seeds, bias z, max|z|, verdict; targets ratio
// 0.8 – 1.25 and mean z² 0.7 – 1.4 (issue 18).
// Errors common to the channels of a campaign (g₀, the rig geometry, the tip length,
// the calibration part of a kinematics σ, common to every frame of a trial, and the
// helmet calibration under all impacts of a seed): pooled over channels or frames,
// mean z² is still right in expectation but its spread is that of ~seeds samples, not
// n; the +- column is computed from the seeds alone, so read a class against it.
// Kinematics samples are especially correlated (frames of one trial share the
// calibration error, and are 10 ms apart at FRAME_STEP 10): their n says little.
//
// Stdout: the configuration, failures, the time per command per seed, the table.
// Stderr: one line per seed (its time). Measured cost: benchmarks/README.md.
#include <glog/logging.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "benchmarks/consistency_table.h"
#include "cluster/cluster.h"
#include "core/calibration.h"
#include "core/session.h"
#include "impact_batch/impact_batch.h"
#include "impact_batch/impact_truth.h"
#include "io/kinematics_csv.h"
#include "io/trial_reader.h"
#include "kinematics/kinematics_ml.h"
#include "multipos/multipos_calibration.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "sim/campaign.h"
#include "sim/options.h"
#include "so/so_calibration.h"

namespace shct {
namespace {

using bench::ConsistencyTable;

std::set<std::string> SplitList(const std::string& s) {
  std::set<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.insert(item);
  return out;
}

class Clock {
 public:
  double Lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - t_).count();
    t_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point t_ = std::chrono::steady_clock::now();
};

// The impact metrics compared, by their ImpactMetricNames() column.
struct ImpactMetricClass {
  const char* column;
  const char* name;
  const char* unit;
};
constexpr ImpactMetricClass kImpactMetrics[] = {
    {"hic15", "hic15", "-"},
    {"hic36", "hic36", "-"},
    {"peak_a_g", "peak_a", "g"},
    {"peak_w_rad_s", "peak_w", "rad/s"},
    {"peak_wdot_rad_s2", "peak_wdot", "rad/s2"},
    {"bric", "bric", "-"}};

int Run() {
  const int seeds = bench::EnvInt("SHCT_CONSISTENCY_SEEDS",
                                  bench::EnvInt("SHCT_CONSISTENCY_CAMPAIGNS", 10));
  const int first_seed = bench::EnvInt("SHCT_CONSISTENCY_FIRST_SEED", 1);
  const double scale = bench::EnvDouble("SHCT_CONSISTENCY_SCALE", 0.25);
  const std::set<std::string> all = {"so",     "mp",     "dp",         "gyro",
                                     "refine", "static", "kinematics", "impact"};
  const std::set<std::string> commands = SplitList(bench::EnvString(
      "SHCT_CONSISTENCY_COMMANDS", "so,mp,dp,gyro,refine,static,kinematics,impact"));
  for (const std::string& c : commands)
    CHECK(all.count(c)) << "SHCT_CONSISTENCY_COMMANDS: unknown command '" << c
                        << "' (expected so, mp, dp, gyro, refine, static, kinematics, "
                           "impact)";
  const int impacts = bench::EnvInt("SHCT_CONSISTENCY_IMPACTS", 2);
  const int draws = bench::EnvInt("SHCT_CONSISTENCY_DRAWS", 200);
  const int frame_step = std::max(1, bench::EnvInt("SHCT_CONSISTENCY_FRAME_STEP", 10));
  std::vector<KinematicsMethod> methods;
  for (const std::string& m :
       SplitList(bench::EnvString("SHCT_CONSISTENCY_METHODS", "pinv,ml"))) {
    StatusOr<KinematicsMethod> km = ParseKinematicsMethod(m);
    CHECK(km.ok()) << "SHCT_CONSISTENCY_METHODS: " << km.status().message();
    methods.push_back(*km);
  }
  CHECK_GT(seeds, 0);
  auto on = [&](const char* c) { return commands.count(c) > 0; };
  const bool need_kin = on("kinematics") || on("impact");
  const bool need_so = on("so") || on("mp");
  const bool need_dp = on("dp") || need_kin;
  const bool need_gyro = on("gyro") || need_kin;

  ConsistencyTable table;
  std::FILE* samples = nullptr;
  const std::string samples_path = bench::EnvString("SHCT_CONSISTENCY_SAMPLES", "");
  if (!samples_path.empty()) {
    samples = std::fopen(samples_path.c_str(), "w");
    CHECK(samples != nullptr) << samples_path << ": cannot write";
    table.SetSampleFile(samples);
  }
  const std::string root = "/tmp/shct_consistency_" + std::to_string(::getpid());
  std::filesystem::create_directories(root);
  std::map<std::string, int> failures;
  std::map<std::string, double> seconds;  // per step, summed over seeds
  std::vector<std::string> step_order;
  auto account = [&](const std::string& step, double s) {
    if (!seconds.count(step)) step_order.push_back(step);
    seconds[step] += s;
  };
  auto fail = [&](int seed, const std::string& step, const Status& st) {
    ++failures[step];
    std::fprintf(stderr, "seed %d: %s failed: %s\n", seed, step.c_str(),
                 st.message().c_str());
  };
  Clock total;

  for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
    Clock seed_clock, clock;
    sim::CampaignOptions options;
    options.seed = static_cast<uint64_t>(seed);
    options.duration_scale = scale;
    if (on("impact")) options.impact_trials = impacts;
    const std::string dir = root + "/seed_" + std::to_string(seed);
    sim::CampaignSummary summary;
    const Status st = sim::SimulateCampaign(options, dir, &summary);
    CHECK(st.ok()) << st.message();
    StatusOr<SessionManifest> m = ReadSessionYaml(dir + "/session.yaml");
    CHECK(m.ok()) << m.status().message();
    const Calibration truth = sim::TrueCalibration(options);
    account("simulate", clock.Lap());

    std::optional<Calibration> so_cal, dp_cal, gyro_cal;
    if (need_so) {
      StatusOr<SoResult> so = CalibrateSo(*m, SoOptions(), nullptr);
      if (so.ok()) {
        so_cal = so->calibration;
        if (on("so")) bench::AddAccelerometerSamples(&table, "so", seed, *so_cal, truth);
      } else {
        fail(seed, "calibrate-so", so.status());
      }
      account("calibrate-so", clock.Lap());
    }
    if (on("mp") && so_cal) {
      StatusOr<MpResult> mp = CalibrateMp(*m, *so_cal, MpOptions(), nullptr);
      if (mp.ok())
        bench::AddAccelerometerSamples(&table, "mp", seed, mp->calibration, truth,
                                       bench::kNoPosition);
      else
        fail(seed, "calibrate-mp", mp.status());
      account("calibrate-mp", clock.Lap());
    }
    if (need_dp) {
      StatusOr<DpResult> dp = CalibrateDp(*m, DpOptions(), nullptr);
      if (dp.ok()) {
        dp_cal = dp->calibration;
        if (on("dp")) bench::AddAccelerometerSamples(&table, "dp", seed, *dp_cal, truth);
      } else {
        fail(seed, "calibrate-dp", dp.status());
      }
      account("calibrate-dp", clock.Lap());
    }
    if (need_gyro) {
      StatusOr<GyroResult> g = CalibrateGyro(*m, GyroOptions(), nullptr);
      if (g.ok()) {
        gyro_cal = g->calibration;
        if (on("gyro"))
          bench::AddGyroscopeSamples(&table, "gyro", seed, *gyro_cal, truth);
      } else {
        fail(seed, "calibrate-gyro", g.status());
      }
      account("calibrate-gyro", clock.Lap());
    }
    if (on("refine")) {
      StatusOr<RefineResult> r = Refine({*m}, std::nullopt, RefineOptions(), nullptr);
      if (r.ok()) {
        bench::AddAccelerometerSamples(&table, "refine acc", seed, r->calibration, truth);
        bench::AddGyroscopeSamples(&table, "refine gyro", seed, r->calibration, truth);
      } else {
        fail(seed, "refine", r.status());
      }
      account("refine", clock.Lap());
    }
    if (on("static")) {
      const std::string mdir = dir + "/multipos";
      const Status ms = sim::SimulateMultiposSession(options, mdir);
      CHECK(ms.ok()) << ms.message();
      StatusOr<SessionManifest> mm = ReadSessionYaml(mdir + "/session.yaml");
      CHECK(mm.ok()) << mm.status().message();
      StatusOr<Calibration> mtruth = ReadCalibrationJson(mdir + "/truth.json");
      CHECK(mtruth.ok()) << mtruth.status().message();
      account("simulate multipos", clock.Lap());
      StatusOr<MultiposResult> r =
          CalibrateMultipos(*mm, MultiposOptions(), &*mtruth, nullptr);
      if (r.ok()) {
        bench::AddAccelerometerSamples(&table, "static acc", seed, r->calibration,
                                       *mtruth, bench::kNoPosition);
        bench::AddGyroscopeSamples(&table, "static gyro", seed, r->calibration, *mtruth);
      } else {
        fail(seed, "calibrate-static", r.status());
      }
      account("calibrate-static", clock.Lap());
    }

    std::optional<Calibration> helmet;
    if (need_kin && dp_cal && gyro_cal) {
      StatusOr<Calibration> merged = MergeClusters(*dp_cal, *gyro_cal);
      if (merged.ok())
        helmet = *merged;
      else
        fail(seed, "save-cluster", merged.status());
    }
    const std::vector<const TrialEntry*> rest = m->TrialsOfKind(TrialKind::kRest);
    CHECK(!rest.empty());
    if (on("kinematics") && helmet) {
      const std::vector<const TrialEntry*> verify = m->TrialsOfKind(TrialKind::kDpVerify);
      CHECK(!verify.empty());
      StatusOr<Trial> rest_trial = ReadTrial(rest.front()->file_path, {}, nullptr);
      CHECK(rest_trial.ok()) << rest_trial.status().message();
      StatusOr<Trial> trial = ReadTrial(verify.front()->file_path, {}, nullptr);
      CHECK(trial.ok()) << trial.status().message();
      StatusOr<KinematicsSeries> ktruth = ReadKinematicsCsv(dir + "/dp_verify_truth.csv");
      CHECK(ktruth.ok()) << ktruth.status().message();
      CHECK_EQ(ktruth->size(), trial->frames());
      for (KinematicsMethod method : methods) {
        KinematicsEstimatorOptions eo;
        eo.method = method;
        StatusOr<KinematicsEstimator> est = KinematicsEstimator::Create(
            *helmet, *rest_trial, rest.front()->gravity_in_helmet, eo);
        const std::string prefix = std::string("kin ") + KinematicsMethodName(method);
        if (!est.ok()) {
          fail(seed, prefix, est.status());
          continue;
        }
        std::vector<const std::vector<double>*> acc, gyro;
        for (const std::string& c : est->pinv().accelerometer_channels())
          acc.push_back(&trial->Column(c));
        for (const std::string& c : est->pinv().gyroscope_channels())
          gyro.push_back(&trial->Column(c));
        const std::vector<double>& tcol = trial->Column("t");
        std::vector<double> av(acc.size()), gv(gyro.size());
        KinematicsWorkspace ws;
        KinematicsLinearisation lin;
        for (size_t f = 0; f < trial->frames(); f += frame_step) {
          for (size_t i = 0; i < acc.size(); ++i) av[i] = (*acc[i])[f];
          for (size_t j = 0; j < gyro.size(); ++j) gv[j] = (*gyro[j])[f];
          const KinematicsSample s = est->Apply(tcol[f], av.data(), gv.data(), &ws, &lin);
          const KinematicsVector sigma = est->Sigma(s, lin, std::nullopt);
          const KinematicsVector e = ToVector(s) - ToVector((*ktruth)[f]);
          for (int k = 0; k < 3; ++k) {
            table.Add(seed, prefix + " wdot", "rad/s2", e[k], sigma[k]);
            table.Add(seed, prefix + " a", "mm/s2", e[3 + k], sigma[3 + k]);
            table.Add(seed, prefix + " w", "rad/s", e[6 + k], sigma[6 + k]);
          }
        }
      }
      account("kinematics", clock.Lap());
    }
    if (on("impact") && helmet && impacts > 0) {
      std::vector<std::string> trials, truths;
      for (int k = 1; k <= impacts; ++k) {
        trials.push_back(dir + "/impact_" + std::to_string(k) + ".csv");
        truths.push_back(dir + "/impact_" + std::to_string(k) + "_truth.csv");
      }
      ImpactBatchOptions bo;
      bo.monte_carlo.draws = draws;
      bo.threads = 1;
      StatusOr<std::vector<ImpactMetrics>> itruth = TruthImpactMetrics(truths, bo.impact);
      CHECK(itruth.ok()) << itruth.status().message();
      const std::vector<std::string>& names = ImpactMetricNames();
      for (KinematicsMethod method : methods) {
        const std::string prefix = std::string("imp ") + KinematicsMethodName(method);
        CalibratedSourceOptions so;
        so.method = method;
        so.sigma = true;
        StatusOr<ImpactKinematicsSource> source = CalibratedTrialSource(
            *helmet, rest.front()->file_path, rest.front()->gravity_in_helmet,
            kDefaultMaxTimeJitter, RestCheckOptions(), nullptr, so);
        if (!source.ok()) {
          fail(seed, prefix, source.status());
          continue;
        }
        StatusOr<std::vector<ImpactTrialResult>> results =
            RunImpactBatch(trials, *source, bo);
        if (!results.ok()) {
          fail(seed, prefix, results.status());
          continue;
        }
        for (size_t k = 0; k < results->size(); ++k) {
          const ImpactTrialResult& r = (*results)[k];
          const std::vector<double> measured = FlattenImpactMetrics(r.metrics);
          const std::vector<double> exact = FlattenImpactMetrics((*itruth)[k]);
          for (const ImpactMetricClass& mc : kImpactMetrics) {
            const size_t col =
                std::find(names.begin(), names.end(), mc.column) - names.begin();
            CHECK_LT(col, names.size()) << mc.column;
            if (r.sigma.size() != names.size()) continue;
            table.Add(seed, prefix + " " + mc.name, mc.unit, measured[col] - exact[col],
                      r.sigma[col]);
          }
        }
      }
      account("impact", clock.Lap());
    }
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    std::fprintf(stderr, "seed %d (%d/%d): %.1f s\n", seed, seed - first_seed + 1, seeds,
                 seed_clock.Lap());
  }
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  if (samples) std::fclose(samples);
  const double total_s = total.Lap();

  std::string list;
  for (const std::string& c : commands) list += (list.empty() ? "" : ",") + c;
  std::string method_list;
  for (KinematicsMethod km : methods)
    method_list += std::string(method_list.empty() ? "" : ",") + KinematicsMethodName(km);
  std::printf(
      "consistency: %d seeds (%d..%d), duration_scale %g, commands %s; impacts %d per "
      "seed, %d draws; methods %s; kinematics every %d-th frame\n",
      seeds, first_seed, first_seed + seeds - 1, scale, list.c_str(),
      on("impact") ? impacts : 0, draws, method_list.c_str(), frame_step);
  std::printf("failures:");
  if (failures.empty()) std::printf(" none");
  for (const auto& [step, n] : failures) std::printf(" %s %d;", step.c_str(), n);
  std::printf("\ntime per seed:");
  for (const std::string& step : step_order)
    std::printf(" %s %.2f s;", step.c_str(), seconds[step] / seeds);
  std::printf(" total %.2f s (all seeds %.1f s)\n", total_s / seeds, total_s);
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
