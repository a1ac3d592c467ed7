#include "estimators/normal_matrix.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>

namespace shct {
namespace {

// e_i = a_iᵀ x + c_i y − b_i: the Jacobian rows are (a_iᵀ, c_i), so JᵀJ is AᵀA of the
// design [a_i c_i], computed here independently with Eigen.
struct Linear {
  Linear(Eigen::Vector3d a, double c, double b) : a(a), c(c), b(b) {}
  template <typename T>
  bool operator()(const T* x, const T* y, T* e) const {
    e[0] = T(a[0]) * x[0] + T(a[1]) * x[1] + T(a[2]) * x[2] + T(c) * y[0] - T(b);
    return true;
  }
  Eigen::Vector3d a;
  double c, b;
};

TEST(NormalMatrix, IsTheDesignsGramMatrixInTheOrderOfTheBlocksGiven) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  double x[3] = {0.1, -0.2, 0.3}, y = 2.0;
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> ids;
  Eigen::MatrixXd A(50, 4);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d a(n01(rng), n01(rng), n01(rng));
    const double c = n01(rng);
    A.row(i) << a.transpose(), c;
    ids.push_back(problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Linear, 1, 3, 1>(new Linear(a, c, n01(rng))),
        nullptr, x, &y));
  }
  Eigen::MatrixXd H;
  ASSERT_TRUE(NormalMatrix(&problem, {x, &y}, ids, false, 1, &H));
  EXPECT_LT((H - A.transpose() * A).norm(), 1e-12 * (A.transpose() * A).norm());
  // Blocks in the other order: rows and columns permuted alike.
  ASSERT_TRUE(NormalMatrix(&problem, {&y, x}, ids, false, 1, &H));
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(4, 4);
  P(0, 3) = P(1, 0) = P(2, 1) = P(3, 2) = 1.0;
  EXPECT_LT((H - P * A.transpose() * A * P.transpose()).norm(), 1e-10);
  // A subset of the residuals: only their rows.
  ASSERT_TRUE(
      NormalMatrix(&problem, {x, &y}, {ids.begin(), ids.begin() + 10}, false, 1, &H));
  const Eigen::MatrixXd A10 = A.topRows(10);
  EXPECT_LT((H - A10.transpose() * A10).norm(), 1e-12 * (A10.transpose() * A10).norm());
}

}  // namespace
}  // namespace shct
