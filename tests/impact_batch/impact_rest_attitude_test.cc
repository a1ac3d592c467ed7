// `impact --calibration --rest`: the rest trial's attitude is checked as kinematics
// checks it (health/rest_attitude.h, through CalibratedTrialSource): a rest the
// simulator tilted 12° about x of {H} while upright is stated is refused naming the
// angle; the upright one is accepted and its fit handed back (what `shct impact`
// prints).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "health/rest_attitude.h"
#include "impact_batch/impact_batch.h"
#include "io/trial_csv.h"
#include "sim/campaign.h"

namespace shct {
namespace {

TEST(ImpactRestAttitudeTest, TiltedRestIsRefusedUprightAccepted) {
  const std::string dir =
      ::testing::TempDir() + "/impact_rest_attitude_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str()), 0);
  sim::CampaignOptions options;
  options.seed = 3;
  options.duration_scale = 0.05;
  Calibration truth;
  for (double tilt : {0.0, 12.0}) {
    options.truth.rest_tilt_deg = tilt;
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
    ASSERT_TRUE(campaign.ok());
    truth = campaign->TrueCalibration();
    const Trial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial;
    ASSERT_TRUE(
        WriteTrialCsv(dir + (tilt > 0 ? "/rest_tilted.csv" : "/rest.csv"), rest).ok());
  }
  const Eigen::Vector3d up(0, 0, -1);
  RestAttitudeFit fit;
  StatusOr<ImpactKinematicsSource> s =
      CalibratedTrialSource(truth, dir + "/rest_tilted.csv", up, kDefaultMaxTimeJitter,
                            RestCheckOptions(), nullptr, CalibratedSourceOptions(), &fit);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("rest_tilted.csv: the rest's offsets put the "
                                      "helmet 12."),
            std::string::npos)
      << s.status().message();
  EXPECT_NEAR(fit.tilt_deg, 12.0, 0.1);  // the offsets' noise: ≈ 0.015° (see the
                                         // kinematics test)
  s = CalibratedTrialSource(truth, dir + "/rest.csv", up, kDefaultMaxTimeJitter,
                            RestCheckOptions(), nullptr, CalibratedSourceOptions(), &fit);
  EXPECT_TRUE(s.ok()) << s.status().message();
  EXPECT_LT(fit.tilt_deg, 0.1);
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace shct
