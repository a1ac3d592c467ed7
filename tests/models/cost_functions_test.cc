#include "models/cost_functions.h"

#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/numeric_diff_options.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

namespace shct {
namespace {

// Central differences on whitened residuals of order 1–10³ with step 1e-6 relative:
// the truncation error is ~1e-10 relative; 1e-6 leaves room for rounding of the
// larger terms (|f| ≈ 10⁴ mm/s² times S ≈ 2e-6).
constexpr double kRelativePrecision = 1e-6;
constexpr int kTrials = 200;

Eigen::Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
}

TEST(AccelerometerCost, MatchesTheModelAndPassesTheGradientChecker) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::unique_ptr<ceres::Manifold> sphere(NewAxisManifold());
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, sphere.get(), nullptr,
                                                         nullptr};
  for (int k = 0; k < kTrials; ++k) {
    AccelerometerFrame frame;
    frame.a0_minus_g = 5000.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    frame.W = AngularAccelerationMatrix(3.0 * Eigen::Vector3d(g(rng), g(rng), g(rng)),
                                        20.0 * Eigen::Vector3d(g(rng), g(rng), g(rng)));
    // s in µV/(mm/s²) with sensitivity_unit 1e-6, as the refinement uses it.
    double s = 2.0 * (1.0 + 0.1 * g(rng));
    const double S = 1e-6 * s;
    Eigen::Vector3d n = RandomUnit(rng);
    double O = 2.5 + 0.05 * g(rng);
    Eigen::Vector3d r = 100.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    const double sigma = 4e-4;
    const double v = AccelerometerModel(S, n, O, r, frame) + sigma * g(rng);
    std::unique_ptr<ceres::CostFunction> cost(
        NewAccelerometerCost(&frame, v, sigma, 1e-6));
    const double* params[] = {&s, n.data(), &O, r.data()};
    double e = 0.0;
    ASSERT_TRUE(cost->Evaluate(params, &e, nullptr));
    EXPECT_NEAR(e, (AccelerometerModel(S, n, O, r, frame) - v) / sigma, 1e-9);
    // Sign (STYLE.md: test signs): a larger measured voltage gives a smaller residual.
    std::unique_ptr<ceres::CostFunction> higher(
        NewAccelerometerCost(&frame, v + sigma, sigma, 1e-6));
    double e2 = 0.0;
    ASSERT_TRUE(higher->Evaluate(params, &e2, nullptr));
    EXPECT_NEAR(e2, e - 1.0, 1e-9);

    ceres::GradientChecker checker(cost.get(), &manifolds, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, kRelativePrecision, &results)) << results.error_log;
  }
}

TEST(GyroscopeCost, MatchesTheModelAndPassesTheGradientChecker) {
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0.0, 1.0);
  std::unique_ptr<ceres::Manifold> sphere(NewAxisManifold());
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, sphere.get(), nullptr};
  for (int k = 0; k < kTrials; ++k) {
    const Eigen::Vector3d omega = 3.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    double S = 0.076 * (1.0 + 0.1 * g(rng));
    Eigen::Vector3d n = RandomUnit(rng);
    double O = 2.5 + 0.05 * g(rng);
    const double sigma = 3e-4;
    const double v = GyroscopeModel(S, n, O, omega) + sigma * g(rng);
    std::unique_ptr<ceres::CostFunction> cost(NewGyroscopeCost(&omega, v, sigma));
    const double* params[] = {&S, n.data(), &O};
    double e = 0.0;
    ASSERT_TRUE(cost->Evaluate(params, &e, nullptr));
    EXPECT_NEAR(e, (GyroscopeModel(S, n, O, omega) - v) / sigma, 1e-9);
    // Sign: a larger measured voltage gives a smaller residual; the residual grows with
    // the rate along the axis by S/σ per rad/s.
    std::unique_ptr<ceres::CostFunction> higher(
        NewGyroscopeCost(&omega, v + sigma, sigma));
    double e2 = 0.0;
    ASSERT_TRUE(higher->Evaluate(params, &e2, nullptr));
    EXPECT_NEAR(e2, e - 1.0, 1e-9);
    const Eigen::Vector3d faster = omega + 1e-3 * n;
    std::unique_ptr<ceres::CostFunction> turning(NewGyroscopeCost(&faster, v, sigma));
    double e3 = 0.0;
    ASSERT_TRUE(turning->Evaluate(params, &e3, nullptr));
    EXPECT_NEAR(e3 - e, 1e-3 * S / sigma, 1e-6);
    ceres::GradientChecker checker(cost.get(), &manifolds, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, kRelativePrecision, &results)) << results.error_log;
  }
}

// The frame the linearised rig input stands for, f(p₀) + J δp, built entry by entry
// (vec W row-major), independently of the cost function's own arithmetic.
AccelerometerFrame LinearisedFrame(const AccelerometerFrame& f,
                                   const AccelerometerFrameJacobian& J,
                                   const double* dp) {
  AccelerometerFrame out = f;
  for (int q = 0; q < kMaxRigParameters; ++q) {
    for (int a = 0; a < 3; ++a) out.a0_minus_g[a] += J.a0_minus_g(a, q) * dp[q];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) out.W(a, b) += J.W(3 * a + b, q) * dp[q];
  }
  return out;
}

TEST(AccelerometerRigCost, IsTheModelAtTheLinearisedInputAndPassesTheGradientChecker) {
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  std::unique_ptr<ceres::Manifold> sphere(NewAxisManifold());
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, sphere.get(), nullptr,
                                                         nullptr, nullptr};
  for (int k = 0; k < kTrials; ++k) {
    AccelerometerFrame frame;
    frame.a0_minus_g = 5000.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    frame.W = AngularAccelerationMatrix(3.0 * Eigen::Vector3d(g(rng), g(rng), g(rng)),
                                        20.0 * Eigen::Vector3d(g(rng), g(rng), g(rng)));
    // J of the size a rig gives: ~171 mm/s² per degree of gravity turned, ~W per mm.
    AccelerometerFrameJacobian J;
    for (int q = 0; q < kMaxRigParameters; ++q) {
      for (int a = 0; a < 3; ++a) J.a0_minus_g(a, q) = 171.0 * g(rng);
      for (int a = 0; a < 9; ++a) J.W(a, q) = 0.3 * g(rng);
    }
    double dp[kMaxRigParameters];
    for (double& x : dp) x = 0.2 * g(rng);
    double s = 2.0 * (1.0 + 0.1 * g(rng));
    const double S = 1e-6 * s;
    Eigen::Vector3d n = RandomUnit(rng);
    double O = 2.5 + 0.05 * g(rng);
    Eigen::Vector3d r = 100.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    const double sigma = 4e-4;
    const AccelerometerFrame moved = LinearisedFrame(frame, J, dp);
    // Noise-free voltage at the linearised input: the residual is zero.
    const double v = AccelerometerModel(S, n, O, r, moved);
    std::unique_ptr<ceres::CostFunction> cost(
        NewAccelerometerRigCost(&frame, &J, v, sigma, 1e-6));
    const double* params[] = {&s, n.data(), &O, r.data(), dp};
    double e = 1.0;
    ASSERT_TRUE(cost->Evaluate(params, &e, nullptr));
    EXPECT_NEAR(e, 0.0, 1e-9);
    // At δp = 0 it is the plain cost function.
    const double zero[kMaxRigParameters] = {};
    const double* params0[] = {&s, n.data(), &O, r.data(), zero};
    std::unique_ptr<ceres::CostFunction> plain(
        NewAccelerometerCost(&frame, v, sigma, 1e-6));
    const double* plain_params[] = {&s, n.data(), &O, r.data()};
    double e0 = 0.0, ep = 1.0;
    ASSERT_TRUE(cost->Evaluate(params0, &e0, nullptr));
    ASSERT_TRUE(plain->Evaluate(plain_params, &ep, nullptr));
    EXPECT_NEAR(e0, ep, 1e-9);

    ceres::GradientChecker checker(cost.get(), &manifolds, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, kRelativePrecision, &results)) << results.error_log;
  }
}

TEST(GyroscopeRigCost, IsTheModelAtTheLinearisedInputAndPassesTheGradientChecker) {
  std::mt19937 rng(10);
  std::normal_distribution<double> g(0.0, 1.0);
  std::unique_ptr<ceres::Manifold> sphere(NewAxisManifold());
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, sphere.get(), nullptr,
                                                         nullptr};
  for (int k = 0; k < kTrials; ++k) {
    const Eigen::Vector3d omega = 3.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    GyroFrameJacobian J;
    for (int a = 0; a < 3; ++a)
      for (int q = 0; q < kMaxRigParameters; ++q) J(a, q) = 0.05 * g(rng);
    double dp[kMaxRigParameters];
    for (double& x : dp) x = 0.2 * g(rng);
    Eigen::Vector3d moved = omega;
    for (int q = 0; q < kMaxRigParameters; ++q)
      for (int a = 0; a < 3; ++a) moved[a] += J(a, q) * dp[q];
    double S = 0.076 * (1.0 + 0.1 * g(rng));
    Eigen::Vector3d n = RandomUnit(rng);
    double O = 2.5 + 0.05 * g(rng);
    const double sigma = 3e-4;
    const double v = GyroscopeModel(S, n, O, moved);
    std::unique_ptr<ceres::CostFunction> cost(NewGyroscopeRigCost(&omega, &J, v, sigma));
    const double* params[] = {&S, n.data(), &O, dp};
    double e = 1.0;
    ASSERT_TRUE(cost->Evaluate(params, &e, nullptr));
    EXPECT_NEAR(e, 0.0, 1e-9);
    ceres::GradientChecker checker(cost.get(), &manifolds, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, kRelativePrecision, &results)) << results.error_log;
  }
}

TEST(AccelerometerModel, RotatingElementSeesCentripetalAcceleration) {
  // Spin about z at ω = 2 rad/s, element at r = (100, 0, 0) mm, origin at rest in free
  // fall-free lab: a = ω × (ω × r) = (−400, 0, 0) mm/s²; with g = (0, 0, −g₀) in {H}
  // a − g = (−400, 0, g₀).
  AccelerometerFrame frame;
  frame.a0_minus_g = Eigen::Vector3d(0, 0, 9810);
  frame.W = AngularAccelerationMatrix(Eigen::Vector3d(0, 0, 2), Eigen::Vector3d::Zero());
  const Eigen::Vector3d f = SpecificForceAt(frame, Eigen::Vector3d(100, 0, 0));
  EXPECT_NEAR(f.x(), -400.0, 1e-9);
  EXPECT_NEAR(f.y(), 0.0, 1e-9);
  EXPECT_NEAR(f.z(), 9810.0, 1e-9);
  // Tangential: ω̇ = (0, 0, 3) → ω̇ × r = (0, 300, 0).
  frame.W = AngularAccelerationMatrix(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 3));
  EXPECT_NEAR(SpecificForceAt(frame, Eigen::Vector3d(100, 0, 0)).y(), 300.0, 1e-9);
  EXPECT_NEAR(AccelerometerModel(2e-6, Eigen::Vector3d::UnitY(), 2.5,
                                 Eigen::Vector3d(100, 0, 0), frame),
              2.5 + 2e-6 * 300.0, 1e-15);
}

}  // namespace
}  // namespace shct
