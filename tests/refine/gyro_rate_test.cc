// Issue 18 (gyro sensitivity): the encoder rate the gyro regressions use
// (models/filters.h RateDerivative, models/rig_kinematics.h RigRatesFromTrial) and the
// bias of calibrate-gyro and refine on a DP motion whose ω_x, ω_y are strongly nonlinear
// in θ (joint 2 swinging ±110°: ω_x = θ̇₁ cos θ₂ carries harmonics up to ~5 Hz).
// Noise-free sensors and encoders: every error is a bias. Each test fails on the code
// before the fix (measured there on this 4 s trial: calibrate-gyro +3.9, +2.6, +12.3
// ppm; refine −99.2, −56.0, 0.0 ppm; after it: |error| ≤ 0.013 ppm).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "core/units.h"
#include "models/filters.h"
#include "refine/refine.h"
#include "rig/gyro_calibration.h"
#include "sim/options.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

// Gain of the rate routes on a sinusoid, away from the edges.
double WorstRelativeError(const std::vector<double>& rate,
                          double amplitude,
                          double w,
                          double fs) {
  double worst = 0.0;
  for (size_t k = 2000; k + 2000 < rate.size(); ++k)
    worst = std::max(worst, std::abs(rate[k] - amplitude * w * std::cos(w * k / fs)));
  return worst / (amplitude * w);
}

TEST(GyroRate, RateDerivativeIsFlatWhereTheDpMoves) {
  const double fs = 1000.0;
  for (double f : {0.5, 1.3, 2.7}) {
    const double w = 2.0 * kPi * f, A = 0.7;
    std::vector<double> theta(12000);
    for (size_t k = 0; k < theta.size(); ++k) theta[k] = A * std::sin(w * k / fs);
    const double flat = WorstRelativeError(
        RateDerivative(theta, fs, GyroOptions().rate_lowpass), A, w, fs);
    const double old =
        WorstRelativeError(Derivative(theta, fs, LowPassOptions{4, 10.0}), A, w, fs);
    std::printf("%.1f Hz: RateDerivative %.2g, Derivative (4, 10 Hz) %.2g\n", f, flat,
                old);
    EXPECT_LT(flat, 2e-8);
    // The old route's loss 1 − |H|² sin(ωh)/(ωh): 11 ppm at 1.3 Hz, 76 ppm at 2.7 Hz.
    if (f > 1.0) {
      EXPECT_GT(old, 1e-5);
    }
  }
}

sim::CampaignOptions LargeSwingCampaign() {
  sim::CampaignOptions o = ShortCampaign(0.25, 41);
  o.noise = sim::NoiseOptions::NoiseFree();
  o.truth.dp_dynamic = {sim::MultiSine{0.0, {{35.0, 0.55, 0.0}}, 1.5},
                        sim::MultiSine{0.0, {{110.0, 1.3, 0.0}}, 1.5}};
  o.accelerometer_only_sessions = {1};  // the gyros seen by the DP only
  return o;
}

double WorstSensitivityErrorPpm(const Calibration& c,
                                const Calibration& truth,
                                const char* what) {
  double worst = 0.0;
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    const double t = truth.FindGyroscope(g.channel)->sensitivity;
    const double ppm = (g.sensitivity - t) / t * 1e6;
    std::printf("%s %s: S error %+.3f ppm\n", what, g.channel.c_str(), ppm);
    worst = std::max(worst, std::abs(ppm));
  }
  return worst;
}

TEST(GyroRate, CalibrateGyroIsUnbiasedOnALargeSwing) {
  StatusOr<SimulatedSession> s = SimulateSession(LargeSwingCampaign(), "gyro_rate_cg");
  ASSERT_TRUE(s.ok()) << s.status().message();
  Warnings warnings;
  StatusOr<GyroResult> g = CalibrateGyro(s->session, GyroOptions(), &warnings);
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_LT(WorstSensitivityErrorPpm(g->calibration, s->truth, "calibrate-gyro"), 0.1);
}

TEST(GyroRate, RefineIsUnbiasedOnALargeSwing) {
  StatusOr<SimulatedSession> s = SimulateSession(LargeSwingCampaign(), "gyro_rate_rf");
  ASSERT_TRUE(s.ok()) << s.status().message();
  RefineOptions ro;
  ro.loss = RobustLoss::kNone;  // noise-free: a robust loss would hide a mismatch
  ro.compute_covariance = false;
  StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, ro, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_LT(WorstSensitivityErrorPpm(r->calibration, s->truth, "refine"), 0.1);
  // The route before the fix (voltages through the encoder rate's transfer function):
  // −99 and −56 ppm on x and y, 0 on z.
  ro.flat_gyro_rate = false;
  StatusOr<RefineResult> old = Refine({s->session}, std::nullopt, ro, nullptr);
  ASSERT_TRUE(old.ok()) << old.status().message();
  EXPECT_GT(WorstSensitivityErrorPpm(old->calibration, s->truth, "refine (matched)"),
            30.0);
}

}  // namespace
}  // namespace shct
