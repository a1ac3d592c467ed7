// `shct impact --calibration` checks every trial's consistency (issue 19,
// kinematics/consistency.h) as `kinematics` does: on the simulator's impacts (20 kHz,
// 0.1 s) with sim/faults.h, a clean impact is "ok", a swap of two channels more than
// 30° apart is named in the `consistency` column for pinv and ml, refuse fails the
// batch, exclude re-estimates without the pair. The calibration is the simulator's
// truth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "impact_batch/impact_batch.h"
#include "io/trial_csv.h"
#include "kinematics/consistency.h"
#include "sim/campaign.h"
#include "sim/faults.h"

namespace shct {
namespace {

TEST(ImpactConsistencyTest, SwapNamedPerTrialAndThePolicies) {
  const std::string dir =
      ::testing::TempDir() + "/impact_consistency_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  sim::CampaignOptions o;
  o.seed = 3;
  o.duration_scale = 0.25;
  o.impact_trials = 2;
  o.faults = {*sim::ParseFault("impact_2:acc_3,acc_4:swap")};
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
  ASSERT_TRUE(campaign.ok()) << campaign.status().message();
  ASSERT_TRUE(WriteTrialCsv(dir + "/rest.csv",
                            campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial)
                  .ok());
  std::vector<std::string> trials;
  for (const char* f : {"impact_1.csv", "impact_2.csv"}) {
    ASSERT_TRUE(
        WriteTrialCsv(dir + "/" + f, campaign->Simulate(campaign->FindTrial(0, f)).trial)
            .ok());
    trials.push_back(dir + "/" + f);
  }
  const Calibration truth = campaign->TrueCalibration();
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    for (InconsistencyPolicy policy :
         {InconsistencyPolicy::kWarn, InconsistencyPolicy::kRefuse,
          InconsistencyPolicy::kExclude}) {
      SCOPED_TRACE(std::string(KinematicsMethodName(method)) + " " +
                   InconsistencyPolicyName(policy));
      CalibratedSourceOptions so;
      so.method = method;
      so.on_inconsistent = policy;
      Warnings w;
      StatusOr<ImpactKinematicsSource> source =
          CalibratedTrialSource(truth, dir + "/rest.csv", {0, 0, -1},
                                kDefaultMaxTimeJitter, RestCheckOptions(), &w, so);
      ASSERT_TRUE(source.ok()) << source.status().message();
      ImpactBatchOptions bo;
      bo.monte_carlo.draws = 0;
      StatusOr<std::vector<ImpactTrialResult>> r = RunImpactBatch(trials, *source, bo);
      if (policy == InconsistencyPolicy::kRefuse) {
        ASSERT_FALSE(r.ok());
        EXPECT_NE(r.status().message().find("acc_3, acc_4 swap"), std::string::npos)
            << r.status().message();
        continue;
      }
      ASSERT_TRUE(r.ok()) << r.status().message();
      EXPECT_EQ((*r)[0].consistency, "ok");
      EXPECT_EQ((*r)[1].consistency.rfind("acc_3+acc_4 swap ", 0), 0u)
          << (*r)[1].consistency;
      if (policy == InconsistencyPolicy::kExclude) {
        EXPECT_NE((*r)[1].consistency.find(" excluded"), std::string::npos);
      }
      const std::string csv = FormatImpactCsv(*r);
      EXPECT_NE(csv.find(",consistency\n"), std::string::npos);
    }
  }
  std::system(("rm -rf " + dir).c_str());
}

// `impact --kinematics`: the `consistency` column from each file's first comment line
// (the verdict `kinematics` wrote, kinematics/consistency.h Summary), "unknown" for a
// file without it; an inconsistent file is a warning naming it. The files are written
// here by hand (the verdict's text as ConsistencyVerdict::Summary forms it: the
// independent truth is the line itself), three frames of zeros each.
TEST(ImpactConsistencyTest, KinematicsFilesGiveTheirVerdictsColumn) {
  const std::string dir =
      ::testing::TempDir() + "/impact_kin_consistency_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const auto write = [&](const std::string& name, const std::string& first) {
    std::ofstream f(dir + "/" + name);
    if (!first.empty()) f << "# " << first << "\n";
    f << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n";
    for (int k = 0; k < 3; ++k) f << k * 5e-5 << ",0,0,0,0,0,0,0,0,0\n";
    return dir + "/" + name;
  };
  const std::vector<std::string> trials = {
      write("ok.csv",
            "kinematics: consistency: consistent (mean χ² 8.03 for 8 dof (pinv), 2000 "
            "frames, 20 windows of 100 frames, false-alarm rate 1 % per trial)"),
      write("bad.csv",
            "kinematics: consistency: inconsistent (mean χ² 30.00 for 8 dof (pinv), 2000 "
            "frames, 20 windows of 100 frames, false-alarm rate 1 % per trial; 3 windows "
            "flagged) over t 0.020–0.100 s: acc_3, acc_4 swap (explains 99 % of the "
            "excess)"),
      write("old.csv", ""),
      write("excl.csv",
            "kinematics: consistency: inconsistent (mean χ² 30.00 for 8 dof (pinv), 2000 "
            "frames, 20 windows of 100 frames, false-alarm rate 1 % per trial; 3 windows "
            "flagged) over t 0.050–0.100 s: acc_7 stuck from t = 0.050 s (explains 100 % "
            "of the excess); re-estimated without acc_7 (as --exclude_channels=acc_7); "
            "without them: consistent (mean χ² 8.00 for 7 dof)")};
  ImpactBatchOptions bo;
  bo.monte_carlo.draws = 0;
  bo.impact.a_cfc = bo.impact.w_cfc = bo.impact.wdot_cfc = 0;
  StatusOr<std::vector<ImpactTrialResult>> r =
      RunImpactBatch(trials, KinematicsFileSource(), bo);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ((*r)[0].consistency, "ok");
  EXPECT_EQ((*r)[1].consistency, "acc_3+acc_4 swap 0.020-0.100s");
  EXPECT_EQ((*r)[2].consistency, "unknown");
  EXPECT_EQ((*r)[3].consistency, "acc_7 stuck 0.050-0.100s excluded");
  // The inconsistent files' warnings name them; the consistent and the old do not warn.
  for (size_t k = 0; k < trials.size(); ++k) {
    bool named = false;
    for (const Warning& w : (*r)[k].warnings)
      if (w.message.rfind(trials[k] + ": impact: from kinematics: consistency: "
                                      "inconsistent",
                          0) == 0)
        named = true;
    EXPECT_EQ(named, k == 1 || k == 3) << trials[k];
    if (k == 0 || k == 2) {
      EXPECT_TRUE((*r)[k].warnings.empty()) << trials[k];
    }
  }
  const std::string csv = FormatImpactCsv(*r);
  EXPECT_NE(csv.find(",consistency\n"), std::string::npos);
  EXPECT_NE(csv.find(",unknown\n"), std::string::npos);
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace shct
