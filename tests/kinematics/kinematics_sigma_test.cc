// Per-frame σ (kinematics_ml.h "Per-frame uncertainty"), the point move and the
// Monte Carlo draws, against the simulator: an impact-like motion of the simulator's
// helmet simulated noise-free (sim/), then per realisation white noise added here and
// a calibration drawn here from a stated covariance; the spread of the errors against
// the simulator's truth is compared with the predicted σ.
#include <glog/logging.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "kinematics/kinematics_ml.h"
#include "models/geometry.h"
#include "sim/campaign.h"
#include "sim/motions.h"
#include "sim/trial_simulation.h"
#include "tests/support/consistency.h"

namespace shct {
namespace {

constexpr double kRateHz = 20000.0;                          // impact sampling
constexpr double kAccNoiseV = 0.4e-3, kGyroNoiseV = 0.3e-3;  // sim defaults
// The stated calibration uncertainty (1-σ): sensitivities 1 %, accelerometer axes 0.5°,
// positions 1 mm per coordinate, gyro axes 0.3° — a calibration of typical quality,
// large enough that its part of σ is comparable to the noise part in the impact.
constexpr double kRelS = 0.01, kAccAxisDeg = 0.5, kPosMm = 1.0, kGyroAxisDeg = 0.3;

// Impact-like motion (a short pulse, like a helmet struck): rotation by
// Θ·SmoothStep((t − t0)/T) about a tilted axis and a translation by D·SmoothStep along
// another, T = 15 ms: |ω| peaks at 35/16·Θ/T ≈ 15 rad/s, |ω̇| at ≈ 7.5·Θ/T² ≈ 3.4
// krad/s², |a₀| at ≈ 7.5·D/T² ≈ 40 g — every channel stays within the ADC's 0–5 V.
sim::PoseFunction ImpactPose() {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, -0.4).normalized();
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -0.5, 0.3).normalized();
  const double t0 = 0.002, T = 0.015, theta = 0.103, D = 11.8;
  return [=](double t) {
    const double s = sim::SmoothStep((t - t0) / T);
    RigidTransform x;
    x.R = Eigen::AngleAxisd(theta * s, axis).toRotationMatrix();
    x.t = Eigen::Vector3d(0, 0, 1500) + D * s * dir;
    return x;
  };
}

struct ImpactSetup {
  Calibration truth;
  sim::SimulatedTrial rest, impact;  // noise-free
};

const ImpactSetup& Simulated() {
  static const ImpactSetup s = [] {
    sim::CampaignOptions options;
    StatusOr<sim::Campaign> campaign = sim::Campaign::Create(options);
    CHECK(campaign.ok());
    sim::SensorSetup setup;
    setup.helmet = &campaign->helmet();
    setup.offsets = campaign->session_offsets()[0];
    setup.gravity_mm_s2 = options.truth.gravity_mm_s2;
    // The pulse's time scale is 15 ms: h = 0.1 ms keeps the 5-point stencils'
    // truncation (h⁴ f⁽⁶⁾/90, f⁽⁶⁾ ≲ ρ (2π/T)⁶ ≈ 100 mm·(420/s)⁶) below 0.1 mm/s².
    setup.diff_step_s = 1e-4;
    sim::NoiseOptions none = sim::NoiseOptions::NoiseFree();
    none.adc_bits = 0;
    ImpactSetup out;
    out.truth = campaign->TrueCalibration();
    sim::TrialPlan rest;
    rest.rate_hz = kRateHz;
    rest.frames = 1000;  // 50 ms at 20 kHz: σ measured to ±2.2 % per channel
    rest.world_from_helmet = sim::StillPose(RigidTransform());
    out.rest = sim::SimulateTrial(rest, setup, none, 1);
    sim::TrialPlan impact;
    impact.rate_hz = kRateHz;
    impact.frames = 400;  // 20 ms
    impact.world_from_helmet = ImpactPose();
    out.impact = sim::SimulateTrial(impact, setup, none, 2);
    return out;
  }();
  return s;
}

// The stated covariance as the calibration's JSON blocks (SPEC §5.4,
// "shct-covariance/1", refine's per-channel order).
Calibration WithCovariance(Calibration c) {
  nlohmann::ordered_json channels = nlohmann::ordered_json::object();
  const auto block = [](const Eigen::MatrixXd& m, const std::vector<std::string>& names) {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (int a = 0; a < m.rows(); ++a) {
      nlohmann::ordered_json row = nlohmann::ordered_json::array();
      for (int b = 0; b < m.cols(); ++b) row.push_back(m(a, b));
      rows.push_back(row);
    }
    return nlohmann::ordered_json{{"parameters", names}, {"matrix", rows}};
  };
  const auto axis_cov = [](const Eigen::Vector3d& n, double deg) {
    const double s = deg * M_PI / 180.0;
    return Eigen::Matrix3d(0.5 * s * s *
                           (Eigen::Matrix3d::Identity() - n * n.transpose()));
  };
  for (const AccelerometerCalibration& a : c.accelerometers) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(8, 8);
    m(0, 0) = std::pow(kRelS * a.sensitivity, 2);
    m.block<3, 3>(1, 1) = axis_cov(a.axis.normalized(), kAccAxisDeg);
    m.block<3, 3>(4, 4) = kPosMm * kPosMm * Eigen::Matrix3d::Identity();
    m(7, 7) = 1e-6;  // the offset: not used (re-measured on the rest trial)
    channels[a.channel] =
        block(m, {"S", "n_x", "n_y", "n_z", "r_x", "r_y", "r_z", "O_1"});
  }
  for (const GyroscopeCalibration& g : c.gyroscopes) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(4, 4);
    m(0, 0) = std::pow(kRelS * g.sensitivity, 2);
    m.block<3, 3>(1, 1) = axis_cov(g.axis.normalized(), kGyroAxisDeg);
    channels[g.channel] = block(m, {"S", "n_x", "n_y", "n_z"});
  }
  c.covariance = {{"format", "shct-covariance/1"}, {"channels", channels}};
  return c;
}

// A calibration drawn from the stated covariance about the truth (this test's own
// draw: S·(1 + kRelS z), the axis tilted by a tangent Gaussian of kAxisDeg rms angle,
// positions + N(0, kPosMm²)), carrying the stated covariance.
Calibration DrawCalibration(const Calibration& truth, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  const auto tilt = [&](const Eigen::Vector3d& axis, double deg) {
    const Eigen::Vector3d n = axis.normalized();
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const double s = deg * M_PI / 180.0 / std::sqrt(2.0);
    return Eigen::Vector3d((n + s * z(rng) * t1 + s * z(rng) * t2).normalized());
  };
  Calibration c = truth;
  for (AccelerometerCalibration& a : c.accelerometers) {
    a.sensitivity *= 1.0 + kRelS * z(rng);
    a.axis = tilt(a.axis, kAccAxisDeg);
    for (int k = 0; k < 3; ++k) a.position_mm[k] += kPosMm * z(rng);
  }
  for (GyroscopeCalibration& g : c.gyroscopes) {
    g.sensitivity *= 1.0 + kRelS * z(rng);
    g.axis = tilt(g.axis, kGyroAxisDeg);
  }
  return WithCovariance(c);
}

// The trial's sensor columns + white noise (the simulator's default σ).
Trial Noisy(const Trial& clean, const Calibration& c, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  Trial t = clean;
  for (const AccelerometerCalibration& a : c.accelerometers)
    for (double& v : t.MutableColumn(a.channel)) v += kAccNoiseV * z(rng);
  for (const GyroscopeCalibration& g : c.gyroscopes)
    for (double& v : t.MutableColumn(g.channel)) v += kGyroNoiseV * z(rng);
  return t;
}

// Runs `est` over `trial`; per frame the sample (moved to `point` if any) and σ².
void RunSeries(const KinematicsEstimator& est,
               const Trial& trial,
               const std::optional<Eigen::Vector3d>& point,
               std::vector<KinematicsVector>* x,
               std::vector<KinematicsVector>* var) {
  const auto& ac = est.pinv().accelerometer_channels();
  const auto& gc = est.pinv().gyroscope_channels();
  std::vector<double> va(ac.size()), vg(gc.size());
  KinematicsWorkspace ws;
  KinematicsLinearisation lin;
  x->clear();
  var->clear();
  for (size_t f = 0; f < trial.frames(); ++f) {
    for (size_t i = 0; i < ac.size(); ++i) va[i] = trial.Column(ac[i])[f];
    for (size_t j = 0; j < gc.size(); ++j) vg[j] = trial.Column(gc[j])[f];
    KinematicsSample s = est.Apply(trial.Column("t")[f], va.data(), vg.data(), &ws, &lin);
    var->push_back(est.Sigma(s, lin, point).cwiseAbs2());
    if (point) s = MoveToPoint(s, *point);
    x->push_back(ToVector(s));
  }
}

// The truth at `point` (mm, {H}): the world acceleration of the point R(t) p + o(t),
// differentiated here by the 5-point second-difference stencil (h = 0.1 ms, as the
// simulator's; no a₀ + W p formula), minus g, in {H}.
KinematicsVector TruthAt(const sim::SimulatedTrial& s,
                         size_t f,
                         const std::optional<Eigen::Vector3d>& point,
                         double g0) {
  const KinematicsSample& k = s.truth_kinematics[f];
  KinematicsVector x = ToVector(k);
  if (!point) return x;
  const sim::PoseFunction pose = ImpactPose();
  const double t = k.t, h = 1e-4;
  const auto p = [&](double dt) { return Eigen::Vector3d(pose(t + dt) * *point); };
  const Eigen::Vector3d acc =
      (-p(-2 * h) + 16 * p(-h) - 30 * p(0) + 16 * p(h) - p(2 * h)) / (12 * h * h);
  x.segment<3>(3) = pose(t).R.transpose() * (acc - Eigen::Vector3d(0, 0, -g0));
  return x;
}

// Frames compared: before the pulse (noise only), the rising edge, the peak of |ω̇|,
// the peak of |ω| and the decay (the calibration part grows with the motion).
const std::vector<size_t> kFrames = {20, 90, 140, 190, 300};

struct Case {
  KinematicsMethod method;
  std::optional<Eigen::Vector3d> point;
  const char* name;
};

// The σ columns' prediction against the Monte Carlo spread of the errors against the
// truth: 1000 realisations of noise (trial and rest) and calibration, so the sample σ
// is within ±2.2 % (1σ, 1/√(2·1000)) of the true spread; within 10 % is 4.5σ.
TEST(KinematicsSigmaTest, PredictedSigmaMatchesMonteCarloSpread) {
  const ImpactSetup& s = Simulated();
  const int kRealisations = 1000;
  const std::vector<Case> cases = {
      {KinematicsMethod::kPinv, std::nullopt, "pinv"},
      {KinematicsMethod::kMl, std::nullopt, "ml"},
      {KinematicsMethod::kMl, Eigen::Vector3d(10, -5, -70), "ml at (10,-5,-70) mm"}};
  std::mt19937_64 rng(2026);
  // Per case, frame, axis: Σ error², Σ predicted σ².
  std::vector<std::vector<KinematicsVector>> err2(
      cases.size(),
      std::vector<KinematicsVector>(kFrames.size(), KinematicsVector::Zero()));
  auto pred2 = err2;
  for (int r = 0; r < kRealisations; ++r) {
    const Calibration c = DrawCalibration(s.truth, rng);
    const Trial rest = Noisy(s.rest.trial, c, rng);
    const Trial trial = Noisy(s.impact.trial, c, rng);
    for (size_t k = 0; k < cases.size(); ++k) {
      KinematicsEstimatorOptions o;
      o.method = cases[k].method;
      StatusOr<KinematicsEstimator> est =
          KinematicsEstimator::Create(c, rest, {0, 0, -1}, o);
      ASSERT_TRUE(est.ok()) << est.status().message();
      std::vector<KinematicsVector> x, var;
      RunSeries(*est, trial, cases[k].point, &x, &var);
      for (size_t i = 0; i < kFrames.size(); ++i) {
        const size_t f = kFrames[i];
        err2[k][i] += (x[f] - TruthAt(s.impact, f, cases[k].point, s.truth.gravity_mm_s2))
                          .cwiseAbs2();
        pred2[k][i] += var[f];
      }
    }
  }
  for (size_t k = 0; k < cases.size(); ++k) {
    for (size_t i = 0; i < kFrames.size(); ++i) {
      const KinematicsVector spread = (err2[k][i] / kRealisations).cwiseSqrt();
      const KinematicsVector predicted = (pred2[k][i] / kRealisations).cwiseSqrt();
      const KinematicsVector ratio = spread.cwiseQuotient(predicted);
      std::printf("%-22s frame %3zu: spread/predicted %s\n", cases[k].name, kFrames[i],
                  [&] {
                    std::string out;
                    char b[16];
                    for (int a = 0; a < 9; ++a) {
                      std::snprintf(b, sizeof b, " %.3f", ratio[a]);
                      out += b;
                    }
                    return out;
                  }()
                      .c_str());
      for (int a = 0; a < kKinematicsOutputs; ++a)
        EXPECT_NEAR(ratio[a], 1.0, 0.10)
            << cases[k].name << " frame " << kFrames[i] << " axis " << a;
    }
  }
}

// KinematicsPerturbation's draws spread about the nominal series as Sigma predicts
// (500 draws: ±3.2 % 1σ; 10 % is 3.2σ), and the calibration part is common to the
// frames of a draw: the errors of two frames close in time are correlated.
TEST(KinematicsSigmaTest, PerturbationDrawsSpreadAsPredicted) {
  const ImpactSetup& s = Simulated();
  std::mt19937_64 rng(77);
  const Calibration c = WithCovariance(s.truth);
  const Trial rest = Noisy(s.rest.trial, c, rng);
  const Trial trial = Noisy(s.impact.trial, c, rng);
  const std::optional<Eigen::Vector3d> point = Eigen::Vector3d(0, 0, -60);
  StatusOr<KinematicsPerturbation> p =
      KinematicsPerturbation::Create(c, rest, {0, 0, -1}, KinematicsMethod::kMl, point);
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_TRUE(p->CheckTrial(trial).ok());
  const KinematicsSeries nominal = p->Nominal(trial);
  std::vector<KinematicsVector> x, var;
  RunSeries(p->estimator(), trial, point, &x, &var);
  for (size_t f = 0; f < x.size(); ++f)
    ASSERT_LT((ToVector(nominal[f]) - x[f]).norm(), 1e-9 * x[f].norm());
  const int kDraws = 500;
  std::vector<KinematicsVector> ss(kFrames.size(), KinematicsVector::Zero());
  double cross = 0.0, a2 = 0.0, b2 = 0.0;  // a_x at the |ω̇| peak and 1 ms later
  for (int d = 0; d < kDraws; ++d) {
    const KinematicsSeries draw = p->Draw(trial, rng);
    ASSERT_EQ(draw.size(), nominal.size());
    for (size_t i = 0; i < kFrames.size(); ++i) {
      const size_t f = kFrames[i];
      ss[i] += (ToVector(draw[f]) - ToVector(nominal[f])).cwiseAbs2();
    }
    const double ea = draw[140].a.x() - nominal[140].a.x();
    const double eb = draw[160].a.x() - nominal[160].a.x();
    cross += ea * eb;
    a2 += ea * ea;
    b2 += eb * eb;
  }
  for (size_t i = 0; i < kFrames.size(); ++i) {
    const KinematicsVector ratio =
        (ss[i] / kDraws).cwiseSqrt().cwiseQuotient(var[kFrames[i]].cwiseSqrt());
    for (int a = 0; a < kKinematicsOutputs; ++a)
      EXPECT_NEAR(ratio[a], 1.0, 0.10) << "frame " << kFrames[i] << " axis " << a;
  }
  // White noise alone would give a correlation of 0 ± 0.045 (1/√500); the calibration
  // part (a sensitivity or axis error scales the whole pulse) makes it large.
  const double corr = cross / std::sqrt(a2 * b2);
  std::printf("correlation of a_x errors 1 ms apart at the peak: %.2f\n", corr);
  EXPECT_GT(corr, 0.5);
}

// ---- Cross-channel modes (issue 18; core/calibration.h CalibrationMode) ----

// The stated covariance with half of each position's and gyro axis' variance moved into
// modes common to all channels: a shift of every position by √½ kPosMm along y, and a
// turn of the whole sensor array by √½ kGyroAxisDeg about z (every gyro's and
// accelerometer's axis and every position rotated together) — what a rig's length and
// mount errors do. The std then holds the total (block + modes), as the writers do.
Calibration WithModes(Calibration c) {
  c = WithCovariance(c);
  const double half = std::sqrt(0.5);
  const double turn = half * kGyroAxisDeg * M_PI / 180.0;
  CalibrationMode shift{"shift y", "rig_geometry", {}},
      rotation{"turn z", "rig_geometry", {}};
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  for (AccelerometerCalibration& a : c.accelerometers) {
    ChannelModeDelta d;
    d.position_mm = Eigen::Vector3d(0, half * kPosMm, 0);
    shift.channels.emplace_back(a.channel, d);
    ChannelModeDelta r;
    r.axis = turn * z.cross(a.axis.normalized());
    r.position_mm = turn * z.cross(a.position_mm);
    rotation.channels.emplace_back(a.channel, r);
    nlohmann::ordered_json& m = c.covariance["channels"][a.channel]["matrix"];
    m[5][5] = m[5][5].get<double>() * 0.5;  // r_y: the other half is the shift
  }
  for (GyroscopeCalibration& g : c.gyroscopes) {
    ChannelModeDelta r;
    r.axis = turn * z.cross(g.axis.normalized());
    rotation.channels.emplace_back(g.channel, r);
  }
  c.modes = {shift, rotation};
  return c;
}

TEST(KinematicsSigmaTest, PerturbationDrawsTheModesOnceForAllChannels) {
  // Draws (one z per mode for every channel) against Sigma (block + Σ_m (L E_m)²), per
  // frame and axis, both estimators: 400 draws, each σ within ±3.5 % (1/√(2·400)); 12 %
  // is 3.4σ. (The modes' effect on the metrics against the truth: tests/rig/
  // rig_modes_test.cc.)
  const ImpactSetup& s = Simulated();
  std::mt19937_64 rng(78);
  const Calibration c = WithModes(s.truth);
  const Trial rest = Noisy(s.rest.trial, c, rng);
  const Trial trial = Noisy(s.impact.trial, c, rng);
  for (KinematicsMethod method : {KinematicsMethod::kMl, KinematicsMethod::kPinv}) {
    StatusOr<KinematicsPerturbation> p =
        KinematicsPerturbation::Create(c, rest, {0, 0, -1}, method);
    ASSERT_TRUE(p.ok()) << p.status().message();
    ASSERT_EQ(p->estimator().uncertainty().modes.size(), 2u);
    const KinematicsSeries nominal = p->Nominal(trial);
    std::vector<KinematicsVector> x, var;
    RunSeries(p->estimator(), trial, std::nullopt, &x, &var);
    const int kDraws = 400;
    std::vector<KinematicsVector> ss(kFrames.size(), KinematicsVector::Zero());
    for (int d = 0; d < kDraws; ++d) {
      const KinematicsSeries draw = p->Draw(trial, rng);
      for (size_t i = 0; i < kFrames.size(); ++i) {
        const size_t f = kFrames[i];
        ss[i] += (ToVector(draw[f]) - ToVector(nominal[f])).cwiseAbs2();
      }
    }
    for (size_t i = 1; i < kFrames.size(); ++i) {  // frame 20: no motion, no mode
      const KinematicsVector ratio =
          (ss[i] / kDraws).cwiseSqrt().cwiseQuotient(var[kFrames[i]].cwiseSqrt());
      for (int a = 0; a < kKinematicsOutputs; ++a)
        EXPECT_NEAR(ratio[a], 1.0, 0.12)
            << KinematicsMethodName(method) << " frame " << kFrames[i] << " axis " << a;
    }
  }
}

// ---- The two parts of σ apart (issue 18: SigmaParts, the σ file's split columns) ----

using testing_util::ZStatistics;

// e whitened by the lower Cholesky factor of the 3×3 block `c` (output q's axes), into
// `z`: if c is e's covariance, the three whitened errors are independent N(0, 1). A
// wrong σ or a wrong correlation both show in Σ z².
void AddWhitened(const Eigen::Vector3d& e, const Eigen::Matrix3d& c, ZStatistics* z) {
  const Eigen::Vector3d w = c.llt().matrixL().solve(e);
  for (int k = 0; k < 3; ++k) z->Add(w[k], 1.0);
}

// The calibration part against the spread of the kinematics error over calibrations:
// per realisation a calibration drawn from the stated covariance about the truth
// (DrawCalibration) and the rest trial's noise (its offsets' error), the impact trial
// itself NOISE-FREE, so the error against the simulator's truth is the calibration
// part alone. Its covariance (each output's 3×3 block: σ and correlations, as the file
// keeps them) whitens the errors: Σ z² over 300 realisations × 3 axes is χ²₉₀₀ when
// the part is right, per method, frame and output (p = 1e-3 each side: mean z² within
// [0.86, 1.16]); the same errors with σ ×3 or ÷3 must fall outside. Frame 20 is before
// the pulse: only the rest offsets' error is left there.
TEST(KinematicsSigmaSplitTest, CalibrationPartIsTheSpreadOverCalibrations) {
  const ImpactSetup& s = Simulated();
  const int kRealisations = 300;
  const std::vector<Case> cases = {
      {KinematicsMethod::kPinv, std::nullopt, "pinv"},
      {KinematicsMethod::kMl, std::nullopt, "ml"},
      {KinematicsMethod::kMl, Eigen::Vector3d(10, -5, -70), "ml at (10,-5,-70) mm"}};
  std::mt19937_64 rng(1818);
  // [case][frame][output]
  std::vector<std::vector<std::array<ZStatistics, 3>>> z(
      cases.size(), std::vector<std::array<ZStatistics, 3>>(kFrames.size()));
  auto z_uncorrelated = z;  // the same, correlations dropped (printed only)
  const auto& ac = s.truth.accelerometers;
  const auto& gc = s.truth.gyroscopes;
  for (int r = 0; r < kRealisations; ++r) {
    const Calibration c = DrawCalibration(s.truth, rng);
    const Trial rest = Noisy(s.rest.trial, c, rng);
    for (size_t k = 0; k < cases.size(); ++k) {
      KinematicsEstimatorOptions o;
      o.method = cases[k].method;
      StatusOr<KinematicsEstimator> est =
          KinematicsEstimator::Create(c, rest, {0, 0, -1}, o);
      ASSERT_TRUE(est.ok()) << est.status().message();
      KinematicsWorkspace ws;
      KinematicsLinearisation lin;
      std::vector<double> va(ac.size()), vg(gc.size());
      for (size_t i = 0; i < kFrames.size(); ++i) {
        const size_t f = kFrames[i];
        const Trial& t = s.impact.trial;
        for (size_t a = 0; a < ac.size(); ++a) va[a] = t.Column(ac[a].channel)[f];
        for (size_t g = 0; g < gc.size(); ++g) vg[g] = t.Column(gc[g].channel)[f];
        KinematicsSample x =
            est->Apply(t.Column("t")[f], va.data(), vg.data(), &ws, &lin);
        const auto parts = est->SigmaParts(x, lin, cases[k].point);
        if (cases[k].point) x = MoveToPoint(x, *cases[k].point);
        const KinematicsVector e =
            ToVector(x) - TruthAt(s.impact, f, cases[k].point, s.truth.gravity_mm_s2);
        for (int q = 0; q < 3; ++q) {
          const Eigen::Matrix3d block = parts.calibration.block<3, 3>(3 * q, 3 * q);
          AddWhitened(e.segment<3>(3 * q), block, &z[k][i][q]);
          AddWhitened(e.segment<3>(3 * q), Eigen::Matrix3d(block.diagonal().asDiagonal()),
                      &z_uncorrelated[k][i][q]);
        }
      }
    }
  }
  const char* kOutput[3] = {"wdot", "a", "w"};
  for (size_t k = 0; k < cases.size(); ++k) {
    for (size_t i = 0; i < kFrames.size(); ++i) {
      for (int q = 0; q < 3; ++q) {
        const ZStatistics& zs = z[k][i][q];
        std::printf(
            "%-22s frame %3zu %-4s calibration part: mean z² %.3f (%.3f "
            "without its correlations)\n",
            cases[k].name, kFrames[i], kOutput[q], zs.MeanZ2(),
            z_uncorrelated[k][i][q].MeanZ2());
        EXPECT_TRUE(zs.InBand(1e-3)) << cases[k].name << " frame " << kFrames[i] << " "
                                     << kOutput[q] << ": " << zs.Text();
        EXPECT_TRUE(zs.BandFailsWhenScaled(1e-3))
            << cases[k].name << " frame " << kFrames[i] << " " << kOutput[q];
      }
    }
  }
}

// The noise part against the frame-to-frame spread: one calibration and one rest trial
// (so the calibration part is the same in both), two noise realisations of the impact
// trial; their difference at each frame is the noise alone, of variance 2 σ_noise²
// (the calibration part, common, cancels). 400 frames per axis, independent: χ²₄₀₀
// band (p = 1e-3: mean z² within [0.78, 1.25]) and its ×3/÷3 power check. The total σ
// (the sigma_* columns) is √(calibration² + noise²) = Sigma.
TEST(KinematicsSigmaSplitTest, NoisePartIsTheFrameToFrameSpread) {
  const ImpactSetup& s = Simulated();
  std::mt19937_64 rng(1819);
  const Calibration c = DrawCalibration(s.truth, rng);
  const Trial rest = Noisy(s.rest.trial, c, rng);
  const Trial t1 = Noisy(s.impact.trial, c, rng), t2 = Noisy(s.impact.trial, c, rng);
  const std::optional<Eigen::Vector3d> point = Eigen::Vector3d(10, -5, -70);
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    KinematicsEstimatorOptions o;
    o.method = method;
    StatusOr<KinematicsEstimator> est =
        KinematicsEstimator::Create(c, rest, {0, 0, -1}, o);
    ASSERT_TRUE(est.ok()) << est.status().message();
    std::vector<KinematicsVector> x1, x2, var;
    RunSeries(*est, t1, point, &x1, &var);
    RunSeries(*est, t2, point, &x2, &var);
    std::array<ZStatistics, kKinematicsOutputs> z;
    KinematicsWorkspace ws;
    KinematicsLinearisation lin;
    std::vector<double> va(c.accelerometers.size()), vg(c.gyroscopes.size());
    for (size_t f = 0; f < t1.frames(); ++f) {
      for (size_t a = 0; a < va.size(); ++a)
        va[a] = t1.Column(c.accelerometers[a].channel)[f];
      for (size_t g = 0; g < vg.size(); ++g)
        vg[g] = t1.Column(c.gyroscopes[g].channel)[f];
      const KinematicsSample x =
          est->Apply(t1.Column("t")[f], va.data(), vg.data(), &ws, &lin);
      const auto parts = est->SigmaParts(x, lin, point);
      double total[kKinematicsOutputs], split[27];
      SigmaColumns(parts, total, split);
      const KinematicsVector sigma = est->Sigma(x, lin, point);
      for (int a = 0; a < kKinematicsOutputs; ++a) {
        ASSERT_NEAR(total[a], sigma[a], 1e-9 * sigma[a]) << f << " " << a;
        ASSERT_NEAR(total[a] * total[a],
                    split[a] * split[a] + split[9 + a] * split[9 + a],
                    1e-9 * total[a] * total[a]);
        z[a].Add(x1[f][a] - x2[f][a], std::sqrt(2.0) * split[9 + a]);
      }
    }
    for (int a = 0; a < kKinematicsOutputs; ++a) {
      std::printf("%s axis %d noise part: %s\n", KinematicsMethodName(method), a,
                  z[a].Text().c_str());
      EXPECT_TRUE(z[a].InBand(1e-3))
          << KinematicsMethodName(method) << " axis " << a << ": " << z[a].Text();
      EXPECT_TRUE(z[a].BandFailsWhenScaled(1e-3));
    }
  }
}

// --point_mm on noise-free data: a at the point against the truth differentiated at
// that point (TruthAt), for both methods.
TEST(KinematicsSigmaTest, PointMatchesTruthAtThePoint) {
  const ImpactSetup& s = Simulated();
  const Eigen::Vector3d p(-20, 35, -80);
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    KinematicsEstimatorOptions o;
    o.method = method;
    StatusOr<KinematicsEstimator> est =
        KinematicsEstimator::Create(s.truth, s.rest.trial, {0, 0, -1}, o);
    ASSERT_TRUE(est.ok()) << est.status().message();
    std::vector<KinematicsVector> x, var;
    RunSeries(*est, s.impact.trial, p, &x, &var);
    double peak = 0.0, worst = 0.0;
    for (size_t f = 0; f < x.size(); f += 5) {
      const KinematicsVector truth = TruthAt(s.impact, f, p, s.truth.gravity_mm_s2);
      peak = std::max(peak, truth.segment<3>(3).norm());
      worst = std::max(worst, (x[f] - truth).segment<3>(3).norm());
    }
    // The stencils' truncation (≲ 0.1 mm/s², Simulated) and round-off of the
    // estimators (≈ 1e-9 relative): 1e-6 of the ≈ 2.6e5 mm/s² peak is 0.26 mm/s²
    // (measured: 0.003 mm/s² pinv, 0.007 ml).
    std::printf("%s: worst |a_p error| %.3g mm/s² of peak %.3g\n",
                KinematicsMethodName(method), worst, peak);
    EXPECT_GT(peak, 2e5);
    EXPECT_LT(worst, 1e-6 * peak);
  }
}

}  // namespace
}  // namespace shct
