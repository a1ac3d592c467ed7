// Kinematics through the trial-source interface (io/trial_source.h): the same
// simulated dp_verify trial as CSV and as C3D (the sensors as analog channels, 32-bit
// floats, read in chunks) gives the same kinematics (exactly: the voltages are on the ADC
// grid); and a trial of unknown format is refused as ReadTrial refuses it (before,
// kinematics/kinematics.cc streamed any non-.mat name as CSV, disagreeing with
// io/trial_reader.cc).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "io/c3d_writer.h"
#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "io/trial_reader.h"
#include "kinematics/kinematics.h"
#include "sim/campaign.h"

namespace shct {
namespace {

std::string Dir() {
  const std::string d =
      ::testing::TempDir() + "/shct_kin_c3d_" + std::to_string(::getpid());
  std::system(("mkdir -p " + d).c_str());
  return d;
}

TEST(KinematicsC3d, SameKinematicsFromC3dAndCsv) {
  sim::CampaignOptions o;
  o.duration_scale = 0.3;
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
  ASSERT_TRUE(campaign.ok());
  const std::string d = Dir();
  const Trial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial;
  const Trial trial = campaign->Simulate(campaign->FindTrial(0, "dp_verify.csv")).trial;
  ASSERT_TRUE(WriteTrialCsv(d + "/rest.csv", rest).ok());
  ASSERT_TRUE(WriteTrialCsv(d + "/trial.csv", trial).ok());
  C3dWriteOptions w;  // no markers: every column an analog channel at 1000 Hz
  ASSERT_TRUE(WriteTrialC3d(d + "/trial.c3d", trial, w).ok());
  const Calibration truth = campaign->TrueCalibration();
  const Eigen::Vector3d up(0, 0, -1);
  ASSERT_TRUE(ComputeKinematicsFile(truth, d + "/rest.csv", up, d + "/trial.csv",
                                    d + "/K_csv.csv", nullptr)
                  .ok());
  const Status st = ComputeKinematicsFile(truth, d + "/rest.csv", up, d + "/trial.c3d",
                                          d + "/K_c3d.csv", nullptr);
  ASSERT_TRUE(st.ok()) << st.message();
  StatusOr<KinematicsSeries> a = ReadKinematicsCsv(d + "/K_csv.csv");
  StatusOr<KinematicsSeries> b = ReadKinematicsCsv(d + "/K_c3d.csv");
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), trial.frames());
  ASSERT_EQ(b->size(), a->size());
  // The simulated voltages sit on the 16-bit ADC grid, code · 5 V / 2¹⁶ with code <
  // 2¹⁶: 5·code < 2²⁴ fits a float's 24-bit significand, so float32 storage holds every
  // sample exactly and the kinematics are identical, digit for digit.
  double da = 0, dw = 0, dwd = 0;
  for (size_t f = 0; f < a->size(); ++f) {
    ASSERT_NEAR((*a)[f].t, (*b)[f].t, 1e-7);
    da = std::max(da, ((*a)[f].a - (*b)[f].a).norm());
    dw = std::max(dw, ((*a)[f].w - (*b)[f].w).norm());
    dwd = std::max(dwd, ((*a)[f].wdot - (*b)[f].wdot).norm());
  }
  std::printf("C3D vs CSV kinematics: |da| %.2e mm/s², |dw| %.2e rad/s, |dwdot| %.2e\n",
              da, dw, dwd);
  EXPECT_EQ(da, 0.0);
  EXPECT_EQ(dw, 0.0);
  EXPECT_EQ(dwd, 0.0);
  std::system(("rm -rf " + d).c_str());
}

TEST(KinematicsC3d, UnknownFormatRefusedLikeReadTrial) {
  sim::CampaignOptions o;
  o.duration_scale = 0.1;
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(o);
  ASSERT_TRUE(campaign.ok());
  const std::string d = Dir();
  const Trial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv")).trial;
  ASSERT_TRUE(WriteTrialCsv(d + "/rest.csv", rest).ok());
  ASSERT_TRUE(WriteTrialCsv(d + "/trial.txt", rest).ok());  // a CSV under a .txt name
  const Status st = ComputeKinematicsFile(campaign->TrueCalibration(), d + "/rest.csv",
                                          Eigen::Vector3d(0, 0, -1), d + "/trial.txt",
                                          d + "/K.csv", nullptr);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.message(), ReadTrial(d + "/trial.txt", {}, nullptr).status().message());
  EXPECT_EQ(std::fopen((d + "/K.csv").c_str(), "r"), nullptr);
  std::system(("rm -rf " + d).c_str());
}

}  // namespace
}  // namespace shct
