// calibrate-so's per-trial geometry (so/so_poses.h) and the gravity spread
// (estimators/channel_fit.h DirectionSpread) against hand-derived values.
#include "so/so_poses.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>  // operatorNorm()
#include <algorithm>
#include <cmath>
#include <cstdio>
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
  const auto accel = so::PoseAccelerations(poses, valid, rate_hz, no_filter);
  ASSERT_EQ(accel.size(), n);
  const double gain = (2.0 - 2.0 * std::cos(w * h)) / (h * h);
  for (size_t f = 1; f + 1 < n; ++f) {
    const Eigen::Vector3d p = poses[f]->R * r;  // about the fixed origin
    // Rounding: ~1e-16 of 100 mm over h² = 2.5e-5 s², times a few terms: ~1e-8 mm/s².
    EXPECT_LT((accel[f].At(r) + gain * p).norm(), 1e-6) << f;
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
  const auto accel = so::PoseAccelerations(poses, valid, rate_hz, no_filter);
  // Rounding: positions ~100 mm over h² = 2.5e-5 s²: ~1e-8 mm/s².
  for (size_t f = 1; f + 1 < n; ++f)
    EXPECT_LT(accel[f].At(Eigen::Vector3d(0.0, 80.0, 40.0)).norm(), 1e-6) << f;
}

// ---- The SO-motion frame pipeline (so::MotionFrames) ----

// A helmet of four markers (mm, {H}; not coplanar) and a so_motion trial of its poses.
const std::vector<std::string> kNames = {"H1", "H2", "H3", "H4"};
Eigen::Matrix3Xd MarkerModel() {
  Eigen::Matrix3Xd m(3, 4);
  m << 100.0, 0.0, 0.0, 60.0,  //
      0.0, 100.0, 0.0, 60.0,   //
      0.0, 0.0, 100.0, 60.0;
  return m;
}
Trial MotionTrial(const std::vector<RigidTransform>& poses, double rate_hz) {
  const Eigen::Matrix3Xd model = MarkerModel();
  Trial trial;
  std::vector<double> t(poses.size());
  for (size_t f = 0; f < poses.size(); ++f) t[f] = f / rate_hz;
  trial.SetColumn("t", t);
  trial.sample_rate_hz = rate_hz;
  for (size_t k = 0; k < kNames.size(); ++k) {
    std::vector<Eigen::Vector3d> p(poses.size());
    for (size_t f = 0; f < poses.size(); ++f) p[f] = poses[f] * model.col(k);
    SetMarker(&trial, kNames[k], p);
  }
  return trial;
}

// A steady rotation about z of {0} at ω with the origin of {H} fixed: ö = 0 and
// R̈ = R F(ω ẑ)², whose spectral norm is ω² (F(ω ẑ)² = −ω² diag(1, 1, 0)); a point of
// the ball on its rim in the plane of rotation has the centripetal ω² ρ, so the ball's
// bound |ö| + ‖R̈‖₂ ρ is attained: with ω² ρ = 500 mm/s² (ρ = 200 mm, 0.25 Hz at
// 200 Hz, 10 s) every interior frame is a bump at a threshold of 450 and none at 550.
// (The Frobenius norm, √2 ω², would have dropped them all at 550 too: refine's old rule.)
// What the filter and the differences change: the 4th-order 2 Hz low-pass passes
// 0.25 Hz to 1 − 6e-8 and the central second difference gives ω²(1 − ω²h²/12 =
// 1 − 5e-6), and the filter's edge handling biases R̈ by up to 5.6 % at the first and
// last frames kept (measured; models/filters.h: within 1 % only from ≈ 2 f_s/f_c
// samples on): all inside the ±10 % margins. Edges: ceil(f_s/f_c) = 100 frames at each
// end, dropped whenever p̈ is read (compensation or a finite bump threshold), kept
// when neither.
TEST(SoMotionFrames, EdgesAndBumpsByTheBallBound) {
  const double rate_hz = 200.0, rho = 200.0;
  const double w = std::sqrt(500.0 / rho);
  const size_t n = 2000;
  std::vector<RigidTransform> poses(n);
  for (size_t f = 0; f < n; ++f) {
    poses[f].R = RotationAboutAxis(Eigen::Vector3d::UnitZ(), w * f / rate_hz);
    poses[f].t = Eigen::Vector3d(0.0, 0.0, 1000.0);
  }
  const Trial trial = MotionTrial(poses, rate_hz);
  so::MotionFrameRules rules;  // 4th order, 2 Hz; fit rms 3 mm; min 10 frames
  rules.inertial_radius_mm = rho;

  rules.max_inertial_acceleration_mm_s2 = 550.0;
  so::FrameCounts counts;
  StatusOr<std::vector<so::MotionFrame>> kept =
      so::MotionFrames(trial, "so_motion.csv", kNames, MarkerModel(), rules, &counts);
  ASSERT_TRUE(kept.ok()) << kept.status().message();
  EXPECT_EQ(counts.frames, n);
  EXPECT_EQ(counts.edges, 200u);
  EXPECT_EQ(counts.inertial, 0u);
  EXPECT_EQ(counts.used, n - 200);
  ASSERT_EQ(kept->size(), n - 200);
  EXPECT_EQ(kept->front().frame, 100u);
  EXPECT_EQ(kept->back().frame, n - 101);
  std::printf("  ball bound at the middle frame: %.4f mm/s² (ω² ρ = 500)\n",
              (*kept)[kept->size() / 2].acceleration.rotation_s2.operatorNorm() * rho);
  Eigen::Matrix3d F2 = Eigen::Matrix3d::Zero();
  F2(0, 0) = F2(1, 1) = -w * w;
  for (const so::MotionFrame& m : *kept) {
    // The pose is the fit's (noise-free: rounding of ~1000 mm coordinates); ö = 0 (a
    // constant passes the filter exactly); R̈ is R F(ω)² to the edge bias (measured,
    // the largest of each 100 frames: 5.6 % of ω² from f_s/f_c = 100 frames from an
    // end, 0.43 % from 200, 0.031 % from 300, 2.4e-5 from 400), and from 500 on to the
    // differences' 5.2e-6 and the filter's (7.5e-6 measured).
    EXPECT_LT((m.world_from_helmet.R - poses[m.frame].R).norm(), 1e-9);
    EXPECT_LT(m.acceleration.origin_mm_s2.norm(), 1e-6);
    const size_t from_end = std::min(m.frame, n - 1 - m.frame);
    // The measured profile, by 100 frames from the end, with 1.5× of room.
    const double tolerance = from_end < 200   ? 0.06
                             : from_end < 300 ? 6.5e-3
                             : from_end < 400 ? 5e-4
                             : from_end < 500 ? 4e-5
                                              : 1.2e-5;
    EXPECT_LT((m.acceleration.rotation_s2 - poses[m.frame].R * F2).norm(),
              tolerance * w * w)
        << m.frame;
  }

  rules.max_inertial_acceleration_mm_s2 = 450.0;
  counts = so::FrameCounts();
  kept = so::MotionFrames(trial, "so_motion.csv", kNames, MarkerModel(), rules, &counts);
  ASSERT_FALSE(kept.ok());  // nothing left: every interior frame is a bump
  EXPECT_EQ(counts.inertial, n - 200);
  EXPECT_NE(kept.status().message().find("so_motion.csv"), std::string::npos);
  EXPECT_NE(kept.status().message().find("1800 inertial acceleration too large"),
            std::string::npos)
      << kept.status().message();

  // The quasi-static model without a bump test reads no p̈: the edges are kept. With a
  // bump test they are not (the odd extension would hide a bump there).
  rules.inertial_compensation = false;
  rules.max_inertial_acceleration_mm_s2 = INFINITY;
  counts = so::FrameCounts();
  kept = so::MotionFrames(trial, "so_motion.csv", kNames, MarkerModel(), rules, &counts);
  ASSERT_TRUE(kept.ok()) << kept.status().message();
  EXPECT_EQ(kept->size(), n);
  EXPECT_EQ(counts.edges, 0u);
  rules.max_inertial_acceleration_mm_s2 = 550.0;
  counts = so::FrameCounts();
  kept = so::MotionFrames(trial, "so_motion.csv", kNames, MarkerModel(), rules, &counts);
  ASSERT_TRUE(kept.ok()) << kept.status().message();
  EXPECT_EQ(counts.edges, 200u);
}

// Constant-velocity translation at a fixed attitude, unfiltered, with every marker
// occluded for 10 frames and one marker jumped 30 mm in one frame (fit rms ≈ 11 mm >
// 3 mm): those 11 frames are counted (no_fit, fit_rms) and not kept, the pose is bridged
// linearly over them, which is exact for this motion, so p̈ = 0 at every kept frame and
// no frame is a bump even at a threshold of 1 mm/s² (rounding: ~1e-8 mm/s²).
TEST(SoMotionFrames, GapsAndBadFitsAreCountedAndBridged) {
  const double rate_hz = 200.0;
  const size_t n = 100;
  std::vector<RigidTransform> poses(n);
  for (size_t f = 0; f < n; ++f) {
    poses[f].R = RotationAboutAxis(Eigen::Vector3d(1, 2, 3).normalized(), 0.4);
    poses[f].t = Eigen::Vector3d(5.0, -3.0, 1000.0) +
                 Eigen::Vector3d(40.0, 20.0, -10.0) * (static_cast<double>(f) / rate_hz);
  }
  Trial trial = MotionTrial(poses, rate_hz);
  for (const std::string& m : kNames)
    for (const char* c : {"_x", "_y", "_z"})
      for (size_t f = 40; f < 50; ++f) trial.MutableColumn(m + c)[f] = kNaN;
  trial.MutableColumn("H2_z")[70] += 30.0;
  so::MotionFrameRules rules;
  rules.differentiation = LowPassOptions{/*order=*/0, /*cutoff_hz=*/0.0};
  rules.max_inertial_acceleration_mm_s2 = 1.0;
  so::FrameCounts counts;
  StatusOr<std::vector<so::MotionFrame>> kept =
      so::MotionFrames(trial, "so_motion.csv", kNames, MarkerModel(), rules, &counts);
  ASSERT_TRUE(kept.ok()) << kept.status().message();
  EXPECT_EQ(counts.no_fit, 10u);
  EXPECT_EQ(counts.fit_rms, 1u);
  EXPECT_EQ(counts.edges, 0u);  // no filter, no edge
  EXPECT_EQ(counts.inertial, 0u);
  ASSERT_EQ(kept->size(), n - 11);
  for (const so::MotionFrame& m : *kept) {
    EXPECT_FALSE((m.frame >= 40 && m.frame < 50) || m.frame == 70) << m.frame;
    EXPECT_LT((m.world_from_helmet.t - poses[m.frame].t).norm(), 1e-9);
    EXPECT_LT(m.acceleration.At(Eigen::Vector3d(80.0, 0.0, 40.0)).norm(), 1e-6)
        << m.frame;
  }
}

}  // namespace
}  // namespace shct
