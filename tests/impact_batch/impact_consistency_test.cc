// `shct impact --calibration` checks every trial's consistency (issue 19,
// kinematics/consistency.h) as `kinematics` does: on the simulator's impacts (20 kHz,
// 0.1 s) with sim/faults.h, a clean impact is "ok", a swap of two channels more than
// 30° apart is named in the `consistency` column for pinv and ml, refuse fails the
// batch, exclude re-estimates without the pair. The calibration is the simulator's
// truth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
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
      if (policy == InconsistencyPolicy::kExclude)
        EXPECT_NE((*r)[1].consistency.find(" excluded"), std::string::npos);
      const std::string csv = FormatImpactCsv(*r);
      EXPECT_NE(csv.find(",consistency\n"), std::string::npos);
    }
  }
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace shct
