// End to end: a simulated impact trial (sim/impact.h) through the seed's pseudo-inverse
// kinematics (kinematics.h) with the TRUE calibration reproduces the simulator's
// truth kinematics. The two are independent: the simulator differentiates each
// element's own world trajectory numerically, the kinematics inverts SPEC §3's rigid-
// body model; they meet only in the physics.

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "kinematics/kinematics.h"
#include "sim/campaign.h"
#include "sim/impact.h"

namespace shct {
namespace {

struct MaxErrors {
  double w = 0, wdot = 0, a = 0;                 // max |error| over the frames
  double w_peak = 0, wdot_peak = 0, a_peak = 0;  // max |truth|
};

MaxErrors RunNoiseFree(sim::CampaignOptions options) {
  options.impact_trials = 3;
  options.duration_scale = 0.05;
  options.noise = sim::NoiseOptions::NoiseFree();
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  EXPECT_TRUE(campaign.ok()) << campaign.status().message();
  const sim::SimulatedTrial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
  StatusOr<HelmetKinematics> kin = HelmetKinematics::Create(
      campaign->TrueCalibration(), rest.trial, Eigen::Vector3d(0, 0, -1));
  EXPECT_TRUE(kin.ok()) << kin.status().message();
  MaxErrors e;
  for (int k = 1; k <= 3; ++k) {
    const sim::SimulatedTrial sim = campaign->Simulate(
        campaign->FindTrial(0, "impact_" + std::to_string(k) + ".csv"));
    std::vector<const std::vector<double>*> acc, gyro;
    for (const std::string& c : kin->accelerometer_channels())
      acc.push_back(&sim.trial.Column(c));
    for (const std::string& c : kin->gyroscope_channels())
      gyro.push_back(&sim.trial.Column(c));
    std::vector<double> va(acc.size()), vg(gyro.size());
    for (size_t f = 0; f < sim.trial.frames(); ++f) {
      for (size_t i = 0; i < acc.size(); ++i) va[i] = (*acc[i])[f];
      for (size_t j = 0; j < gyro.size(); ++j) vg[j] = (*gyro[j])[f];
      const KinematicsSample s =
          kin->Apply(sim.trial.Column("t")[f], va.data(), vg.data());
      const KinematicsSample& t = sim.truth_kinematics[f];
      e.w = std::max(e.w, (s.w - t.w).norm());
      e.wdot = std::max(e.wdot, (s.wdot - t.wdot).norm());
      e.a = std::max(e.a, (s.a - t.a).norm());
      e.w_peak = std::max(e.w_peak, t.w.norm());
      e.wdot_peak = std::max(e.wdot_peak, t.wdot.norm());
      e.a_peak = std::max(e.a_peak, t.a.norm());
    }
  }
  return e;
}

TEST(KinematicsImpactTest, TrueCalibrationReproducesTheImpactTruth) {
  // The default helmet (its impacts kept inside its ±120 g, ±33 rad/s) and the
  // impact-grade one at the strong end of the ranges (120–150 g, 7–8 krad/s²).
  sim::CampaignOptions strong = sim::CampaignOptions::ImpactHelmet();
  strong.impact.peak_g_min = 120.0;
  strong.impact.peak_wdot_krad_s2_min = 7.0;
  for (const sim::CampaignOptions& options : {sim::CampaignOptions(), strong}) {
    const MaxErrors e = RunNoiseFree(options);
    EXPECT_GT(e.wdot_peak, 2000.0);  // real impacts
    EXPECT_GT(e.a_peak, 40 * 9806.65);
    // Tolerances. ω: the gyros' G (V − O) is exact up to rounding (measured ≤ 1e-11
    // rad/s). ω̇ and a₀ − g: the simulator's truth comes from nested first-derivative
    // stencils of the pose and the accelerometers from second-derivative stencils of
    // each element's position, so the two routes differ by the stencils' truncation
    // (measured ≤ 1.2e-3 rad/s² and 0.022 mm/s² over 6 trials, ≤ 2e-7 of the peaks);
    // the bounds are 15–25 times that, and 10³ times below the pinv's noise (≈ 1
    // rad/s² per frame, ≈ 200 mm/s²). A wrong lever arm, axis or sign in either the
    // trial or the kinematics shows as errors of the size of the signal.
    EXPECT_LT(e.w, 1e-9);
    EXPECT_LT(e.wdot, 2e-2);
    EXPECT_LT(e.a, 0.5);
  }
}

}  // namespace
}  // namespace shct
