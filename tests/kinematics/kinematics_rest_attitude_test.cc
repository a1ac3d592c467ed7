// The rest trial's attitude against the calibration's offsets (health/rest_attitude.h),
// on the project's simulator: rests tilted from their stated attitude by a known angle
// (sim TruthOptions::rest_tilt_deg), the day's offsets drifted by a known σ (the
// campaign's second session: one random-walk step of offset_drift_v on every channel).
#include <glog/logging.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "health/rest_attitude.h"
#include "health/rest_check.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics.h"
#include "sim/campaign.h"
#include "tests/support/consistency.h"

namespace shct {
namespace {

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::vector<std::string> Channels(const Calibration& c) {
  std::vector<std::string> out;
  for (const auto& a : c.accelerometers) out.push_back(a.channel);
  for (const auto& g : c.gyroscopes) out.push_back(g.channel);
  return out;
}

sim::CampaignOptions ShortCampaign(uint64_t seed) {
  sim::CampaignOptions options;
  options.seed = seed;
  options.duration_scale = 0.05;  // rest 1 s (its floor, 1001 frames)
  return options;
}

// The rest of `session` and its fit against `c` at the stated upright attitude.
struct RestCase {
  Trial rest;
  Calibration truth;
  std::vector<RestChannelStats> stats;
};

RestCase MakeRest(const sim::CampaignOptions& options, int session = 0) {
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  CHECK(campaign.ok()) << campaign.status().message();
  RestCase out;
  out.rest = campaign->Simulate(campaign->FindTrial(session, "rest.csv")).trial;
  out.rest.path = "rest.csv";
  out.truth = campaign->TrueCalibration();
  // The calibration of the first session only: its offsets, no session_offsets (so τ is
  // the stated tolerance).
  out.truth.session_offsets.clear();
  for (size_t i = 0; i < out.truth.accelerometers.size(); ++i)
    out.truth.accelerometers[i].offset = campaign->session_offsets()[0].acc_v[i];
  for (size_t j = 0; j < out.truth.gyroscopes.size(); ++j)
    out.truth.gyroscopes[j].offset = campaign->session_offsets()[0].gyro_v[j];
  const Status st =
      CheckRestTrial(out.rest, Channels(out.truth), RestCheckOptions(), &out.stats);
  CHECK(st.ok()) << st.message();
  return out;
}

const Eigen::Vector3d kUp(0, 0, -1);

// The case and its neighbours, one campaign (seed 1), calibration = the
// simulator's truth, no drift between the calibration and the rest (one session):
// 0° and 2° accepted, 12° refused naming the angle and the axis. The fitted angle's
// error is the offsets' noise alone: σ_n/S/√N = 0.4 mV / 2.04 mV/g / √1001 ≈ 6 mm/s²
// per channel, ≈ 0.015° of tilt over 20 channels; 0.1° is > 6 of those σ.
TEST(RestAttitudeTest, TiltsOfZeroTwoAndTwelveDegrees) {
  for (double tilt : {0.0, 2.0, 12.0}) {
    sim::CampaignOptions options = ShortCampaign(1);
    options.truth.rest_tilt_deg = tilt;
    const RestCase rc = MakeRest(options);
    RestAttitudeFit fit;
    Warnings warnings;
    const Status st = CheckRestAttitude(rc.truth, rc.rest, rc.stats, kUp,
                                        RestAttitudeOptions(), &fit, &warnings);
    EXPECT_NEAR(fit.tilt_deg, tilt, 0.1) << fit.Summary();
    EXPECT_TRUE(warnings.empty()) << warnings.front().message;
    EXPECT_TRUE(fit.residual_consistent) << fit.Summary();
    std::printf("tilt %4.1f°: %s\n", tilt, fit.Summary().c_str());
    if (tilt < 5.0) {
      EXPECT_TRUE(st.ok()) << st.message();
      continue;
    }
    ASSERT_FALSE(st.ok());
    // The helmet turned +12° about x of {H} (sim/options.h rest_tilt_axis).
    EXPECT_NEAR(fit.tilt_axis.x(), 1.0, 1e-3) << fit.tilt_axis.transpose();
    EXPECT_EQ(
        st.message().rfind("rest.csv: the rest's offsets put the helmet 12.0° ± ", 0), 0u)
        << st.message();
    EXPECT_TRUE(Has(st.message(), "turned about [1.00, 0.00, 0.00] of {H}"))
        << st.message();
    EXPECT_TRUE(Has(st.message(), "gravity in {H} was [0.00, -0.21, -0.98]"))
        << st.message();
    EXPECT_TRUE(Has(st.message(), "--rest_gravity_in_helmet")) << st.message();
  }
}

// The smallest tilt it can detect, as reported, is what the simulator shows: with no
// drift (one session) T = (θ/σ_θ)² of the tilt's direction, so a tilt of 1.2 θ_min is
// refused about any horizontal axis, and one of 0.8 √(−2 ln α λ_min) (below the
// threshold even in the best-sensed direction) accepted about any.
TEST(RestAttitudeTest, ReportedDetectableTiltIsWhatIsRefused) {
  const RestCase flat = MakeRest(ShortCampaign(2));
  StatusOr<RestAttitudeFit> base =
      FitRestAttitude(flat.truth, flat.rest, flat.stats, kUp, RestAttitudeOptions());
  ASSERT_TRUE(base.ok()) << base.status().message();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(base->covariance_rad2);
  const double best_deg =
      std::sqrt(base->tilt_threshold * eig.eigenvalues()[0]) * 180.0 / M_PI;
  std::printf("detectable: ≥ %.2f° about the weakest axis, %.2f° about the best\n",
              base->detectable_deg, best_deg);
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(1, 1, 0),
        Eigen::Vector3d(1, -2, 0)}) {
    for (double factor : {1.2, 0.8}) {
      sim::CampaignOptions options = ShortCampaign(2);
      options.truth.rest_tilt_axis = axis;
      options.truth.rest_tilt_deg =
          factor > 1.0 ? factor * base->detectable_deg : factor * best_deg;
      const RestCase rc = MakeRest(options);
      const Status st = CheckRestAttitude(rc.truth, rc.rest, rc.stats, kUp,
                                          RestAttitudeOptions(), nullptr, nullptr);
      EXPECT_EQ(st.ok(), factor < 1.0)
          << "axis " << axis.transpose() << " tilt " << options.truth.rest_tilt_deg
          << ": " << st.message();
    }
  }
}

// The fitted tilt's σ is the spread the simulator draws, and the false-alarm rate is
// the stated level. 200 seeds, each a rest in its stated attitude whose offsets drifted
// by offset_drift_v = 1 mV (≈ 490 mm/s², one random-walk step: session 2 of the
// campaign) from the calibration's (session 1's, the truth), τ stated as that drift in
// mm/s² at the nominal sensitivity (channels' S within ±2 %: z² within ±4 %).
// - σ: the 2 tangent components of each fitted tilt, projected on the covariance's
//   eigenvectors (independent, σ = √λ), in the χ² band of tests/support/consistency.h
//   (400 z's, p = 1e-3), which ×3 and ÷3 both leave.
// - Rate: at α = 0.05, refusals over 200 rests ~ Binomial(200, 0.05), 10 ± 3.1; [2, 21]
//   holds 99.8 % of it. The residual test at the same α: the same bounds. At the default
//   α = 1e-4: none expected (0.02).
TEST(RestAttitudeTest, TiltSigmaIsHonestAndFalseAlarmsAtTheirLevel) {
  constexpr double kDriftV = 1e-3;
  const double tau_mm_s2 = kDriftV / 2.04e-6;  // sim TruthOptions::acc_sensitivity
  testing_util::ZStatistics z;
  int refused = 0, refused_default = 0, inconsistent = 0;
  RestAttitudeOptions options;
  options.offset_tolerance_mm_s2 = tau_mm_s2;
  options.false_alarm = 0.05;
  RestAttitudeOptions defaults;
  defaults.offset_tolerance_mm_s2 = tau_mm_s2;
  double mean_chi2_residual = 0.0;
  constexpr int kSeeds = 200;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    sim::CampaignOptions co = ShortCampaign(seed);
    co.sessions = 2;
    co.offset_drift_v = kDriftV;
    const RestCase rc = MakeRest(co, /*session=*/1);
    StatusOr<RestAttitudeFit> fit =
        FitRestAttitude(rc.truth, rc.rest, rc.stats, kUp, options);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    // Error of û against the truth u₀ in the tangent basis at û (|δ| = θ).
    const Eigen::Vector3d u = fit->fitted_gravity;
    const Eigen::Vector3d e = kUp - u.dot(kUp) * u;  // ≈ θ along the tangent
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(fit->covariance_rad2);
    const Eigen::Vector2d d(e.dot(fit->basis1), e.dot(fit->basis2));
    for (int k = 0; k < 2; ++k)
      z.Add(eig.eigenvectors().col(k).dot(d), std::sqrt(eig.eigenvalues()[k]));
    refused += fit->refused;
    inconsistent += !fit->residual_consistent;
    mean_chi2_residual += fit->chi2_residual / fit->dof / kSeeds;
    StatusOr<RestAttitudeFit> strict =
        FitRestAttitude(rc.truth, rc.rest, rc.stats, kUp, defaults);
    ASSERT_TRUE(strict.ok());
    refused_default += strict->refused;
  }
  std::printf(
      "tilt z: %s; refused %d of %d at α = 0.05, %d at 1e-4; residual inconsistent %d; "
      "mean residual χ²/dof %.3f\n",
      z.Text().c_str(), refused, kSeeds, refused_default, inconsistent,
      mean_chi2_residual);
  EXPECT_TRUE(z.InBand(1e-3)) << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << z.Text();
  EXPECT_GE(refused, 2);
  EXPECT_LE(refused, 21);
  EXPECT_GE(inconsistent, 2);
  EXPECT_LE(inconsistent, 21);
  EXPECT_EQ(refused_default, 0);
}

// τ from the calibration's sessions (refine's session_offsets): K = 4 days' offsets
// drawn about the helmet's, the rest's offsets a fifth day's. The pooled spread is τ
// (60 degrees of freedom: ±9 % 1-σ; 30 % is > 3σ) and the check takes it, not the
// tolerance.
TEST(RestAttitudeTest, TauFromTheCalibrationsSessions) {
  RestCase rc = MakeRest(ShortCampaign(4));
  const double tau = 2000.0;  // mm/s², 4× the default tolerance
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss;
  for (int k = 0; k < 4; ++k) {
    SessionOffsets s;
    s.session = "day_" + std::to_string(k + 1);
    for (const AccelerometerCalibration& a : rc.truth.accelerometers)
      s.channels.push_back(
          {a.channel, {a.offset + tau * a.sensitivity * gauss(rng), {}}});
    rc.truth.session_offsets.push_back(s);
  }
  for (const AccelerometerCalibration& a : rc.truth.accelerometers) {
    const double today = tau * a.sensitivity * gauss(rng);  // the rest's day
    for (double& v : rc.rest.MutableColumn(a.channel)) v += today;
  }
  StatusOr<RestAttitudeFit> fit =
      FitRestAttitude(rc.truth, rc.rest, rc.stats, kUp, RestAttitudeOptions());
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->sessions, 4);
  EXPECT_NEAR(fit->tau_mm_s2 / tau, 1.0, 0.3) << fit->Summary();
  EXPECT_TRUE(Has(fit->Summary(), "from the calibration's 4 sessions")) << fit->Summary();
  // A larger τ, a larger smallest-detectable tilt than the default tolerance gives.
  RestCase plain = MakeRest(ShortCampaign(4));
  StatusOr<RestAttitudeFit> fit0 =
      FitRestAttitude(plain.truth, plain.rest, plain.stats, kUp, RestAttitudeOptions());
  ASSERT_TRUE(fit0.ok());
  EXPECT_GT(fit->detectable_deg, 3.0 * fit0->detectable_deg);
}

// A swapped pair and a rescaled channel corrupt the offsets; the fit says the channels
// disagree (a warning naming them), with 1 g against τ = 500 mm/s² (≈ 20σ) for the
// swap of an x-axis and a z-axis channel, 0.5 g (≈ 10σ) for a gain 1.5 on a z-axis
// channel (a tilt cannot absorb it: it changes a z-axis channel's reading only to
// second order).
TEST(RestAttitudeTest, SwappedOrRescaledChannelIsAnInconsistentFit) {
  const RestCase rc = MakeRest(ShortCampaign(5));
  // The first channels whose axes are nearest x and z of {H}.
  std::string x, zc;
  for (const AccelerometerCalibration& a : rc.truth.accelerometers) {
    if (x.empty() && std::abs(a.axis.x()) > 0.95) x = a.channel;
    if (zc.empty() && std::abs(a.axis.z()) > 0.95) zc = a.channel;
  }
  ASSERT_FALSE(x.empty());
  ASSERT_FALSE(zc.empty());
  {
    Trial swapped = rc.rest;
    std::swap(swapped.MutableColumn(x), swapped.MutableColumn(zc));
    Warnings warnings;
    RestAttitudeFit fit;
    const Status st = CheckRestAttitude(rc.truth, swapped, rc.stats, kUp,
                                        RestAttitudeOptions(), &fit, &warnings);
    ASSERT_EQ(warnings.size(), 1u) << fit.Summary();
    EXPECT_TRUE(Has(warnings[0].message, "do not agree on one attitude"))
        << warnings[0].message;
    EXPECT_TRUE(Has(warnings[0].message, x) || Has(warnings[0].message, zc))
        << warnings[0].message;
    EXPECT_FALSE(fit.residual_consistent);
    std::printf("swapped %s, %s: %s (%s)\n", x.c_str(), zc.c_str(),
                warnings[0].message.c_str(), st.ok() ? "accepted" : st.message().c_str());
  }
  {
    Trial scaled = rc.rest;
    const AccelerometerCalibration* a = rc.truth.FindAccelerometer(zc);
    for (double& v : scaled.MutableColumn(zc)) v = a->offset + 1.5 * (v - a->offset);
    Warnings warnings;
    RestAttitudeFit fit;
    CheckRestAttitude(rc.truth, scaled, rc.stats, kUp, RestAttitudeOptions(), &fit,
                      &warnings);
    ASSERT_EQ(warnings.size(), 1u) << fit.Summary();
    EXPECT_EQ(fit.worst_channels.front(), zc) << warnings[0].message;
  }
}

// On files: kinematics refuses the 12° rest before anything is written and accepts the
// upright one, handing back the fit (what `shct kinematics` prints).
TEST(RestAttitudeTest, KinematicsFileRefusesTiltedRestAndWritesNothing) {
  const std::string dir =
      ::testing::TempDir() + "/kin_rest_attitude_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str()), 0);
  sim::CampaignOptions options = ShortCampaign(6);
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  const sim::SimulatedTrial dp =
      campaign->Simulate(campaign->FindTrial(0, "dp_verify.csv"));
  ASSERT_TRUE(WriteTrialCsv(dir + "/dp_verify.csv", dp.trial).ok());
  const RestCase up = MakeRest(options);
  options.truth.rest_tilt_deg = 12.0;
  const RestCase tilted = MakeRest(options);
  ASSERT_TRUE(WriteTrialCsv(dir + "/rest.csv", up.rest).ok());
  ASSERT_TRUE(WriteTrialCsv(dir + "/rest_tilted.csv", tilted.rest).ok());
  const std::string out = dir + "/K.csv";
  RestAttitudeFit fit;
  Status st = ComputeKinematicsFile(
      up.truth, dir + "/rest_tilted.csv", kUp, dir + "/dp_verify.csv", out, nullptr,
      nullptr, kDefaultMaxTimeJitter, RestCheckOptions(), KinematicsFileOptions(), &fit);
  ASSERT_FALSE(st.ok());
  EXPECT_TRUE(Has(st.message(), "rest_tilted.csv: the rest's offsets put the helmet 12."))
      << st.message();
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
  st = ComputeKinematicsFile(up.truth, dir + "/rest.csv", kUp, dir + "/dp_verify.csv",
                             out, nullptr, nullptr, kDefaultMaxTimeJitter,
                             RestCheckOptions(), KinematicsFileOptions(), &fit);
  EXPECT_TRUE(st.ok()) << st.message();
  EXPECT_LT(fit.tilt_deg, 0.1);
  EXPECT_GT(fit.detectable_deg, 0.0);
  // Stating the tilted rest's true attitude makes it acceptable.
  const Eigen::Vector3d stated =
      Eigen::AngleAxisd(-12.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()) * kUp;
  st = ComputeKinematicsFile(up.truth, dir + "/rest_tilted.csv", stated,
                             dir + "/dp_verify.csv", out, nullptr);
  EXPECT_TRUE(st.ok()) << st.message();
  std::system(("rm -rf " + dir).c_str());
}

}  // namespace
}  // namespace shct
