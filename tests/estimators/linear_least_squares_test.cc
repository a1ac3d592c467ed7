#include "estimators/linear_least_squares.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace shct {
namespace {

// A design like the SO sensitivity regression (SPEC §4): columns of very different
// scale (gravity components ~1e4 mm/s², a constant 1) and parameters ~1e-6 and ~2.5.
Eigen::MatrixXd GravityDesign(int m, std::mt19937* rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::MatrixXd A(m, 4);
  for (int i = 0; i < m; ++i) {
    Eigen::Vector3d g(n01(*rng), n01(*rng), n01(*rng));
    A.row(i) << 9810.0 * g.normalized().transpose(), 1.0;
  }
  return A;
}

TEST(LinearLeastSquares, RecoversExactSolutionOfConsistentSystem) {
  std::mt19937 rng(1);
  const Eigen::MatrixXd A = GravityDesign(50, &rng);
  const Eigen::Vector4d x_true(2.04e-6, -1.1e-7, 3.0e-8, 2.5);
  auto ls = LinearLeastSquares::Factor(A, {"Sn_x", "Sn_y", "Sn_z", "O"});
  ASSERT_TRUE(ls.ok()) << ls.status().message();
  const LinearFit fit = ls->Solve(A * x_true);
  // Noise-free: only round-off, ~1e-15·κ relative to the size of the parameters that
  // share a column scale (|Sn| for the three Sn, O for O); κ of the scaled design is
  // O(1).
  const double sn = x_true.head<3>().norm();
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(fit.x[j], x_true[j], 1e-12 * sn);
  EXPECT_NEAR(fit.x[3], x_true[3], 1e-12 * x_true[3]);
  EXPECT_LT(fit.residual_rms, 1e-12);
  EXPECT_LT(ls->condition_number(), 10.0);
}

TEST(LinearLeastSquares, PredictedStdMatchesMonteCarloSpread) {
  std::mt19937 rng(7);
  const int m = 200;
  const Eigen::MatrixXd A = GravityDesign(m, &rng);
  const Eigen::Vector4d x_true(2.04e-6, 0.0, 1.0e-8, 2.5);
  const double sigma = 4e-4;  // 0.4 mV, the simulator's accelerometer noise
  auto ls = LinearLeastSquares::Factor(A, {"Sn_x", "Sn_y", "Sn_z", "O"});
  ASSERT_TRUE(ls.ok());
  std::normal_distribution<double> noise(0.0, sigma);
  const int trials = 2000;
  Eigen::Vector4d sum_sq = Eigen::Vector4d::Zero(), mean_std = Eigen::Vector4d::Zero();
  double mean_sigma = 0;
  for (int k = 0; k < trials; ++k) {
    Eigen::VectorXd b = A * x_true;
    for (int i = 0; i < m; ++i) b[i] += noise(rng);
    const LinearFit fit = ls->Solve(b);
    sum_sq += (fit.x - x_true).array().square().matrix();
    mean_std += fit.std / trials;
    mean_sigma += fit.sigma / trials;
  }
  const Eigen::Vector4d spread = (sum_sq / trials).cwiseSqrt();
  // With 2000 trials the Monte Carlo rms has a relative standard error of
  // 1/sqrt(2·2000) ≈ 1.6 %; 6 % is about four of those.
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(mean_std[j] / spread[j], 1.0, 0.06) << j;
  // σ̂ uses m − n degrees of freedom: unbiased up to E[σ̂] ≈ σ(1 − 1/(4(m−n))).
  EXPECT_NEAR(mean_sigma / sigma, 1.0, 0.01);
}

// stated_sigma: the covariance from the stated σ, not the residuals. Analytic case: the
// mean of m samples (A a column of ones), Cov = σ²/m whatever b is (here exact: σ̂ = 0).
TEST(LinearLeastSquares, StatedSigmaReplacesTheResidualsEstimate) {
  const int m = 50;
  const Eigen::MatrixXd A = Eigen::MatrixXd::Ones(m, 1);
  const Eigen::VectorXd b = Eigen::VectorXd::Constant(m, 2.5);
  LinearLeastSquaresOptions o;
  o.stated_sigma = 0.4e-3;
  StatusOr<LinearLeastSquares> ls = LinearLeastSquares::Factor(A, {"mean"}, o);
  ASSERT_TRUE(ls.ok()) << ls.status().message();
  const LinearFit fit = ls->Solve(b);
  EXPECT_NEAR(fit.x[0], 2.5, 1e-12);
  EXPECT_NEAR(fit.sigma, 0.0, 1e-12);  // still the residuals' σ̂
  EXPECT_NEAR(fit.std[0], 0.4e-3 / std::sqrt(50.0), 1e-15);
  // Default: σ̂ (0 here).
  StatusOr<LinearLeastSquares> plain = LinearLeastSquares::Factor(A, {"mean"});
  ASSERT_TRUE(plain.ok());
  EXPECT_NEAR(plain->Solve(b).std[0], 0.0, 1e-15);
}

TEST(LinearLeastSquares, RefusesRankDeficientDesignAndNamesTheDirection) {
  // Every row has the same gravity direction (one attitude): Sn and O are confounded
  // along that direction.
  Eigen::MatrixXd A(30, 4);
  for (int i = 0; i < 30; ++i) A.row(i) << 0.0, 0.0, 9810.0, 1.0;
  auto ls = LinearLeastSquares::Factor(A, {"Sn_x", "Sn_y", "Sn_z", "O"});
  ASSERT_FALSE(ls.ok());
  EXPECT_NE(ls.status().message().find("rank-deficient"), std::string::npos);
  // Sn_x and Sn_y columns are zero: refused before the SVD, naming the parameter.
  EXPECT_NE(ls.status().message().find("Sn_x"), std::string::npos)
      << ls.status().message();
}

TEST(LinearLeastSquares, RefusesCollinearColumnsNamingThem) {
  std::mt19937 rng(3);
  Eigen::MatrixXd A = GravityDesign(40, &rng);
  A.col(3) = A.col(0) / 9810.0;  // "offset" column identical in shape to Sn_x
  auto ls = LinearLeastSquares::Factor(A, {"Sn_x", "Sn_y", "Sn_z", "O"});
  ASSERT_FALSE(ls.ok());
  const std::string& msg = ls.status().message();
  EXPECT_NE(msg.find("rank 3 of 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Sn_x"), std::string::npos) << msg;
  EXPECT_NE(msg.find("O"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("Sn_y"), std::string::npos) << msg;
}

TEST(LinearLeastSquares, FlagsPoorConditioning) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::MatrixXd A(100, 2);
  for (int i = 0; i < 100; ++i) {
    const double u = n01(rng);
    A.row(i) << u, u + 1e-5 * n01(rng);  // nearly collinear: κ ≈ 1/(1e-5/√2) ~ 1e5
  }
  auto ls = LinearLeastSquares::Factor(A, {"a", "b"});
  ASSERT_TRUE(ls.ok());
  EXPECT_TRUE(ls->ill_conditioned());
  EXPECT_GT(ls->condition_number(), 1e4);
}

TEST(LinearLeastSquares, RefusesTooFewRows) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(3, 4);
  EXPECT_FALSE(LinearLeastSquares::Factor(A, {"a", "b", "c", "d"}).ok());
}

TEST(LinearLeastSquares, PseudoInverseAppliesTheSameSolution) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::MatrixXd A(20, 12);
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 12; ++j) A(i, j) = n01(rng) * (j < 9 ? 100.0 : 1.0);
  Eigen::VectorXd b(20);
  for (int i = 0; i < 20; ++i) b[i] = n01(rng);
  std::vector<std::string> names;
  for (int j = 0; j < 12; ++j) names.push_back("p" + std::to_string(j));
  auto ls = LinearLeastSquares::Factor(A, names);
  ASSERT_TRUE(ls.ok());
  const Eigen::VectorXd x1 = ls->Solve(b).x;
  const Eigen::VectorXd x2 = ls->PseudoInverse() * b;
  // Independent reference: Eigen's complete orthogonal decomposition.
  const Eigen::VectorXd x3 = A.completeOrthogonalDecomposition().solve(b);
  EXPECT_LT((x1 - x3).norm(), 1e-10 * x3.norm());
  EXPECT_LT((x2 - x3).norm(), 1e-10 * x3.norm());
}

}  // namespace
}  // namespace shct
