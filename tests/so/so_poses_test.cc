// calibrate-so's per-trial geometry (so/so_poses.h) and the gravity spread
// (estimators/channel_fit.h DirectionSpread) against hand-derived values.
#include "so/so_poses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "estimators/channel_fit.h"
#include "models/geometry.h"

namespace shct {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void SetMarker(Trial* trial,
               const std::string& name,
               const std::vector<Eigen::Vector3d>& p) {
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v(p.size());
    for (size_t f = 0; f < p.size(); ++f) v[f] = p[f][c];
    trial->SetColumn(name + "_" + std::string(1, "xyz"[c]), v);
  }
}

TEST(DirectionSpread, SixAxesAndAPlane) {
  // ±x, ±y, ±z: mean 0, covariance (1/6) Σ u uᵀ = I/3, so sqrt(λ_min) = 1/√3.
  const std::vector<Eigen::Vector3d> axes = {
      Eigen::Vector3d::UnitX(),  -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
      -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),  -Eigen::Vector3d::UnitZ()};
  EXPECT_NEAR(DirectionSpread(axes).first, 1.0 / std::sqrt(3.0), 1e-15);
  // ±x, ±y only: covariance diag(1/2, 1/2, 0); the unexcited direction is ±z.
  const std::vector<Eigen::Vector3d> plane(axes.begin(), axes.begin() + 4);
  const auto [spread, weakest] = DirectionSpread(plane);
  EXPECT_NEAR(spread, 0.0, 1e-15);
  EXPECT_NEAR(std::abs(weakest.z()), 1.0, 1e-15);
}

// A helmet marker at m_H seen through the cross of a rotated, shifted helmet: every
// usable frame gives m_H back; a cross gap and a jumped marker are counted, not used.
TEST(SoPoses, MarkersInHelmetFromTheCross) {
  const Eigen::Matrix3d R = RotationAboutAxis(Eigen::Vector3d(1, 2, 3).normalized(), 0.7);
  const Eigen::Vector3d o(10.0, -20.0, 300.0);
  const Eigen::Vector3d m_h(50.0, 60.0, 120.0);
  const size_t n = 20;
  std::vector<Eigen::Vector3d> cross_o(n, o), cross_x(n, o + 100.0 * R.col(0)),
      cross_y(n, o + 80.0 * R.col(1)), marker(n, R * m_h + o);
  cross_x[3] = Eigen::Vector3d::Constant(kNaN);  // cross gap: frame not used
  marker[7] += Eigen::Vector3d(0.0, 0.0, 50.0);  // 50 mm jump > 5 mm: outlier
  Trial trial;
  trial.SetColumn("t", std::vector<double>(n, 0.0));
  SetMarker(&trial, so::kCrossO, cross_o);
  SetMarker(&trial, so::kCrossX, cross_x);
  SetMarker(&trial, so::kCrossY, cross_y);
  SetMarker(&trial, "H1", marker);
  so::FrameCounts counts;
  const std::vector<std::vector<Eigen::Vector3d>> samples =
      so::MarkersInHelmet(trial, {"H1"}, /*max_point_deviation_mm=*/5.0, &counts);
  EXPECT_EQ(counts.frames, n);
  EXPECT_EQ(counts.point_gap, 1u);
  EXPECT_EQ(counts.used, n - 1);
  EXPECT_EQ(counts.outliers, 1u);
  ASSERT_EQ(samples.size(), 1u);
  ASSERT_EQ(samples[0].size(), n - 2);
  // Rounding only: a few ulp of the 300 mm coordinates through R and Rᵀ.
  for (const Eigen::Vector3d& s : samples[0]) EXPECT_LT((s - m_h).norm(), 1e-9);
}

// Uniform rotation about z, site r = (100, 0, 0) mm: p = 100 (cos ωt, sin ωt, 0) and,
// unfiltered, the central second difference is exactly −(2 − 2 cos ωh)/h² p
// (models/filters.h) at every interior frame.
TEST(SoPoses, SiteAccelerationsOfAUniformRotation) {
  const double rate_hz = 200.0, h = 1.0 / rate_hz, w = 2.0 * M_PI * 0.5;
  const size_t n = 400;
  std::vector<std::optional<RigidTransform>> poses(n);
  for (size_t f = 0; f < n; ++f) {
    RigidTransform T;
    T.R = RotationAboutAxis(Eigen::Vector3d::UnitZ(), w * f * h);
    T.t = Eigen::Vector3d(1.0, 2.0, 3.0);
    poses[f] = T;
  }
  const std::vector<bool> valid(n, true);
  const Eigen::Vector3d r(100.0, 0.0, 0.0);
  const LowPassOptions no_filter{/*order=*/0, /*cutoff_hz=*/0.0};
  const auto accel = so::SiteAccelerations(poses, valid, {r}, rate_hz, no_filter);
  ASSERT_EQ(accel.size(), 1u);
  const double gain = (2.0 - 2.0 * std::cos(w * h)) / (h * h);
  for (size_t f = 1; f + 1 < n; ++f) {
    const Eigen::Vector3d p = poses[f]->R * r;  // about the fixed origin
    // Rounding: ~1e-16 of 100 mm over h² = 2.5e-5 s², times a few terms: ~1e-8 mm/s².
    EXPECT_LT((accel[0][f] + gain * p).norm(), 1e-6) << f;
  }
}

// Constant-velocity translation with a 10-frame pose gap: the linear bridge is exact,
// so p̈ = 0 everywhere inside, bridged frames included.
TEST(SoPoses, SiteAccelerationsBridgeAPoseGap) {
  const double rate_hz = 200.0;
  const size_t n = 100;
  std::vector<std::optional<RigidTransform>> poses(n);
  std::vector<bool> valid(n, true);
  for (size_t f = 0; f < n; ++f) {
    if (f >= 40 && f < 50) {
      valid[f] = false;
      continue;
    }
    RigidTransform T;
    T.R = RotationAboutAxis(Eigen::Vector3d::UnitX(), 0.3);
    T.t = Eigen::Vector3d(5.0, -3.0, 1.0) * (static_cast<double>(f) / rate_hz);
    poses[f] = T;
  }
  const LowPassOptions no_filter{/*order=*/0, /*cutoff_hz=*/0.0};
  const auto accel = so::SiteAccelerations(
      poses, valid, {Eigen::Vector3d(0.0, 80.0, 40.0)}, rate_hz, no_filter);
  // Rounding: positions ~100 mm over h² = 2.5e-5 s²: ~1e-8 mm/s².
  for (size_t f = 1; f + 1 < n; ++f) EXPECT_LT(accel[0][f].norm(), 1e-6) << f;
}

}  // namespace
}  // namespace shct
