// impact_batch/impact_batch: the batch gives one CSV whatever the thread count (issue
// 23). Simulated impacts (sim/, 20 kHz) written to files, the true calibration with a std
// on every parameter (so the σ draws perturb the calibration, not only the noise),
// through CalibratedTrialSource and RunImpactBatch with 1, 2 and 8 threads, for pinv and
// ml, with and without σ draws, several times each: every CSV must be byte-identical to
// the one-thread one. Before the fix, `--method=ml` shared the estimator's scratch
// between the workers and gave different metrics from run to run (8 of 12 runs of the
// demo's three impacts); ThreadSanitizer (scripts/tsan.sh) reports the race itself.
#include <glog/logging.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "impact_batch/impact_batch.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics_ml.h"
#include "records/calibration_json.h"
#include "sim/campaign.h"

namespace shct {
namespace {

struct Files {
  std::string dir;
  Calibration c;
  std::vector<std::string> trials;  // three impacts, the first one twice
};

const Files& Campaign() {
  static const Files* f = [] {
    auto* out = new Files;
    out->dir = (std::filesystem::temp_directory_path() /
                ("shct_impact_threads_" + std::to_string(::getpid())))
                   .string();
    std::filesystem::create_directories(out->dir);
    sim::CampaignOptions o;
    o.impact_trials = 3;
    o.duration_scale = 0.05;
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
    CHECK(campaign.ok()) << campaign.status().message();
    out->c = campaign->TrueCalibration();
    // A std on every parameter: 0.2 % of S, 0.2°, 0.5 mm (the draws then move the
    // calibration too, through KinematicsPerturbation's factors).
    for (AccelerometerCalibration& a : out->c.accelerometers) {
      a.std.emplace();
      a.std->sensitivity = 2e-3 * a.sensitivity;
      a.std->axis_deg = 0.2;
      a.std->position_mm = Eigen::Vector3d::Constant(0.5);
    }
    for (GyroscopeCalibration& g : out->c.gyroscopes) {
      g.std.emplace();
      g.std->sensitivity = 2e-3 * g.sensitivity;
      g.std->axis_deg = 0.2;
    }
    CHECK(WriteTrialCsv(out->dir + "/rest.csv",
                        campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial)
              .ok());
    for (int k = 1; k <= 3; ++k) {
      const std::string name = "impact_" + std::to_string(k) + ".csv";
      CHECK(WriteTrialCsv(out->dir + "/" + name,
                          campaign->Simulate(campaign->FindTrial(0, name)).trial)
                .ok());
      out->trials.push_back(out->dir + "/" + name);
    }
    out->trials.push_back(out->trials.front());
    return out;
  }();
  return *f;
}

std::string BatchCsv(KinematicsMethod method, int draws, int threads) {
  const Files& f = Campaign();
  CalibratedSourceOptions so;
  so.method = method;
  so.sigma = draws > 0;
  StatusOr<ImpactKinematicsSource> source =
      CalibratedTrialSource(f.c, f.dir + "/rest.csv", Eigen::Vector3d(0, 0, -1),
                            /*max_time_jitter=*/0.01, RestCheckOptions(), nullptr, so);
  CHECK(source.ok()) << source.status().message();
  ImpactBatchOptions bo;
  bo.threads = threads;
  bo.monte_carlo.draws = draws;
  StatusOr<std::vector<ImpactTrialResult>> r = RunImpactBatch(f.trials, *source, bo);
  CHECK(r.ok()) << r.status().message();
  return FormatImpactCsv(*r);
}

TEST(ImpactThreadsTest, TheCsvDoesNotDependOnTheThreadCount) {
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    for (int draws : {0, 8}) {
      SCOPED_TRACE(std::string(KinematicsMethodName(method)) + ", " +
                   std::to_string(draws) + " draws");
      const std::string one = BatchCsv(method, draws, 1);
      ASSERT_EQ(std::count(one.begin(), one.end(), '\n'), 5);  // header + 4 trials
      for (int round = 0; round < 3; ++round)
        for (int threads : {2, 8})
          EXPECT_EQ(BatchCsv(method, draws, threads), one)
              << threads << " threads, round " << round;
    }
  }
}

}  // namespace
}  // namespace shct
