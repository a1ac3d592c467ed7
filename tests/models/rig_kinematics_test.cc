#include "models/rig_kinematics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/units.h"

namespace shct {
namespace {

constexpr int kNumTrials = 1000;
constexpr double kG = 9810.0;

Eigen::Vector3d RandomVector(std::mt19937* rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
}

Eigen::Vector3d RandomUnit(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(*rng), n(*rng), n(*rng)).normalized();
}

RevoluteJoint Joint(const Eigen::Vector3d& axis,
                    const Eigen::Vector3d& point,
                    const std::string& encoder,
                    double zero_deg = 0.0) {
  RevoluteJoint j;
  j.axis = axis;
  j.point_mm = point;
  j.encoder = encoder;
  j.zero_deg = zero_deg;
  return j;
}

TEST(RigKinematicsTest, PendulumHandDerived) {
  // MP: axis x through p = (0, 0, 500); helmet origin L = 700 mm below the pivot and
  // 80 mm along the axis; mount turned +90° about z (x_H along link y).
  // Link frame (R_x(θ) = [1 0 0; 0 c −s; 0 s c]): o − p = R_x(θ)(80, 0, −L), so
  //   ω = θ̇ x,  ω̇ = θ̈ x,  a₀ = θ̈ L (0, c, s) + θ̇² L (0, −s, c)   (tangential,
  //   centripetal)
  // and in link-N coordinates (Rₓᵀ): a₀ = (0, Lθ̈, Lθ̇²), −g = g₀ Rₓᵀ z = g₀ (0, s, c).
  // R_mountᵀ maps link (u, v, w) to H (v, −u, w).
  RigDescription rig;
  rig.joints.push_back(
      Joint(Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 0, 500), "enc_1"));
  rig.mount.rotation = RotationAboutAxis(Eigen::Vector3d::UnitZ(), 0.5 * kPi);
  rig.mount.origin_mm = Eigen::Vector3d(80, 0, 500 - 700);
  const double l = 700.0;
  const RigKinematics kin(rig);
  ASSERT_EQ(kin.joints(), 1u);
  for (double th : {0.0, 0.3, -1.1, 2.5}) {
    const double thd = 1.7, thdd = -4.2;
    const RigState s = kin.Evaluate(&th, &thd, &thdd);
    const double c = std::cos(th), sn = std::sin(th);
    const Eigen::Vector3d w_link(thd, 0, 0), wd_link(thdd, 0, 0);
    const Eigen::Vector3d a_link(0, l * thdd + kG * sn, l * thd * thd + kG * c);
    auto to_h = [](const Eigen::Vector3d& v) {
      return Eigen::Vector3d(v.y(), -v.x(), v.z());
    };
    // Rounding only: products of O(1e4) numbers, ≈ 1e-12 relative.
    EXPECT_LT((s.omega_in_helmet - to_h(w_link)).norm(), 1e-13);
    EXPECT_LT((s.omegadot_in_helmet - to_h(wd_link)).norm(), 1e-13);
    EXPECT_LT((s.a0_minus_g_in_helmet - to_h(a_link)).norm(), 1e-9);
    EXPECT_LT((s.world_from_helmet.t - Eigen::Vector3d(80, l * sn, 500 - l * c)).norm(),
              1e-12);
  }
  // At rest upright: the accelerometer-style reading is +g₀ along z_H.
  const double zero = 0.0;
  const RigState rest = kin.Evaluate(&zero, &zero, &zero);
  EXPECT_LT((rest.a0_minus_g_in_helmet - Eigen::Vector3d(0, 0, kG)).norm(), 1e-12);
}

TEST(RigKinematicsTest, TwoJointCoriolisHandDerived) {
  // Joint 1 about world z, joint 2 about link-1 x, both through the origin; helmet at
  // (0, 0, −L). At θ = 0 with θ̇ = (a, b), θ̈ = 0 (all in {0} since R = I):
  //   ω = (b, 0, a),  ω̇ = ω₁ × (x b) = a z × b x = (0, ab, 0),
  //   a₀ = ω̇ × o + ω × (ω × o) = (−2abL, 0, b²L)   (Coriolis 2 Ω × v_rel along −x).
  RigDescription rig;
  rig.joints.push_back(Joint(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero(), "enc_1"));
  rig.joints.push_back(Joint(Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), "enc_2"));
  const double l = 600.0, a = 1.5, b = -2.0;
  rig.mount.origin_mm = Eigen::Vector3d(0, 0, -l);
  const RigKinematics kin(rig);
  const double th[2] = {0.0, 0.0}, thd[2] = {a, b}, thdd[2] = {0.0, 0.0};
  const RigState s = kin.Evaluate(th, thd, thdd);
  EXPECT_LT((s.omega_in_helmet - Eigen::Vector3d(b, 0, a)).norm(), 1e-14);
  EXPECT_LT((s.omegadot_in_helmet - Eigen::Vector3d(0, a * b, 0)).norm(), 1e-14);
  EXPECT_LT((s.a0_minus_g_in_helmet - Eigen::Vector3d(-2 * a * b * l, 0, b * b * l + kG))
                .norm(),
            1e-10);
}

TEST(RigKinematicsTest, JointAngleAndNoJoints) {
  RigDescription rig;
  rig.joints.push_back(
      Joint(Eigen::Vector3d(0, 2, 0), Eigen::Vector3d::Zero(), "enc_1", 10));
  const RigKinematics kin(rig);
  EXPECT_NEAR(kin.JointAngle(0, 100.0), 0.5 * kPi, 1e-15);  // (100 − 10)°
  // The (non-unit) axis (0, 2, 0) is normalised: 90° about y takes z to x.
  const double th = 0.5 * kPi;
  EXPECT_LT(
      (kin.Pose(&th).R * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(),
      1e-15);

  RigDescription so;  // no joints: the mount is the pose, the rig is at rest
  so.mount.origin_mm = Eigen::Vector3d(1, 2, 3);
  const RigState s = RigKinematics(so).Evaluate(nullptr, nullptr, nullptr);
  EXPECT_EQ(s.world_from_helmet.t, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(s.omega_in_helmet, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.a0_minus_g_in_helmet, Eigen::Vector3d(0, 0, kG));
}

// A random double pendulum and a smooth joint trajectory θₖ(t) = cₖ + Aₖ sin(wₖ t + φₖ),
// Aₖ ≤ 1 rad, wₖ ≤ 2π rad/s: |θ̇ₖ| ≤ 6.3 rad/s, |θ̈ₖ| ≤ 40 rad/s² (a brisk DP swing).
struct RandomDp {
  RigDescription rig;
  double c[2], amp[2], w[2], phi[2];

  explicit RandomDp(std::mt19937* rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < 2; ++k) {
      rig.joints.push_back(Joint(RandomUnit(rng), RandomVector(rng, 500.0),
                                 "enc_" + std::to_string(k + 1),
                                 360.0 * u(*rng) - 180.0));
      c[k] = kPi * (2.0 * u(*rng) - 1.0);
      amp[k] = u(*rng);
      w[k] = 2.0 * kPi * u(*rng);
      phi[k] = 2.0 * kPi * u(*rng);
    }
    rig.mount.rotation = Eigen::AngleAxisd(kPi * (2.0 * u(*rng) - 1.0), RandomUnit(rng))
                             .toRotationMatrix();
    rig.mount.origin_mm = RandomVector(rng, 800.0);
  }
  void At(double t, double* th, double* thd, double* thdd) const {
    for (int k = 0; k < 2; ++k) {
      th[k] = c[k] + amp[k] * std::sin(w[k] * t + phi[k]);
      thd[k] = amp[k] * w[k] * std::cos(w[k] * t + phi[k]);
      thdd[k] = -amp[k] * w[k] * w[k] * std::sin(w[k] * t + phi[k]);
    }
  }
  RigState State(const RigKinematics& kin, double t) const {
    double th[2], thd[2], thdd[2];
    At(t, th, thd, thdd);
    return kin.Evaluate(th, thd, thdd);
  }
  RigidTransform PoseAt(const RigKinematics& kin, double t) const {
    double th[2], thd[2], thdd[2];
    At(t, th, thd, thdd);
    return kin.Pose(th);
  }
};

TEST(RigKinematicsTest, RandomDoublePendulumMatchesNumericalDifferentiation) {
  // Truth by central differences of the pose along t (Pose never looks at θ̇, θ̈).
  // Bounds for this trajectory family: |ω| ≤ 12.6 rad/s; every third time derivative
  // of R or ω_H is a sum of products worth ≲ |ω|⁴ ≈ 2.5e4 in norm; the fourth
  // derivative of a point at ≲ 2000 mm from the axes ≲ 2000·|ω|⁴ ≈ 5e7 mm/s⁴.
  //  * first derivatives, step h1 = 1e-5 s: truncation h1²/6·2.5e4 = 4e-7, rounding
  //    eps/h1 ≈ 2e-11  →  tolerance 2e-6 (rad/s, rad/s²).
  //  * second derivatives, step h2 = 2e-5 s: truncation h2²/12·5e7 = 1.7e-3 mm/s²;
  //    rounding: positions from Pose carry δ ≈ 10 eps·2000 mm ≈ 4e-12 mm (a dozen
  //    products and sums), amplified by 4/h2² → 4e-2 mm/s²  →  tolerance 5e-2 mm/s²
  //    (accelerations here reach ~1e5 mm/s²; a missing Coriolis or centripetal term
  //    would be off by ~1e3–1e4).
  const double h1 = 1e-5, h2 = 2e-5;
  const double kRateTol = 2e-6, kAccelTol = 5e-2;
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> time(0.0, 2.0);
  const Eigen::Vector3d g(0, 0, -kG);
  for (int trial = 0; trial < kNumTrials; ++trial) {
    const RandomDp dp(&rng);
    const RigKinematics kin(dp.rig);
    const double t = time(rng);
    const RigState s = dp.State(kin, t);
    const RigidTransform pose = dp.PoseAt(kin, t);

    // Pose from Evaluate = Pose (and a proper rotation).
    ASSERT_LT((s.world_from_helmet.R - pose.R).norm(), 1e-15);
    ASSERT_LT((s.world_from_helmet.t - pose.t).norm(), 1e-12);
    ASSERT_NEAR(pose.R.determinant(), 1.0, 1e-12);

    // ω_H = axial(Rᵀ Ṙ).
    const RigidTransform p_plus = dp.PoseAt(kin, t + h1),
                         p_minus = dp.PoseAt(kin, t - h1);
    const Eigen::Matrix3d r_dot = (p_plus.R - p_minus.R) / (2.0 * h1);
    const Eigen::Vector3d w_num = Axial(pose.R.transpose() * r_dot);
    EXPECT_LT((s.omega_in_helmet - w_num).norm(), kRateTol) << "trial " << trial;

    // ω̇_H = d/dt ω_H (ω × ω = 0, see the header).
    const Eigen::Vector3d wd_num =
        (dp.State(kin, t + h1).omega_in_helmet - dp.State(kin, t - h1).omega_in_helmet) /
        (2.0 * h1);
    EXPECT_LT((s.omegadot_in_helmet - wd_num).norm(), kRateTol) << "trial " << trial;

    // (a₀ − g)_H = Rᵀ (ö − g).
    const RigidTransform q_plus = dp.PoseAt(kin, t + h2),
                         q_minus = dp.PoseAt(kin, t - h2);
    const Eigen::Vector3d o_ddot = (q_plus.t - 2.0 * pose.t + q_minus.t) / (h2 * h2);
    const Eigen::Vector3d a_num = pose.R.transpose() * (o_ddot - g);
    EXPECT_LT((s.a0_minus_g_in_helmet - a_num).norm(), kAccelTol) << "trial " << trial;

    // SPEC §3: an accelerometer at r (in {H}) has aᵢ = a₀ + W r, W = F(ω̇) + F(ω)².
    const Eigen::Vector3d r = RandomVector(&rng, 150.0);
    const Eigen::Vector3d x_ddot =
        (q_plus * r - 2.0 * (pose * r) + q_minus * r) / (h2 * h2);
    const Eigen::Vector3d acc_num = pose.R.transpose() * x_ddot;
    const Eigen::Matrix3d f_w = Skew(s.omega_in_helmet);
    const Eigen::Matrix3d w_mat = Skew(s.omegadot_in_helmet) + f_w * f_w;
    const Eigen::Vector3d acc_model =
        s.a0_minus_g_in_helmet + pose.R.transpose() * g + w_mat * r;
    EXPECT_LT((acc_model - acc_num).norm(), kAccelTol) << "trial " << trial;
  }
}

TEST(RigStatesFromTrialTest, SinusoidalEncodersMatchAnalyticDerivatives) {
  // DP trial at fs = 1 kHz with θ₁ = 0.8 sin(2π·1 t), θ₂ = 0.6 sin(2π·1.5 t + 0.4) (rad),
  // stored as degrees plus the zero offsets; default filter (order 4, 20 Hz).
  // Filtered differentiation of a sinusoid at ω (filters.h) errs by the relative
  //   ε₁ = (1 − G) + (ωh)²/6  (θ̇),   ε₂ = (1 − G) + (ωh)²/12  (θ̈),  G = |H(f)|² ≈ 1 −
  //   1e-8,
  // at ω = 2π·1.5, h = 1e-3: ε₁ = 1.5e-5, ε₂ = 7.4e-6. To first order these move ω by
  // δω ≤ ε₁Σ|θ̇ₖ|, ω̇ by ≤ ε₂Σ|θ̈ₖ| + 2ε₁|θ̇₁||θ̇₂| (the Coriolis term ω₁ × a₂θ̇₂), a₀ by
  // ≤ lever·(δω̇ + 2|ω|δω) (lever: largest distance of the helmet origin from a joint
  // point). Tolerances: twice these worst-case sums.
  RigDescription rig;
  rig.path = "dp.yaml";
  rig.joints.push_back(
      Joint(Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, 0, 0), "enc_1", 5));
  rig.joints.push_back(
      Joint(Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, -600), "enc_2", -20));
  rig.mount.origin_mm = Eigen::Vector3d(80, 0, -700);
  const double fs = 1000.0;
  const size_t n = 5000;
  const double amp[2] = {0.8, 0.6}, w[2] = {2 * kPi * 1.0, 2 * kPi * 1.5},
               phi[2] = {0, 0.4};
  Trial trial;
  trial.path = "dp_dynamic.csv";
  trial.sample_rate_hz = fs;
  std::vector<double> t(n), enc[2] = {std::vector<double>(n), std::vector<double>(n)};
  for (size_t i = 0; i < n; ++i) {
    t[i] = i / fs;
    for (int k = 0; k < 2; ++k) {
      enc[k][i] =
          rig.joints[k].zero_deg + kRadToDeg * amp[k] * std::sin(w[k] * t[i] + phi[k]);
    }
  }
  trial.SetColumn("t", t);
  trial.SetColumn("enc_1", enc[0]);
  trial.SetColumn("enc_2", enc[1]);

  const StatusOr<std::vector<RigState>> states =
      RigStatesFromTrial(rig, trial, LowPassOptions{});
  ASSERT_TRUE(states.ok()) << states.status().message();
  ASSERT_EQ(states->size(), n);

  const double h = 1.0 / fs, wh = w[1] * h;
  const double eps1 = 1e-8 + wh * wh / 6.0, eps2 = 1e-8 + wh * wh / 12.0;
  const double sum_thd = amp[0] * w[0] + amp[1] * w[1];
  const double sum_thdd = amp[0] * w[0] * w[0] + amp[1] * w[1] * w[1];
  const double lever = Eigen::Vector3d(80, 0, -700).norm();
  const double tol_w = 2.0 * eps1 * sum_thd;
  const double tol_wd =
      2.0 * (eps2 * sum_thdd + 2.0 * eps1 * (amp[0] * w[0]) * (amp[1] * w[1]));
  const double tol_a = 2.0 * lever * (tol_wd + 2.0 * sum_thd * tol_w);

  const RigKinematics kin(rig);
  // Skip 500 frames at each end: the filters.h edge region is ≈ 2 fs/fc = 100 frames,
  // and the curvature bias beyond it decays (exponentially) below these tolerances.
  for (size_t i = 500; i + 500 < n; ++i) {
    double th[2], thd[2], thdd[2];
    for (int k = 0; k < 2; ++k) {
      th[k] = amp[k] * std::sin(w[k] * t[i] + phi[k]);
      thd[k] = amp[k] * w[k] * std::cos(w[k] * t[i] + phi[k]);
      thdd[k] = -amp[k] * w[k] * w[k] * std::sin(w[k] * t[i] + phi[k]);
    }
    const RigState truth = kin.Evaluate(th, thd, thdd);
    const RigState& s = (*states)[i];
    // The pose comes from the unfiltered encoders: rounding of deg→rad only.
    ASSERT_LT((s.world_from_helmet.t - truth.world_from_helmet.t).norm(), 1e-9) << i;
    ASSERT_LT((s.omega_in_helmet - truth.omega_in_helmet).norm(), tol_w) << i;
    ASSERT_LT((s.omegadot_in_helmet - truth.omegadot_in_helmet).norm(), tol_wd) << i;
    ASSERT_LT((s.a0_minus_g_in_helmet - truth.a0_minus_g_in_helmet).norm(), tol_a) << i;
  }
}

TEST(RigStatesFromTrialTest, Errors) {
  RigDescription rig;
  rig.path = "mp.yaml";
  rig.joints.push_back(Joint(Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero(), "enc_1"));
  Trial trial;
  trial.path = "mp.csv";
  trial.sample_rate_hz = 100.0;
  trial.SetColumn("t", {0.0, 0.01, 0.02, 0.03});
  trial.SetColumn("enc_2", {0.0, 1.0, 2.0, 3.0});
  const LowPassOptions filter{2, 10.0};

  StatusOr<std::vector<RigState>> r = RigStatesFromTrial(rig, trial, filter);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("mp.csv"), std::string::npos);
  EXPECT_NE(r.status().message().find("enc_1"), std::string::npos)
      << r.status().message();

  trial.SetColumn("enc_1", {0.0, 1.0, 2.0, 3.0});
  EXPECT_TRUE(RigStatesFromTrial(rig, trial, filter).ok());

  Trial no_rate = trial;
  no_rate.sample_rate_hz = 0.0;
  r = RigStatesFromTrial(rig, no_rate, filter);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("sample rate"), std::string::npos);

  EXPECT_FALSE(
      RigStatesFromTrial(rig, trial, LowPassOptions{4, 60.0}).ok());  // > Nyquist

  Trial bad = trial;
  bad.MutableColumn("enc_1")[2] = std::nan("");
  EXPECT_FALSE(RigStatesFromTrial(rig, bad, filter).ok());

  Trial tiny;
  tiny.path = "tiny.csv";
  tiny.sample_rate_hz = 100.0;
  tiny.SetColumn("enc_1", {0.0, 1.0});
  EXPECT_FALSE(RigStatesFromTrial(rig, tiny, filter).ok());

  RigDescription so;
  so.path = "so.yaml";
  EXPECT_FALSE(RigStatesFromTrial(so, trial, filter).ok());
}

}  // namespace
}  // namespace shct
