// Channels left out (--exclude_channels, health/channel_selection.h) and the kinematics
// of the remaining channels (kinematics/kinematics.h "Channels left out"), against the
// simulator's truth.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <string>
#include <vector>

#include "health/channel_selection.h"
#include "kinematics/kinematics.h"
#include "models/filters.h"
#include "sim/campaign.h"
#include "verify/verify.h"

namespace shct {
namespace {

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---- channel_selection --------------------------------------------------------------

HelmetDescription SmallHelmet() {
  HelmetDescription h;
  h.path = "helmet.yaml";
  h.accelerometers = {"acc_1", "acc_2", "acc_3", "acc_4"};
  h.gyroscopes = {"gyro_1", "gyro_2", "gyro_3"};
  h.sites = {{"s1", {"acc_1", "acc_2", "acc_3"}}, {"s2", {"acc_4"}}};
  return h;
}

TEST(ChannelSelectionTest, ParsesTheFlagAndRefusesEmptyOrRepeatedNames) {
  StatusOr<std::vector<std::string>> v = ParseChannelList("exclude_channels", "");
  ASSERT_TRUE(v.ok());
  EXPECT_TRUE(v->empty());
  v = ParseChannelList("exclude_channels", "acc_7,gyro_2");
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, (std::vector<std::string>{"acc_7", "gyro_2"}));
  for (const char* bad : {"acc_7,,gyro_2", ",acc_7", "acc_7,", "acc_7,acc_7"}) {
    v = ParseChannelList("exclude_channels", bad);
    ASSERT_FALSE(v.ok()) << bad;
    EXPECT_TRUE(Has(v.status().message(), std::string("--exclude_channels=") + bad))
        << v.status().message();
  }
}

TEST(ChannelSelectionTest, DropsChannelsFromTheHelmetAndKeepsTheirSites) {
  HelmetDescription h = SmallHelmet();
  ASSERT_TRUE(ExcludeChannels({"acc_4", "gyro_2", "acc_1"}, &h).ok());
  EXPECT_EQ(h.accelerometers, (std::vector<std::string>{"acc_2", "acc_3"}));
  EXPECT_EQ(h.gyroscopes, (std::vector<std::string>{"gyro_1", "gyro_3"}));
  ASSERT_EQ(h.sites.size(), 2u);  // s2's wand trial still gives a position
  EXPECT_EQ(h.sites[0].channels, (std::vector<std::string>{"acc_2", "acc_3"}));
  EXPECT_TRUE(h.sites[1].channels.empty());
  EXPECT_EQ(h.excluded_channels, (std::vector<std::string>{"acc_4", "gyro_2", "acc_1"}));
  // Excluding again is harmless; an unknown name is refused, naming it and the helmet's
  // channels.
  EXPECT_TRUE(ExcludeChannels({"acc_4"}, &h).ok());
  const Status st = ExcludeChannels({"acc_99"}, &h);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.message().rfind("helmet.yaml: cannot exclude channel 'acc_99'", 0), 0u)
      << st.message();
  EXPECT_TRUE(Has(st.message(), "its channels: acc_2, acc_3, gyro_1, gyro_3"))
      << st.message();
}

TEST(ChannelSelectionTest, DropsAChannelFromACalibrationWithItsOffsetsAndCovariance) {
  Calibration c;
  for (const char* ch : {"acc_1", "acc_2"}) {
    AccelerometerCalibration a;
    a.channel = ch;
    c.accelerometers.push_back(a);
  }
  GyroscopeCalibration g;
  g.channel = "gyro_1";
  c.gyroscopes.push_back(g);
  c.session_offsets = {{"day1", {{"acc_1", {}}, {"acc_2", {}}, {"gyro_1", {}}}},
                       {"day2", {{"acc_2", {}}}}};
  // A refined calibration's covariance (refine/refine.cc): per-channel blocks and the
  // joint matrix of every channel's parameters.
  c.covariance = nlohmann::ordered_json::parse(R"({
    "channels": {"acc_1": {"parameters": ["S"], "matrix": [[1]]},
                 "acc_2": {"parameters": ["S"], "matrix": [[2]]}},
    "joint": {"parameters": ["acc_1.S", "acc_2.S", "acc_2.O"],
              "matrix": [[1, 0.1, 0.2], [0.1, 2, 0.3], [0.2, 0.3, 3]]}})");
  ASSERT_TRUE(ExcludeChannels({"acc_2"}, &c, "C.json").ok());
  ASSERT_EQ(c.accelerometers.size(), 1u);
  EXPECT_EQ(c.accelerometers[0].channel, "acc_1");
  ASSERT_EQ(c.session_offsets.size(), 1u);  // day2 held only acc_2
  EXPECT_EQ(c.session_offsets[0].channels.size(), 2u);
  EXPECT_FALSE(c.covariance["channels"].contains("acc_2"));
  EXPECT_EQ(c.covariance["joint"]["parameters"], nlohmann::ordered_json({"acc_1.S"}));
  EXPECT_EQ(c.covariance["joint"]["matrix"], nlohmann::ordered_json::parse("[[1]]"));
  EXPECT_EQ(ExcludedChannels(c), (std::vector<std::string>{"acc_2"}));
  // A channel the calibration already excludes is accepted; an unknown one is refused.
  EXPECT_TRUE(ExcludeChannels({"acc_2"}, &c, "C.json").ok());
  const Status st = ExcludeChannels({"acc_3"}, &c, "C.json");
  ASSERT_FALSE(st.ok());
  EXPECT_TRUE(Has(st.message(), "C.json: cannot exclude channel 'acc_3'"))
      << st.message();
  EXPECT_TRUE(Has(st.message(), "acc_1, gyro_1")) << st.message();
}

// ---- rank of the remaining channels -------------------------------------------------

// Five triaxial sites (x, y, z elements): four in the plane z = 0 and one above it, and
// three gyros. M has rank 12 only thanks to the site above the plane: without its x
// element nothing senses W₁₃ (every other position has r_z = 0), rank 11.
Calibration PlanarHelmetWithOneSiteAbove() {
  using V = Eigen::Vector3d;
  const std::vector<V> sites = {V(100, 0, 0), V(0, 100, 0), V(-100, 0, 0), V(0, -100, 0),
                                V(0, 0, 100)};
  Calibration c;
  int k = 0;
  for (const V& r : sites) {
    for (int axis = 0; axis < 3; ++axis) {
      AccelerometerCalibration a;
      a.channel = "acc_" + std::to_string(++k);
      a.sensitivity = 2e-6;
      a.axis = V::Unit(axis);
      a.position_mm = r;
      c.accelerometers.push_back(a);
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    GyroscopeCalibration g;
    g.channel = "gyro_" + std::to_string(axis + 1);
    g.sensitivity = 0.076;
    g.axis = V::Unit(axis);
    c.gyroscopes.push_back(g);
  }
  return c;
}

Trial StillTrial(const Calibration& c, size_t frames) {
  Trial t;
  t.path = "rest.csv";
  std::vector<double> time(frames);
  for (size_t f = 0; f < frames; ++f) time[f] = 1e-3 * f;
  t.SetColumn("t", time);
  for (const auto& a : c.accelerometers)
    t.SetColumn(a.channel, std::vector<double>(frames, 2.5));
  for (const auto& g : c.gyroscopes)
    t.SetColumn(g.channel, std::vector<double>(frames, 2.5));
  t.sample_rate_hz = 1000.0;
  return t;
}

TEST(KinematicsExclusionTest, RefusesWhenTheRemainingChannelsLoseRank) {
  const Calibration c = PlanarHelmetWithOneSiteAbove();
  const Trial rest = StillTrial(c, 200);
  // All 15: rank 12.
  ASSERT_TRUE(HelmetKinematics::Create(c, rest).ok());
  // Without acc_13 (x element of the site above the plane): 14 channels, rank 11. The
  // reason names what was excluded, how many remain and the combination not seen.
  StatusOr<ExclusionNoiseGrowth> g = PredictExclusionNoiseGrowth(c, {"acc_13"}, rest);
  ASSERT_FALSE(g.ok());
  const std::string& m = g.status().message();
  EXPECT_TRUE(Has(m, "without acc_13, 14 of 15 accelerometers")) << m;
  EXPECT_TRUE(Has(m, "rank 12")) << m;
  EXPECT_TRUE(Has(m, "W13")) << m;
  // Too few accelerometers, and too few gyros.
  g = PredictExclusionNoiseGrowth(c, {"acc_1", "acc_2", "acc_3", "acc_4"}, rest);
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(Has(g.status().message(), "11 of 15 accelerometers"))
      << g.status().message();
  g = PredictExclusionNoiseGrowth(c, {"gyro_2"}, rest);
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(Has(g.status().message(), "2 of 3 gyroscopes")) << g.status().message();
  EXPECT_TRUE(Has(g.status().message(), "rank 3")) << g.status().message();
  // Without acc_1 (a site in the plane, the others still span it): fine. The rest is
  // noise-free, so a common σ is assumed and only the ratios mean something: they are
  // ≥ 1 (fewer channels never lower the least-squares noise) and finite.
  g = PredictExclusionNoiseGrowth(c, {"acc_1"}, rest);
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_TRUE(g->assumed_sigma);
  for (int a = 0; a < 3; ++a) {
    EXPECT_GE(g->remaining.a_mm_s2[a], g->all.a_mm_s2[a] * (1 - 1e-12));
    EXPECT_GE(g->remaining.wdot_rad_s2[a], g->all.wdot_rad_s2[a] * (1 - 1e-12));
    EXPECT_TRUE(std::isfinite(g->remaining.a_mm_s2[a] / g->all.a_mm_s2[a]));
  }
  EXPECT_TRUE(Has(g->Format(), "ratio")) << g->Format();
}

// ---- one broken accelerometer on the simulated campaign -----------------------------

KinematicsSeries HelmetSeries(const HelmetKinematics& kin, const Trial& trial) {
  std::vector<const std::vector<double>*> acc, gyro;
  for (const std::string& ch : kin.accelerometer_channels())
    acc.push_back(&trial.Column(ch));
  for (const std::string& ch : kin.gyroscope_channels())
    gyro.push_back(&trial.Column(ch));
  std::vector<double> va(acc.size()), vg(gyro.size());
  KinematicsSeries out(trial.frames());
  for (size_t f = 0; f < trial.frames(); ++f) {
    for (size_t i = 0; i < acc.size(); ++i) va[i] = (*acc[i])[f];
    for (size_t j = 0; j < gyro.size(); ++j) vg[j] = (*gyro[j])[f];
    out[f] = kin.Apply(trial.Column("t")[f], va.data(), vg.data());
  }
  return out;
}

// Fraction of white noise's rms that Verify's zero-phase low-pass lets through:
// sqrt(∫₀^{f_s/2} |H(f)|⁴ df / (f_s/2)) (|H|² per pass, two passes).
double NoiseFraction(const VerifyOptions& o, double rate_hz) {
  const ButterworthLowPass lp(o.filter_order, o.cutoff_hz, rate_hz);
  const double df = 0.01;
  double sum = 0.0;
  for (double f = 0.5 * df; f < 0.5 * rate_hz; f += df)
    sum += std::norm(lp.Response(f)) * std::norm(lp.Response(f)) * df;
  return std::sqrt(sum / (0.5 * rate_hz));
}

// Per-frame 1-σ of ω̇ (rows 0–2) and a₀ − g (rows 3–5) of the estimator P for channel
// noise σ: the row norms of A P and of P's last three rows, times σ — written out here
// from SPEC eq. 25–26, independently of the library's PredictKinematicsNoise.
Eigen::Matrix<double, 6, 1> RowNoise(const Eigen::MatrixXd& P, double sigma) {
  Eigen::Matrix<double, 6, 1> r;
  r[0] = 0.5 * (P.row(7) - P.row(5)).norm();
  r[1] = 0.5 * (P.row(2) - P.row(6)).norm();
  r[2] = 0.5 * (P.row(3) - P.row(1)).norm();
  for (int a = 0; a < 3; ++a) r[3 + a] = P.row(9 + a).norm();
  return r * sigma;
}

// Without acc_7 (one broken accelerometer of the default 20) the kinematics still run,
// and their errors against the simulator's truth grow as predicted.
//
// Tolerances. The helmet's error is noise only (true calibration): per axis, the
// per-frame σ through Verify's 5 Hz filter (fraction F ≈ 0.1) plus the rest offsets'
// error (a constant of variance σ²/n_rest through the same rows): σ·|row|·√(F² + 1/n).
// With ≈ 2·B·T ≈ 90 independent filtered samples (B ≈ 5 Hz, T = 9 s compared) an rms
// scatters by ±7.5 % (1σ) and the offset term is one draw per axis, so each measured
// rms is checked within [0.6, 1.5] of its prediction (as tests/kinematics/
// kinematics_end_to_end_test.cc, with its margins). The difference of the two
// estimates is itself noise through P_without − P_all (P_without with a zero column for
// acc_7), so it is checked the same way: this pins the growth itself, even where it is
// a few % (two estimates of the same frames share most of their noise).
TEST(KinematicsExclusionTest, OneBrokenAccelerometerLessGrowsTheErrorsAsPredicted) {
  sim::CampaignOptions options;
  options.duration_scale = 0.05;      // rest 1 s (its floor)
  options.truth.dp_verify_s = 200.0;  // × 0.05 = 10 s, 9 s compared
  StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
  ASSERT_TRUE(campaign.ok()) << campaign.status().message();
  const sim::SimulatedTrial rest = campaign->Simulate(campaign->FindTrial(0, "rest.csv"));
  const sim::SimulatedTrial dp =
      campaign->Simulate(campaign->FindTrial(0, "dp_verify.csv"));
  const Calibration truth = campaign->TrueCalibration();
  const std::string broken = "acc_7";

  Calibration without = truth;
  ASSERT_TRUE(ExcludeChannels({broken}, &without, "truth.json").ok());
  StatusOr<HelmetKinematics> all = HelmetKinematics::Create(truth, rest.trial);
  StatusOr<HelmetKinematics> rem = HelmetKinematics::Create(without, rest.trial);
  ASSERT_TRUE(all.ok() && rem.ok());
  ASSERT_EQ(rem->accelerometer_channels().size(), 19u);

  // The library's prediction (σ measured on the rest trial) against the rows of P with
  // the simulator's true σ (white noise plus the ADC's q/√12). σ_n of 1000 rest frames
  // has a relative 1-σ error of ½√(3/1000) ≈ 2.7 % per channel (health/rest_check.h's
  // ρ̂), averaged over ≈ 20 channels per output: 5 % is ≥ 5σ; the ratios share it.
  StatusOr<ExclusionNoiseGrowth> growth =
      PredictExclusionNoiseGrowth(truth, {broken}, rest.trial);
  ASSERT_TRUE(growth.ok()) << growth.status().message();
  std::printf("%s", growth->Format().c_str());
  const double q = options.noise.AdcStepV() / std::sqrt(12.0);
  const double sa = std::hypot(options.noise.acc_noise_v, q);
  const int k = 6;  // acc_7's column in the calibration's order
  ASSERT_EQ(truth.accelerometers[k].channel, broken);
  Eigen::MatrixXd p_rem_padded(kKinematicsUnknowns, 20);
  p_rem_padded << rem->P().leftCols(k), Eigen::VectorXd::Zero(kKinematicsUnknowns),
      rem->P().rightCols(20 - k - 1);
  const Eigen::Matrix<double, 6, 1> n_all = RowNoise(all->P(), sa);
  const Eigen::Matrix<double, 6, 1> n_rem = RowNoise(rem->P(), sa);
  const Eigen::Matrix<double, 6, 1> n_diff = RowNoise(p_rem_padded - all->P(), sa);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(growth->all.wdot_rad_s2[a], n_all[a], 0.05 * n_all[a]) << a;
    EXPECT_NEAR(growth->all.a_mm_s2[a], n_all[3 + a], 0.05 * n_all[3 + a]) << a;
    EXPECT_NEAR(growth->remaining.wdot_rad_s2[a], n_rem[a], 0.05 * n_rem[a]) << a;
    EXPECT_NEAR(growth->remaining.a_mm_s2[a], n_rem[3 + a], 0.05 * n_rem[3 + a]) << a;
    EXPECT_NEAR(growth->remaining.wdot_rad_s2[a] / growth->all.wdot_rad_s2[a],
                n_rem[a] / n_all[a], 0.01 * n_rem[a] / n_all[a])
        << a;
    EXPECT_NEAR(growth->remaining.w_rad_s[a], growth->all.w_rad_s[a],
                1e-15);  // no gyro out
  }

  // Errors against the truth, and the difference of the two estimates.
  const VerifyOptions verify;
  const double fraction = NoiseFraction(verify, 1000.0);
  const double scale =
      std::sqrt(fraction * fraction + 1.0 / static_cast<double>(rest.trial.frames()));
  const KinematicsSeries k_all = HelmetSeries(*all, dp.trial);
  const KinematicsSeries k_rem = HelmetSeries(*rem, dp.trial);
  VerificationResult ref;
  StatusOr<VerificationResult> e_all = Verify(k_all, dp.truth_kinematics, verify, &ref);
  StatusOr<VerificationResult> e_rem =
      Verify(k_rem, dp.truth_kinematics, verify, nullptr);
  StatusOr<VerificationResult> e_diff = Verify(k_rem, k_all, verify, nullptr);
  ASSERT_TRUE(e_all.ok() && e_rem.ok() && e_diff.ok());
  std::printf("[ all 20 accelerometers vs truth ]\n%s",
              FormatVerification(*e_all, &ref).c_str());
  std::printf("[ without %s vs truth ]\n%s", broken.c_str(),
              FormatVerification(*e_rem, &ref).c_str());
  std::printf(
      "rms error |wdot| %.4g -> %.4g rad/s² (x%.3f), |a0 - g| %.4g -> %.4g mm/s² "
      "(x%.3f)\n",
      e_all->wdot_norm, e_rem->wdot_norm, e_rem->wdot_norm / e_all->wdot_norm,
      e_all->a_norm, e_rem->a_norm, e_rem->a_norm / e_all->a_norm);
  const auto within = [](double measured, double predicted, const char* what, int a) {
    EXPECT_GT(measured, 0.6 * predicted) << what << " axis " << a;
    EXPECT_LT(measured, 1.5 * predicted) << what << " axis " << a;
  };
  for (int a = 0; a < 3; ++a) {
    std::printf(
        "axis %d: wdot %.3g (pred %.3g) -> %.3g (pred %.3g), diff %.3g (pred %.3g); a "
        "%.3g (pred %.3g) -> %.3g (pred %.3g), diff %.3g (pred %.3g)\n",
        a, e_all->wdot_xyz[a], n_all[a] * scale, e_rem->wdot_xyz[a], n_rem[a] * scale,
        e_diff->wdot_xyz[a], n_diff[a] * scale, e_all->a_xyz[a], n_all[3 + a] * scale,
        e_rem->a_xyz[a], n_rem[3 + a] * scale, e_diff->a_xyz[a], n_diff[3 + a] * scale);
    within(e_all->wdot_xyz[a], n_all[a] * scale, "wdot, all", a);
    within(e_rem->wdot_xyz[a], n_rem[a] * scale, "wdot, without", a);
    within(e_diff->wdot_xyz[a], n_diff[a] * scale, "wdot, difference", a);
    within(e_all->a_xyz[a], n_all[3 + a] * scale, "a, all", a);
    within(e_rem->a_xyz[a], n_rem[3 + a] * scale, "a, without", a);
    within(e_diff->a_xyz[a], n_diff[3 + a] * scale, "a, difference", a);
  }
}

}  // namespace
}  // namespace shct
