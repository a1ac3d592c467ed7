// The gyro-aided ML estimator and its Cramér–Rao bound (kinematics_ml.h), against
// independent truth: the SPEC §3 forward model written out here (not the estimator's
// H, h, D), a likelihood computed here, and Monte Carlo spreads.
#include "kinematics/kinematics_ml.h"

#include <glog/logging.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "models/geometry.h"
#include "sim/campaign.h"

namespace shct {
namespace {

// The simulator's default helmet (20 accelerometers on 12 sites, 3 gyros).
const Calibration& Helmet() {
  static const Calibration c = sim::TrueCalibration(sim::CampaignOptions());
  return c;
}

struct Motion {
  Eigen::Vector3d wdot, a, w;  // rad/s², mm/s² (a₀ − g), rad/s
};

// SPEC §3: Vᵢ = Sᵢ nᵢᵀ (a₀ − g + W rᵢ) + Oᵢ, W = F(ω̇) + F(ω)²; Vⱼ = Sⱼ nⱼᵀ ω + Oⱼ.
void Voltages(const Calibration& c,
              const Motion& m,
              std::vector<double>* acc,
              std::vector<double>* gyro) {
  const Eigen::Matrix3d W = Skew(m.wdot) + Skew(m.w) * Skew(m.w);
  acc->clear();
  gyro->clear();
  for (const auto& a : c.accelerometers)
    acc->push_back(a.sensitivity * a.axis.normalized().dot(m.a + W * a.position_mm) +
                   a.offset);
  for (const auto& g : c.gyroscopes)
    gyro->push_back(g.sensitivity * g.axis.normalized().dot(m.w) + g.offset);
}

// A still, noise-free rest trial upright (−g = (0, 0, g₀) in {H}), 200 frames.
Trial RestTrial(const Calibration& c) {
  std::vector<double> acc, gyro;
  Voltages(c,
           {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, c.gravity_mm_s2),
            Eigen::Vector3d::Zero()},
           &acc, &gyro);
  Trial t;
  t.path = "rest.csv";
  const int frames = 200;
  std::vector<double> time(frames);
  for (int f = 0; f < frames; ++f) time[f] = f * 1e-3;
  t.SetColumn("t", time);
  for (size_t i = 0; i < acc.size(); ++i)
    t.SetColumn(c.accelerometers[i].channel, std::vector<double>(frames, acc[i]));
  for (size_t j = 0; j < gyro.size(); ++j)
    t.SetColumn(c.gyroscopes[j].channel, std::vector<double>(frames, gyro[j]));
  t.sample_rate_hz = 1000.0;
  return t;
}

// The simulator's default noise (0.4 mV accelerometers, 0.3 mV gyros), given to the
// estimator rather than measured (the rest trial here is noise-free).
ChannelNoise DefaultNoise(const Calibration& c) {
  ChannelNoise n;
  n.acc_v = Eigen::VectorXd::Constant(c.accelerometers.size(), 0.4e-3);
  n.gyro_v = Eigen::VectorXd::Constant(c.gyroscopes.size(), 0.3e-3);
  n.rest_frames = 200;
  return n;
}

KinematicsEstimator Make(KinematicsMethod method, int steps = 2) {
  KinematicsEstimatorOptions o;
  o.method = method;
  o.gauss_newton_steps = steps;
  o.noise = DefaultNoise(Helmet());
  StatusOr<KinematicsEstimator> e =
      KinematicsEstimator::Create(Helmet(), RestTrial(Helmet()), {0, 0, -1}, o);
  CHECK(e.ok()) << e.status().message();
  return std::move(*e);
}

// An impact-like frame: |ω| ≈ 35 rad/s, |ω̇| ≈ 6 krad/s², |a| ≈ 80 g.
Motion Impact() {
  return {Eigen::Vector3d(-2500, 4800, 2000), Eigen::Vector3d(5.0e5, -4.0e5, 5.0e5),
          Eigen::Vector3d(20, -25, 12)};
}

// −log-likelihood (up to a constant) of x = (ω̇, a₀ − g, ω) for the voltages, from the
// forward model above and the noise σ: ½ Σ ((V − V(x)) / σ)².
double NegLogLikelihood(const Calibration& c,
                        const ChannelNoise& noise,
                        const std::vector<double>& acc,
                        const std::vector<double>& gyro,
                        const KinematicsVector& x) {
  std::vector<double> ma, mg;
  Voltages(c, {x.segment<3>(0), x.segment<3>(3), x.segment<3>(6)}, &ma, &mg);
  double l = 0.0;
  for (size_t i = 0; i < ma.size(); ++i)
    l += 0.5 * std::pow((acc[i] - ma[i]) / noise.acc_v[i], 2);
  for (size_t j = 0; j < mg.size(); ++j)
    l += 0.5 * std::pow((gyro[j] - mg[j]) / noise.gyro_v[j], 2);
  return l;
}

TEST(KinematicsMlTest, NoiseFreeRecoversImpactMotionExactly) {
  for (KinematicsMethod method : {KinematicsMethod::kPinv, KinematicsMethod::kMl}) {
    const KinematicsEstimator est = Make(method);
    KinematicsWorkspace ws;
    const Motion m = Impact();
    std::vector<double> acc, gyro;
    Voltages(Helmet(), m, &acc, &gyro);
    const KinematicsSample s = est.Apply(0.5, acc.data(), gyro.data(), &ws);
    // Round-off only: ~1e-16 of the 2.5 V voltages over signals ≥ 1e-2 V, times the
    // conditioning (~10) — 1e-9 relative is far above it.
    EXPECT_LT((s.wdot - m.wdot).norm(), 1e-9 * m.wdot.norm() + 1e-9 * m.a.norm() / 100)
        << KinematicsMethodName(method);
    EXPECT_LT((s.a - m.a).norm(), 1e-9 * m.a.norm() + 1e-9 * 100 * m.wdot.norm());
    EXPECT_LT((s.w - m.w).norm(), 1e-9 * m.w.norm());
  }
}

// The ML estimate is the likelihood's minimum: no coordinate step of ±0.05 σ (σ from the
// CRB) lowers −log L, and neither the truth nor the pinv estimate is more likely. With
// no Gauss–Newton step (ω from the gyros alone) the first check fails at this |ω|: the
// accelerometers' ω² information is then not used.
TEST(KinematicsMlTest, MlEstimateMinimisesTheLikelihood) {
  const Calibration& c = Helmet();
  const ChannelNoise noise = DefaultNoise(c);
  const KinematicsEstimator ml = Make(KinematicsMethod::kMl);
  const KinematicsEstimator gyro_only = Make(KinematicsMethod::kMl, 0);
  const KinematicsEstimator pinv = Make(KinematicsMethod::kPinv);
  KinematicsWorkspace ws;
  const Motion m = Impact();
  StatusOr<KinematicsCovariance> crb = KinematicsCrb(c, noise, m.w);
  ASSERT_TRUE(crb.ok()) << crb.status().message();
  const KinematicsVector sd = crb->diagonal().cwiseSqrt();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> z(0.0, 1.0);
  int gyro_only_not_minimal = 0;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> acc, gyro;
    Voltages(c, m, &acc, &gyro);
    for (size_t i = 0; i < acc.size(); ++i) acc[i] += noise.acc_v[i] * z(rng);
    for (size_t j = 0; j < gyro.size(); ++j) gyro[j] += noise.gyro_v[j] * z(rng);
    const KinematicsVector x = ToVector(ml.Apply(0, acc.data(), gyro.data(), &ws));
    const double l = NegLogLikelihood(c, noise, acc, gyro, x);
    for (int k = 0; k < kKinematicsOutputs; ++k) {
      for (double sign : {-1.0, 1.0}) {
        KinematicsVector y = x;
        y[k] += sign * 0.05 * sd[k];
        // A step of 0.05 σ raises −log L by ½·0.05² = 1.25e-3 at the minimum (the
        // curvature along a coordinate is ≥ 1/σ² of the CRB's diagonal); allow 1e-6.
        EXPECT_GE(NegLogLikelihood(c, noise, acc, gyro, y), l - 1e-6) << k;
      }
    }
    Motion truth = m;
    KinematicsVector xt;
    xt << truth.wdot, truth.a, truth.w;
    EXPECT_LE(l, NegLogLikelihood(c, noise, acc, gyro, xt) + 1e-9);
    EXPECT_LE(l, NegLogLikelihood(c, noise, acc, gyro,
                                  ToVector(pinv.Apply(0, acc.data(), gyro.data(), &ws))) +
                     1e-9);
    // The gyro-only estimate (φ optimal for the gyros' ω) is less likely.
    const KinematicsVector x0 =
        ToVector(gyro_only.Apply(0, acc.data(), gyro.data(), &ws));
    if (NegLogLikelihood(c, noise, acc, gyro, x0) > l + 1e-3) ++gyro_only_not_minimal;
  }
  // The gyro-only ω is measurably not the likelihood's minimum at impact speeds.
  EXPECT_GT(gyro_only_not_minimal, 10);
}

// The CRB against (1) the Fisher information built here from finite differences of the
// forward model and (2) the Monte Carlo covariance of the ML estimate at an impact frame:
// the ML reaches the bound, the pinv does not for ω̇ and ω.
TEST(KinematicsMlTest, MlReachesTheCramerRaoBoundAndPinvDoesNot) {
  const Calibration& c = Helmet();
  const ChannelNoise noise = DefaultNoise(c);
  const Motion m = Impact();
  StatusOr<KinematicsCovariance> crb = KinematicsCrb(c, noise, m.w);
  ASSERT_TRUE(crb.ok());
  // (1) Fisher information from central differences of V(x) (h relative 1e-6: the
  // model is quadratic in ω, so the central difference is exact up to round-off).
  KinematicsVector x0;
  x0 << m.wdot, m.a, m.w;
  const size_t n = c.accelerometers.size(), ng = c.gyroscopes.size();
  Eigen::MatrixXd J(n + ng, kKinematicsOutputs);
  for (int k = 0; k < kKinematicsOutputs; ++k) {
    const double h = 1e-6 * std::max(1.0, std::abs(x0[k]));
    KinematicsVector xp = x0, xm = x0;
    xp[k] += h;
    xm[k] -= h;
    std::vector<double> ap, gp, am, gm;
    Voltages(c, {xp.segment<3>(0), xp.segment<3>(3), xp.segment<3>(6)}, &ap, &gp);
    Voltages(c, {xm.segment<3>(0), xm.segment<3>(3), xm.segment<3>(6)}, &am, &gm);
    for (size_t i = 0; i < n; ++i) J(i, k) = (ap[i] - am[i]) / (2 * h) / noise.acc_v[i];
    for (size_t j = 0; j < ng; ++j)
      J(n + j, k) = (gp[j] - gm[j]) / (2 * h) / noise.gyro_v[j];
  }
  const KinematicsCovariance fisher = J.transpose() * J;
  const KinematicsCovariance check = fisher * *crb;
  EXPECT_LT((check - KinematicsCovariance::Identity()).cwiseAbs().maxCoeff(), 1e-5);

  // (2) Monte Carlo: 4000 draws, so each sample variance is within ±2.2 % (1σ,
  // √(2/4000)) of the true one; 10 % is 4.5σ.
  const KinematicsEstimator ml = Make(KinematicsMethod::kMl);
  const KinematicsEstimator pinv = Make(KinematicsMethod::kPinv);
  KinematicsWorkspace ws;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> z(0.0, 1.0);
  const int draws = 4000;
  KinematicsVector ml_ss = KinematicsVector::Zero(), pinv_ss = KinematicsVector::Zero();
  std::vector<double> acc0, gyro0;
  Voltages(c, m, &acc0, &gyro0);
  for (int d = 0; d < draws; ++d) {
    std::vector<double> acc = acc0, gyro = gyro0;
    for (size_t i = 0; i < n; ++i) acc[i] += noise.acc_v[i] * z(rng);
    for (size_t j = 0; j < ng; ++j) gyro[j] += noise.gyro_v[j] * z(rng);
    ml_ss += (ToVector(ml.Apply(0, acc.data(), gyro.data(), &ws)) - x0).cwiseAbs2();
    pinv_ss += (ToVector(pinv.Apply(0, acc.data(), gyro.data(), &ws)) - x0).cwiseAbs2();
  }
  const KinematicsVector ml_var = ml_ss / draws, pinv_var = pinv_ss / draws;
  for (int k = 0; k < kKinematicsOutputs; ++k) {
    const double bound = (*crb)(k, k);
    std::printf("axis %d: CRB σ %.4g, ML %.4g, pinv %.4g\n", k, std::sqrt(bound),
                std::sqrt(ml_var[k]), std::sqrt(pinv_var[k]));
    EXPECT_NEAR(ml_var[k] / bound, 1.0, 0.10) << k;
    EXPECT_GT(pinv_var[k] / bound, 0.90) << k;  // nothing beats the bound
  }
  // The pinv is clearly above the bound for ω̇ and a₀ − g in all (it spends the
  // accelerometers on the 6 entries of W's symmetric part too, unweighted): measured
  // 1.85× and 2.6× the bound's total variance (seed 5; the MC's ±2.2 % is far below).
  EXPECT_GT(pinv_var.head<3>().sum() / crb->diagonal().head<3>().sum(), 1.5);
  EXPECT_GT(pinv_var.segment<3>(3).sum() / crb->diagonal().segment<3>(3).sum(), 1.5);
}

// Two Gauss–Newton steps (the default) are converged: more steps move the estimate by
// a negligible fraction of its σ, even at impact speeds (|ω| ≈ 35 rad/s). Zero steps
// (the gyros' ω) differ by a visible fraction of σ — what the steps are for.
TEST(KinematicsMlTest, TwoGaussNewtonStepsAreConverged) {
  const Calibration& c = Helmet();
  const ChannelNoise noise = DefaultNoise(c);
  const KinematicsEstimator two = Make(KinematicsMethod::kMl, 2);
  const KinematicsEstimator many = Make(KinematicsMethod::kMl, 10);
  const KinematicsEstimator none = Make(KinematicsMethod::kMl, 0);
  KinematicsWorkspace ws;
  const Motion m = Impact();
  StatusOr<KinematicsCovariance> crb = KinematicsCrb(c, noise, m.w);
  ASSERT_TRUE(crb.ok());
  const KinematicsVector sd = crb->diagonal().cwiseSqrt();
  std::mt19937_64 rng(17);
  std::normal_distribution<double> z(0.0, 1.0);
  double worst_two = 0.0, worst_none = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> acc, gyro;
    Voltages(c, m, &acc, &gyro);
    for (size_t i = 0; i < acc.size(); ++i) acc[i] += noise.acc_v[i] * z(rng);
    for (size_t j = 0; j < gyro.size(); ++j) gyro[j] += noise.gyro_v[j] * z(rng);
    const KinematicsVector x = ToVector(many.Apply(0, acc.data(), gyro.data(), &ws));
    worst_two =
        std::max(worst_two, (ToVector(two.Apply(0, acc.data(), gyro.data(), &ws)) - x)
                                .cwiseQuotient(sd)
                                .cwiseAbs()
                                .maxCoeff());
    worst_none =
        std::max(worst_none, (ToVector(none.Apply(0, acc.data(), gyro.data(), &ws)) - x)
                                 .cwiseQuotient(sd)
                                 .cwiseAbs()
                                 .maxCoeff());
  }
  std::printf("largest change after 2 steps: %.2g σ; of the gyros' ω: %.2g σ\n",
              worst_two, worst_none);
  EXPECT_LT(worst_two, 1e-6);
  EXPECT_GT(worst_none, 0.05);
}

// The ML's own first-order covariance (Sigma's noise part) is the CRB at its ω̂.
TEST(KinematicsMlTest, NoiseCovarianceOfMlIsTheCrb) {
  const KinematicsEstimator ml = Make(KinematicsMethod::kMl);
  const Motion m = Impact();
  std::vector<double> acc, gyro;
  Voltages(Helmet(), m, &acc, &gyro);
  KinematicsWorkspace ws;
  KinematicsLinearisation lin;
  const KinematicsSample s = ml.Apply(0, acc.data(), gyro.data(), &ws, &lin);
  StatusOr<KinematicsCovariance> crb = KinematicsCrb(Helmet(), ml.noise(), s.w);
  ASSERT_TRUE(crb.ok());
  const KinematicsCovariance cov = ml.NoiseCovariance(lin);
  for (int k = 0; k < kKinematicsOutputs; ++k)
    EXPECT_NEAR(cov(k, k) / (*crb)(k, k), 1.0, 1e-8) << k;
}

TEST(KinematicsMlTest, ParsesMethodAndPoint) {
  EXPECT_EQ(*ParseKinematicsMethod("ml"), KinematicsMethod::kMl);
  EXPECT_EQ(*ParseKinematicsMethod("pinv"), KinematicsMethod::kPinv);
  const StatusOr<KinematicsMethod> bad = ParseKinematicsMethod("lsq");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(),
            "--method=lsq: expected pinv (the seed's 12-unknown pseudo-inverse) or ml "
            "(gyro-aided maximum likelihood)");
  const StatusOr<Eigen::Vector3d> p = ParsePointMm("1.5,-2,60");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(*p, Eigen::Vector3d(1.5, -2, 60));
  EXPECT_FALSE(ParsePointMm("1,2").ok());
  EXPECT_FALSE(ParsePointMm("1,2,3,4").ok());
  EXPECT_FALSE(ParsePointMm("a,b,c").ok());
}

}  // namespace
}  // namespace shct

namespace shct {
namespace {

// CalibrationUncertainty from the JSON forms of SPEC §5.4, against hand-derived blocks.
TEST(CalibrationUncertaintyTest, ReadsCovarianceBlocksThenStd) {
  Calibration c = Helmet();
  c.path = "helmet.json";
  // acc_1: a refine-like block (S, n, r and a session offset, which is left out).
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(8, 8);
  for (int k = 0; k < 8; ++k) m(k, k) = 1e-2 * (k + 1);
  m(0, 4) = m(4, 0) = 3e-3;
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int a = 0; a < 8; ++a) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (int b = 0; b < 8; ++b) row.push_back(m(a, b));
    rows.push_back(row);
  }
  c.covariance = {
      {"format", "shct-covariance/1"},
      {"channels",
       {{"acc_1",
         {{"parameters", {"S", "n_x", "n_y", "n_z", "r_x", "r_y", "r_z", "O_1"}},
          {"matrix", rows}}}}}};
  // acc_2: std only (a linear calibration's form): S, axis_deg, positions.
  AccelerometerStd st;
  st.sensitivity = 2e-8;
  st.axis_deg = 0.5;
  st.position_mm = Eigen::Vector3d(1.0, 2.0, 3.0);
  c.accelerometers[1].std = st;
  StatusOr<CalibrationUncertainty> u = CalibrationUncertainty::FromCalibration(c);
  ASSERT_TRUE(u.ok()) << u.status().message();
  const Eigen::MatrixXd expected = m.topLeftCorner(7, 7);
  EXPECT_EQ(Eigen::MatrixXd(u->acc[0]), expected);
  const Eigen::Vector3d n = c.accelerometers[1].axis.normalized();
  const double rad = 0.5 * M_PI / 180.0;
  EXPECT_DOUBLE_EQ(u->acc[1](0, 0), 4e-16);
  // Tangent-isotropic: trace = rad² (the rms angle²), nothing along n.
  const Eigen::Matrix3d axis_cov = u->acc[1].block(1, 1, 3, 3);
  EXPECT_NEAR(axis_cov.trace(), rad * rad, 1e-18);
  EXPECT_NEAR((axis_cov * n).norm(), 0.0, 1e-18);
  const Eigen::Vector3d pos_var = u->acc[1].block(4, 4, 3, 3).diagonal();
  EXPECT_EQ(pos_var, Eigen::Vector3d(1, 4, 9));
  // Every other channel has neither.
  EXPECT_EQ(u->missing.size(), c.accelerometers.size() + c.gyroscopes.size() - 2);
  EXPECT_EQ(u->missing.front(), "acc_3");

  c.covariance["channels"]["acc_1"]["matrix"][2] = {1, 2};
  u = CalibrationUncertainty::FromCalibration(c);
  ASSERT_FALSE(u.ok());
  EXPECT_EQ(u.status().message(),
            "helmet.json: covariance of acc_1: expected a 8×8 matrix of numbers");
}

}  // namespace
}  // namespace shct
