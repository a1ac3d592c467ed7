#include "models/geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

#include "core/units.h"

namespace shct {
namespace {

constexpr int kNumTrials = 1000;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d RandomVector(std::mt19937* rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
}

Eigen::Vector3d RandomUnit(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(*rng), n(*rng), n(*rng));
  return v.normalized();
}

// Independent of RotationAboutAxis: Eigen's quaternion-based AngleAxis.
RigidTransform RandomTransform(std::mt19937* rng) {
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  RigidTransform t;
  t.R = Eigen::AngleAxisd(angle(*rng), RandomUnit(rng)).toRotationMatrix();
  t.t = RandomVector(rng, 2000.0);
  return t;
}

TEST(SkewTest, HandDerivedMatrix) {
  // SPEC §2 F(m) with m = (1, 2, 3), written out by hand.
  Eigen::Matrix3d expected;
  expected << 0, -3, 2,  //
      3, 0, -1,          //
      -2, 1, 0;
  EXPECT_EQ(Skew(Eigen::Vector3d(1, 2, 3)), expected);
}

TEST(SkewTest, IsCrossProductAndAxialInverts) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const Eigen::Vector3d m = RandomVector(&rng, 10.0);
    const Eigen::Vector3d r = RandomVector(&rng, 10.0);
    // Both sides are a handful of products of O(10) numbers: rounding ~1e-14.
    EXPECT_LT((Skew(m) * r - m.cross(r)).norm(), 1e-12);
    EXPECT_LT((Axial(Skew(m)) - m).norm(), 1e-14);
    // axial of a symmetric matrix is zero; of W = S + F(m) it is m.
    Eigen::Matrix3d a = Eigen::Matrix3d::Random();
    const Eigen::Matrix3d sym = a + a.transpose();
    EXPECT_LT(Axial(sym).norm(), 1e-15);
    EXPECT_LT((Axial(sym + Skew(m)) - m).norm(), 1e-13);
  }
}

TEST(AxialTest, HandDerived) {
  Eigen::Matrix3d w;
  w << 1, 2, 3,  //
      4, 5, 6,   //
      7, 8, 9;
  // ½(W32 − W23, W13 − W31, W21 − W12) = ½(8 − 6, 3 − 7, 4 − 2) = (1, −2, 1).
  EXPECT_EQ(Axial(w), Eigen::Vector3d(1, -2, 1));
}

TEST(RotationAboutAxisTest, RightHandedQuarterTurns) {
  const double q = 0.5 * kPi;
  // Rotation by +90° about z takes x to y; about x takes y to z; about y takes z to x.
  EXPECT_LT((RotationAboutAxis(Eigen::Vector3d::UnitZ(), q) * Eigen::Vector3d::UnitX() -
             Eigen::Vector3d::UnitY())
                .norm(),
            1e-15);
  EXPECT_LT((RotationAboutAxis(Eigen::Vector3d::UnitX(), q) * Eigen::Vector3d::UnitY() -
             Eigen::Vector3d::UnitZ())
                .norm(),
            1e-15);
  EXPECT_LT((RotationAboutAxis(Eigen::Vector3d::UnitY(), q) * Eigen::Vector3d::UnitZ() -
             Eigen::Vector3d::UnitX())
                .norm(),
            1e-15);
}

TEST(RotationAboutAxisTest, MatchesAngleAxisAndDerivative) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> angle(-2.0 * kPi, 2.0 * kPi);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const Eigen::Vector3d u = RandomUnit(&rng);
    const double th = angle(rng);
    const Eigen::Matrix3d r = RotationAboutAxis(u, th);
    // Two double-precision evaluations of the same matrix: rounding ~1e-15 per entry.
    EXPECT_LT((r - Eigen::AngleAxisd(th, u).toRotationMatrix()).norm(), 1e-13);
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-13);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-13);
    EXPECT_LT((r * u - u).norm(), 1e-13);
    // dR/dθ = F(u) R; central difference with step h has truncation h²/6 |R'''| ≤ h²/6
    // (|F(u)³| = 1) = 1.7e-11 at h = 1e-5, and rounding ≈ eps/h = 2e-11.
    const double h = 1e-5;
    const Eigen::Matrix3d dr =
        (RotationAboutAxis(u, th + h) - RotationAboutAxis(u, th - h)) / (2.0 * h);
    EXPECT_LT((dr - Skew(u) * r).norm(), 1e-9);
  }
}

TEST(RigidTransformTest, ComposeInverseHomogeneous) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const RigidTransform a = RandomTransform(&rng);
    const RigidTransform b = RandomTransform(&rng);
    const Eigen::Vector3d x = RandomVector(&rng, 1000.0);
    const Eigen::Vector4d xh(x.x(), x.y(), x.z(), 1.0);
    // Positions O(1e3 mm) through two products: rounding ≈ 1e3 · 1e-15 · few.
    constexpr double kTol = 1e-9;
    EXPECT_LT((a * x - (a.Homogeneous() * xh).head<3>()).norm(), kTol);
    EXPECT_LT((ChangeFrame(a, x) - (a.R * x + a.t)).norm(), kTol);
    EXPECT_LT(((a * b) * x - a * (b * x)).norm(), kTol);
    EXPECT_LT(((a * b).Homogeneous() - a.Homogeneous() * b.Homogeneous()).norm(), kTol);
    EXPECT_LT((a.Inverse() * (a * x) - x).norm(), kTol);
    EXPECT_LT((a.Inverse().Homogeneous() - a.Homogeneous().inverse()).norm(), kTol);
  }
}

TEST(FitRigidTransformTest, RecoversNoiseFreePoseWithGaps) {
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> count(3, 8);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const RigidTransform truth = RandomTransform(&rng);
    const int n = count(rng);
    Eigen::Matrix3Xd model(3, n + 2), observed(3, n + 2);
    for (int i = 0; i < n + 2; ++i) {
      model.col(i) = RandomVector(&rng, 150.0);  // helmet-sized marker cloud
      observed.col(i) = truth * model.col(i);
    }
    // Two gaps: one in observed (occluded), one in the model (never seen).
    observed(1, n) = kNaN;
    model(0, n + 1) = kNaN;
    double rms = -1.0;
    const std::optional<RigidTransform> fit = FitRigidTransform(model, observed, &rms);
    ASSERT_TRUE(fit.has_value()) << "trial " << trial;
    // Exact data: the fit is exact to rounding of mm-sized coordinates (≈ 1e-12 mm);
    // the worst conditioned random 3-marker sets amplify it by ≲ 1e3.
    EXPECT_LT((fit->R - truth.R).norm(), 1e-9) << "trial " << trial;
    EXPECT_LT((fit->t - truth.t).norm(), 1e-7) << "trial " << trial;
    EXPECT_NEAR(fit->R.determinant(), 1.0, 1e-12);
    EXPECT_LT(rms, 1e-8);
  }
}

TEST(FitRigidTransformTest, PlanarMarkersGiveProperRotation) {
  // Coplanar markers (all 3-marker sets are) make H rank 2; the reflection fix must
  // still return the true proper rotation.
  std::mt19937 rng(5);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const RigidTransform truth = RandomTransform(&rng);
    Eigen::Matrix3Xd model(3, 5), observed(3, 5);
    for (int i = 0; i < 5; ++i) {
      model.col(i) = RandomVector(&rng, 100.0);
      model(2, i) = 20.0;  // plane z = 20 mm
      observed.col(i) = truth * model.col(i);
    }
    const std::optional<RigidTransform> fit = FitRigidTransform(model, observed);
    ASSERT_TRUE(fit.has_value());
    EXPECT_NEAR(fit->R.determinant(), 1.0, 1e-12);
    EXPECT_LT((fit->R - truth.R).norm(), 1e-9);  // as above: rounding, conditioning
  }
}

// Σ|T mᵢ − oᵢ|² over all columns (no gaps in these tests).
double Cost(const RigidTransform& t,
            const Eigen::Matrix3Xd& m,
            const Eigen::Matrix3Xd& o) {
  return (((t.R * m).colwise() + t.t) - o).squaredNorm();
}

TEST(FitRigidTransformTest, NoisyFitIsTheLeastSquaresOptimum) {
  // Independent truth: the returned pose is a minimum — every small rotation or
  // translation away from it raises the cost — and rms is the cost it reports.
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0.0, 1.0);  // 1 mm, VICON-class
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const RigidTransform truth = RandomTransform(&rng);
    const int n = 4 + trial % 5;
    Eigen::Matrix3Xd model(3, n), observed(3, n);
    for (int i = 0; i < n; ++i) {
      model.col(i) = RandomVector(&rng, 150.0);
      observed.col(i) =
          truth * model.col(i) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    }
    double rms = 0.0;
    const std::optional<RigidTransform> fit = FitRigidTransform(model, observed, &rms);
    ASSERT_TRUE(fit.has_value());
    const double cost = Cost(*fit, model, observed);
    EXPECT_NEAR(rms, std::sqrt(cost / n), 1e-12 * (1.0 + rms));
    // Perturbations of 1e-3 rad / 1e-3 mm change the cost by a second-order amount
    // ≥ ~n·(100 mm·1e-3)²·(small) > 0 at a strict minimum; rounding of the cost is
    // ≈ 1e-16·n·150² — far below, so any decrease means "not the optimum".
    for (int axis = 0; axis < 3; ++axis) {
      for (double sign : {-1.0, 1.0}) {
        RigidTransform rotated = *fit;
        rotated.R = RotationAboutAxis(Eigen::Vector3d::Unit(axis), sign * 1e-3) * fit->R;
        rotated.t = fit->t;
        // Rotate about the observed centroid so translation stays optimal.
        const Eigen::Vector3d c = observed.rowwise().mean();
        rotated.t = c + RotationAboutAxis(Eigen::Vector3d::Unit(axis), sign * 1e-3) *
                            (fit->t - c);
        EXPECT_GE(Cost(rotated, model, observed), cost);
        RigidTransform shifted = *fit;
        shifted.t += sign * 1e-3 * Eigen::Vector3d::Unit(axis);
        EXPECT_GE(Cost(shifted, model, observed), cost);
      }
    }
    // And it beats the truth (which is one candidate of the minimisation).
    EXPECT_LE(cost, Cost(truth, model, observed) * (1.0 + 1e-12));
  }
}

TEST(FitRigidTransformTest, MirroredDataStillGivesRotation) {
  // Observed = mirror image of a non-planar model: plain V Uᵀ would be a reflection.
  Eigen::Matrix3Xd model(3, 4);
  model << 0, 100, 0, 0,  //
      0, 0, 100, 0,       //
      0, 0, 0, 100;
  Eigen::Matrix3Xd observed = model;
  observed.row(2) *= -1.0;  // reflect in z
  double rms = 0.0;
  const std::optional<RigidTransform> fit = FitRigidTransform(model, observed, &rms);
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->R.determinant(), 1.0, 1e-12);
  EXPECT_GT(rms, 1.0);  // a mirror image cannot be reached by a rigid motion
}

TEST(FitRigidTransformTest, RejectsDegenerateConfigurations) {
  Eigen::Matrix3Xd two(3, 2);
  two << 0, 1, 0, 0, 0, 0;
  EXPECT_FALSE(FitRigidTransform(two, two).has_value());  // fewer than 3

  Eigen::Matrix3Xd collinear(3, 4);
  collinear << 0, 10, 20, 35,  //
      0, 10, 20, 35,           //
      5, 5, 5, 5;
  EXPECT_FALSE(FitRigidTransform(collinear, collinear).has_value());

  Eigen::Matrix3Xd coincident = Eigen::Matrix3Xd::Constant(3, 4, 1234.5);
  EXPECT_FALSE(FitRigidTransform(coincident, coincident).has_value());

  // Three good markers but one is a gap → only 2 visible.
  Eigen::Matrix3Xd model(3, 3);
  model << 0, 100, 0,  //
      0, 0, 100,       //
      0, 0, 0;
  Eigen::Matrix3Xd observed = model;
  observed(0, 2) = kNaN;
  EXPECT_FALSE(FitRigidTransform(model, observed).has_value());
  EXPECT_TRUE(FitRigidTransform(model, model).has_value());

  // Nearly collinear: off the line by 1e-4 of the extent (above the 1e-6 threshold) is
  // accepted; by 1e-8 (below it) is rejected.
  Eigen::Matrix3Xd thin = model;
  thin(1, 2) = 1e-2;  // σ₂/σ₁ ≈ 1e-4
  EXPECT_TRUE(FitRigidTransform(thin, thin).has_value());
  thin(1, 2) = 1e-6;  // σ₂/σ₁ ≈ 1e-8
  EXPECT_FALSE(FitRigidTransform(thin, thin).has_value());

  EXPECT_FALSE(FitRigidTransform(model, two).has_value());  // column counts differ
}

TEST(ProjectPointOnLineTest, HandDerivedAndPerpendicular) {
  EXPECT_EQ(ProjectPointOnLine({1, 2, 3}, {0, 0, 0}, {5, 0, 0}),
            Eigen::Vector3d(1, 0, 0));
  // Line through (0,0,0) and (1,1,0); p = (2,0,7): foot = ((2·1+0)/2)(1,1,0) = (1,1,0).
  EXPECT_EQ(ProjectPointOnLine({2, 0, 7}, {0, 0, 0}, {1, 1, 0}),
            Eigen::Vector3d(1, 1, 0));
  EXPECT_EQ(ProjectPointOnLine({2, 0, 7}, {4, 4, 4}, {4, 4, 4}),
            Eigen::Vector3d(4, 4, 4));
  std::mt19937 rng(7);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const Eigen::Vector3d p = RandomVector(&rng, 500), a = RandomVector(&rng, 500),
                          b = RandomVector(&rng, 500);
    const Eigen::Vector3d f = ProjectPointOnLine(p, a, b);
    // Relative rounding of products of O(500) numbers: 1e-16 · 500² · few.
    EXPECT_LT(std::abs((p - f).dot(b - a)), 1e-8);
    EXPECT_LT((f - a).cross(b - a).norm(), 1e-8);  // on the line
  }
}

TEST(WandTipTest, HandDerived) {
  EXPECT_EQ(WandTip({0, 0, 0}, {100, 0, 0}, 50.0), Eigen::Vector3d(150, 0, 0));
  // W1 = (10, 10, 10), W2 = (10, 13, 14): unit (0, 3, 4)/5; tip = W2 + 25·(0, .6, .8).
  const Eigen::Vector3d tip = WandTip({10, 10, 10}, {10, 13, 14}, 25.0);
  EXPECT_LT((tip - Eigen::Vector3d(10, 28, 34)).norm(), 1e-12);
  EXPECT_TRUE(WandTip({1, 1, 1}, {1, 1, 1}, 10.0).hasNaN());
  EXPECT_TRUE(WandTip({1, kNaN, 1}, {1, 1, 1}, 10.0).hasNaN());
}

TEST(FrameFromCrossTest, HandDerived) {
  // O = (10, 20, 30), X along +x, Y in the xy plane (+y side, not perpendicular to x):
  // x̂ = (1,0,0), ẑ = x̂ × (1,7,0) normalised = (0,0,1), ŷ = (0,1,0).
  const std::optional<RigidTransform> t =
      FrameFromCross({10, 20, 30}, {15, 20, 30}, {11, 27, 30});
  ASSERT_TRUE(t.has_value());
  EXPECT_LT((t->R - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_EQ(t->t, Eigen::Vector3d(10, 20, 30));
  // Cross turned +90° about z: X on world +y, Y on world −x.
  const std::optional<RigidTransform> turned =
      FrameFromCross({0, 0, 0}, {0, 200, 0}, {-150, 30, 0});
  ASSERT_TRUE(turned.has_value());
  Eigen::Matrix3d expected;
  expected << 0, -1, 0,  //
      1, 0, 0,           //
      0, 0, 1;
  EXPECT_LT((turned->R - expected).norm(), 1e-15);
}

TEST(FrameFromCrossTest, RecoversRandomPosesAndRejectsDegenerate) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> arm(50.0, 300.0), along(-100.0, 100.0);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const RigidTransform truth = RandomTransform(&rng);
    const Eigen::Vector3d o = truth * Eigen::Vector3d::Zero();
    const Eigen::Vector3d x = truth * Eigen::Vector3d(arm(rng), 0, 0);
    const Eigen::Vector3d y = truth * Eigen::Vector3d(along(rng), arm(rng), 0);
    const std::optional<RigidTransform> t = FrameFromCross(o, x, y);
    ASSERT_TRUE(t.has_value());
    // Positions O(2000 mm), arms ≥ 50 mm: direction rounding ≈ 1e-16·2000/50.
    EXPECT_LT((t->R - truth.R).norm(), 1e-12);
    EXPECT_LT((t->t - truth.t).norm(), 1e-12 * (1.0 + truth.t.norm()));
  }
  EXPECT_FALSE(FrameFromCross({0, 0, 0}, {0, 0, 0}, {0, 1, 0}).has_value());
  EXPECT_FALSE(FrameFromCross({0, 0, 0}, {1, 0, 0}, {0, 0, 0}).has_value());
  EXPECT_FALSE(FrameFromCross({0, 0, 0}, {1, 0, 0}, {-5, 0, 0}).has_value());
  EXPECT_FALSE(FrameFromCross({0, 0, 0}, {1, 0, 0}, {kNaN, 1, 0}).has_value());
}

}  // namespace
}  // namespace shct
