#include "models/multipos.h"

#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/numeric_diff_options.h>
#include <ceres/sphere_manifold.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

namespace shct {
namespace {

// Central differences, step 1e-6 relative, on residuals of order 1–10³: truncation
// ~1e-10; 1e-6 leaves room for rounding (as tests/models/cost_functions_test.cc).
constexpr double kRelativePrecision = 1e-6;

Eigen::Vector3d RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
}

TEST(MultiposAccelerometerCost, MatchesTheModelAndPassesTheGradientChecker) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  ceres::SphereManifold<3> sphere;
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, &sphere, nullptr,
                                                         &sphere};
  for (int k = 0; k < 100; ++k) {
    double s = 1.0 + 0.1 * g(rng), O = 2.5 + 0.1 * g(rng);
    Eigen::Vector3d n = RandomUnit(rng), u = RandomUnit(rng);
    const double unit = 2e-4, g0 = 9810.0, sigma = 1e-3;
    // Hand-derived: V = unit·s·g₀ nᵀu + O.
    const double v = unit * s * g0 * n.dot(u) + O + sigma * g(rng);
    std::unique_ptr<ceres::CostFunction> cost(
        NewMultiposAccelerometerCost(v, sigma, g0, unit));
    const double* params[] = {&s, n.data(), &O, u.data()};
    double e = 0.0;
    ASSERT_TRUE(cost->Evaluate(params, &e, nullptr));
    EXPECT_NEAR(e, (unit * s * g0 * n.dot(u) + O - v) / sigma, 1e-9);
    ceres::GradientChecker checker(cost.get(), &manifolds, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, kRelativePrecision, &results)) << results.error_log;
  }
}

// A constant rate about z of π/2 rad over 1 s: the world's x seen from the helmet turns
// to −y (u(t) = R(t)ᵀ u(0), R = Rot(z, +90°)). Gyros: A = 2·I (2 units per rad/s).
TEST(GyroMove, ConstantRateAboutZCarriesXToMinusY) {
  GyroMove mv;
  const int frames = 101;
  mv.rates_minus_offset.resize(frames, 3);
  for (int f = 0; f < frames; ++f) {
    // Jittered timestamps (host stamping): the integrator uses them as they are.
    mv.t.push_back(0.01 * f + (f > 0 && f < frames - 1 ? 0.002 * ((f % 3) - 1) : 0.0));
    mv.rates_minus_offset.row(f) << 0.0, 0.0, 2.0 * (M_PI / 2.0);
  }
  mv.u_from = Eigen::Vector3d::UnitX();
  const Eigen::MatrixXd A = 2.0 * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::Vector3d p = PredictGravityAfterMove(mv, A);
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), -1.0, 1e-12);
  EXPECT_NEAR(p.z(), 0.0, 1e-12);
}

TEST(GyroMoveCost, PassesTheGradientChecker) {
  std::mt19937 rng(12);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < 10; ++k) {
    GyroMove mv;
    const int frames = 50;
    mv.rates_minus_offset.resize(frames, 4);  // 4 gyros: A⁺ is a real pseudo-inverse
    for (int f = 0; f < frames; ++f) {
      mv.t.push_back(0.01 * f);
      // Rates of a few rad/s (a hand move), gyro rows near the axes: realistic steps.
      for (int j = 0; j < 4; ++j) mv.rates_minus_offset(f, j) = 4.0 * g(rng);
    }
    mv.u_from = RandomUnit(rng);
    mv.u_to = RandomUnit(rng);
    std::vector<double> a(12);
    for (int j = 0; j < 4; ++j)
      for (int c = 0; c < 3; ++c) a[3 * j + c] = (j % 3 == c ? 1.0 : 0.0) + 0.2 * g(rng);
    std::unique_ptr<ceres::CostFunction> cost(NewGyroMoveCost(&mv, 4, 0.01, 2.0));
    const double* params[] = {a.data()};
    Eigen::Vector3d e;
    ASSERT_TRUE(cost->Evaluate(params, e.data(), nullptr));
    Eigen::MatrixXd A(4, 3);
    for (int j = 0; j < 4; ++j)
      for (int c = 0; c < 3; ++c) A(j, c) = 2.0 * a[3 * j + c];
    EXPECT_LT((e - (PredictGravityAfterMove(mv, A) - mv.u_to) / 0.01).norm(), 1e-9);
    const std::vector<const ceres::Manifold*> none = {nullptr};
    ceres::GradientChecker checker(cost.get(), &none, ceres::NumericDiffOptions());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, kRelativePrecision, &results)) << results.error_log;
  }
}

TEST(XyPlaneAxisManifold, TurnsAboutZAndInvertsPlus) {
  std::unique_ptr<ceres::Manifold> m(NewXyPlaneAxisManifold());
  const double x[3] = {1.0, 0.0, 0.0};
  const double d = M_PI / 2.0;
  double y[3], back;
  ASSERT_TRUE(m->Plus(x, &d, y));
  EXPECT_NEAR(y[0], 0.0, 1e-15);
  EXPECT_NEAR(y[1], 1.0, 1e-15);
  ASSERT_TRUE(m->Minus(y, x, &back));
  EXPECT_NEAR(back, d, 1e-15);
}

}  // namespace
}  // namespace shct
