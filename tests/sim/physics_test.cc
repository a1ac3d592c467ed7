// The simulator's physics against closed forms derived by hand (independent of models/,
// estimators/, the procedures): numerical differentiation of true trajectories, the
// sensor models of SPEC §3, the exact free pendulum.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/units.h"
#include "sim/campaign.h"
#include "sim/differentiation.h"
#include "sim/helmet_truth.h"
#include "sim/motions.h"
#include "sim/trial_simulation.h"

namespace shct::sim {
namespace {

// Rotation about x of {0} by θ, written out (not Eigen, not models/).
Eigen::Matrix3d RxByHand(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}

constexpr double kG = kDefaultGravityMmS2;

SensorSetup SetupFor(const HelmetTruth& helmet) {
  SensorSetup setup;
  setup.helmet = &helmet;
  for (const auto& a : helmet.accelerometers) setup.offsets.acc_v.push_back(a.offset_v);
  for (const auto& g : helmet.gyroscopes) setup.offsets.gyro_v.push_back(g.offset_v);
  setup.gravity_mm_s2 = kG;
  setup.diff_step_s = 1e-3;
  return setup;
}

// A one-joint rig about x of {0} with a deliberately tilted mount.
RigDescription TiltedPendulum() {
  RigDescription rig;
  RevoluteJoint j;
  j.axis = Eigen::Vector3d::UnitX();
  j.point_mm = Eigen::Vector3d(0, 0, 1500);
  j.encoder = "enc_1";
  j.zero_deg = 1.25;
  rig.joints = {j};
  rig.mount.rotation = (Eigen::AngleAxisd(30 * kDegToRad, Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(10 * kDegToRad, Eigen::Vector3d::UnitY()))
                           .toRotationMatrix();
  rig.mount.origin_mm = Eigen::Vector3d(40, 20, 800);
  return rig;
}

TEST(StencilTest, ExactOnQuarticPolynomials) {
  // The 5-point stencils are exact for polynomials of degree ≤ 4; the remaining error is
  // rounding: |f| ≤ 2e3 here, so ≈ 64/12·ε·2e3/h² ≈ 2.4e-6 for f'' at h = 1e-3.
  auto f = [](double t) {
    return 3.0 - 2.0 * t + 5.0 * t * t - t * t * t + 0.5 * t * t * t * t;
  };
  const double t = 1.7, h = 1e-3;
  const double d1 = FirstDerivative5(f(t - 2 * h), f(t - h), f(t + h), f(t + 2 * h), h);
  const double d2 =
      SecondDerivative5(f(t - 2 * h), f(t - h), f(t), f(t + h), f(t + 2 * h), h);
  EXPECT_NEAR(d1, -2.0 + 10.0 * t - 3.0 * t * t + 2.0 * t * t * t, 1e-10);
  EXPECT_NEAR(d2, 10.0 - 6.0 * t + 6.0 * t * t, 1e-6);
}

// Accelerometers on a one-joint rig turning at constant rate Ω about a horizontal axis:
// each element's acceleration is purely centripetal, a = −Ω² d⊥ with d⊥ the component
// of (p − P) perpendicular to the axis, so V = S nᵀ Rᵀ(a − g) + O with R = Rx(θ) R_mount.
TEST(PhysicsTest, ConstantRateAccelerometersAreCentripetalPlusGravity) {
  const HelmetTruth helmet = MakeHelmetTruth(TruthOptions{}, 7);
  const RigDescription rig = TiltedPendulum();
  const double omega = 2.0, theta0 = 0.3;  // rad/s, rad
  TrialPlan plan = RigTrialPlan(rig, {ConstantRateAngle(theta0, omega)}, 500.0, 4.0);
  const SimulatedTrial sim =
      SimulateTrial(plan, SetupFor(helmet), NoiseOptions::NoiseFree(), 1);
  const Eigen::Vector3d p_axis = rig.joints[0].point_mm;
  const Eigen::Vector3d g(0, 0, -kG);
  // Tolerance: differentiation round-off ≈ 5.3·ε·2000 mm/h² ≈ 2.4e-6 mm/s², truncation
  // h⁴·ρΩ⁶/90 ≈ 1e-12 mm/s²; times S ≈ 2e-6 V/(mm/s²) → ≈ 5e-12 V. 1e-9 V leaves 200×.
  for (size_t k = 0; k < sim.trial.frames(); k += 37) {
    const double t = sim.trial.Column("t")[k];
    const double theta = theta0 + omega * t;
    EXPECT_NEAR(sim.trial.Column("enc_1")[k], theta * kRadToDeg + 1.25, 1e-9);
    const Eigen::Matrix3d R = RxByHand(theta) * rig.mount.rotation;
    for (size_t i = 0; i < helmet.accelerometers.size(); ++i) {
      const AccelerometerTruth& a = helmet.accelerometers[i];
      const Eigen::Vector3d rel =
          RxByHand(theta) *
          (rig.mount.origin_mm + rig.mount.rotation * a.position_mm - p_axis);
      const Eigen::Vector3d d_perp(0, rel.y(), rel.z());
      const Eigen::Vector3d accel = -omega * omega * d_perp;
      const double expected =
          a.sensitivity * a.axis.dot(R.transpose() * (accel - g)) + a.offset_v;
      ASSERT_NEAR(sim.trial.Column(a.channel)[k], expected, 1e-9)
          << a.channel << " t=" << t;
    }
  }
}

// Gyros for θ(t) = A sin(2π f t) on one joint about x of {0}: ω₀ = θ̇ x, and
// ω_H = Rᵀ ω₀ = R_mountᵀ Rx(θ)ᵀ x θ̇ = θ̇ R_mountᵀ x, so V = S nᵀ(θ̇ R_mountᵀ x) + O.
TEST(PhysicsTest, SinusoidalJointGyroVoltagesMatchClosedForm) {
  const HelmetTruth helmet = MakeHelmetTruth(TruthOptions{}, 3);
  const RigDescription rig = TiltedPendulum();
  const double amplitude = 35.0 * kDegToRad, f = 1.2;
  MultiSine m{0.0, {{35.0, f, 0.0}}, 0.0};
  TrialPlan plan = RigTrialPlan(rig, {MultiSineAngle(m, 3.0)}, 1000.0, 3.0);
  const SimulatedTrial sim =
      SimulateTrial(plan, SetupFor(helmet), NoiseOptions::NoiseFree(), 1);
  const Eigen::Vector3d u_h = rig.mount.rotation.transpose() * Eigen::Vector3d::UnitX();
  // Tolerance: 5-point f' truncation h⁴|R⁽⁵⁾|/30 with |R⁽⁵⁾| ≲ (2πf(1+A))⁵ ≈ 2.4e5 →
  // 8e-9 rad/s; × S = 0.076 → 6e-10 V; 1e-8 V keeps margin.
  for (size_t k = 0; k < sim.trial.frames(); k += 11) {
    const double t = sim.trial.Column("t")[k];
    const double theta_dot = amplitude * 2 * kPi * f * std::cos(2 * kPi * f * t);
    for (const GyroscopeTruth& g : helmet.gyroscopes) {
      const double expected = g.sensitivity * g.axis.dot(theta_dot * u_h) + g.offset_v;
      ASSERT_NEAR(sim.trial.Column(g.channel)[k], expected, 1e-8)
          << g.channel << " t=" << t;
    }
  }
}

// The SVVP single-axis DP motion (axis 2 still at 0, mount identity): R = Rx(θ), so in
// {H}: ω = θ̇ x, ω̇ = θ̈ x, and with ρ = o_mount − p₁ (the {H} origin from the first
// axis, constant in {H}): a₀ = θ̈ x × ρ − θ̇² ρ⊥, Rᵀ(−g) = (0, g₀ sin θ, g₀ cos θ), i.e.
//   a₀ − g = (0, −ρ_z θ̈ + g₀ sin θ, −ρ_z θ̇² + g₀ cos θ)   (ρ_y = 0),
// which checks the numerical differentiation of the truth kinematics.
TEST(PhysicsTest, SingleAxisDpTruthKinematicsMatchClosedForm) {
  const RigDescription dp = MakeDpRig(TruthOptions{});
  const Eigen::Vector3d rho = dp.mount.origin_mm - dp.joints[0].point_mm;
  ASSERT_DOUBLE_EQ(rho.y(), 0.0);
  const HelmetTruth helmet = MakeHelmetTruth(TruthOptions{}, 1);
  const TrialPlan plan =
      DpMotionPlan(dp, DpMotion(DpMotionPreset::kSvvpSingleAxis), 1000.0, 2.5);
  const SimulatedTrial sim =
      SimulateTrial(plan, SetupFor(helmet), NoiseOptions::NoiseFree(), 1);
  const double amplitude = 30.0 * kDegToRad, w = 2 * kPi * 0.8;
  for (size_t k = 0; k < sim.trial.frames(); k += 7) {
    const KinematicsSample& s = sim.truth_kinematics[k];
    const double th = amplitude * std::sin(w * s.t);
    const double th_d = amplitude * w * std::cos(w * s.t);
    const double th_dd = -amplitude * w * w * std::sin(w * s.t);
    // Tolerances (differentiation.h): ω round-off ≈ 3e-13 rad/s, truncation ≲ 1e-9;
    // ω̇ nested ≲ 1e-9 rad/s²; a round-off ≈ 5.3·ε·2000/h² ≈ 2.4e-6 mm/s², truncation
    // h⁴ρ(ω(1+A))⁶/90 ≈ 2e-6 mm/s².
    EXPECT_NEAR((s.w - Eigen::Vector3d(th_d, 0, 0)).norm(), 0.0, 1e-8);
    EXPECT_NEAR((s.wdot - Eigen::Vector3d(th_dd, 0, 0)).norm(), 0.0, 1e-6);
    const Eigen::Vector3d a(0, -rho.z() * th_dd + kG * std::sin(th),
                            -rho.z() * th_d * th_d + kG * std::cos(th));
    EXPECT_NEAR((s.a - a).norm(), 0.0, 1e-4) << "t=" << s.t;
    EXPECT_NEAR(sim.trial.Column("enc_1")[k], th * kRadToDeg + dp.joints[0].zero_deg,
                1e-9);
    EXPECT_DOUBLE_EQ(sim.trial.Column("enc_2")[k], dp.joints[1].zero_deg);
  }
}

TEST(JacobiTest, ReducesToSineAndSatisfiesPendulumEquation) {
  for (double u : {-2.0, 0.1, 0.7, 3.0, 10.0})
    EXPECT_NEAR(JacobiSn(u, 0.0), std::sin(u), 1e-15);
  // sn(K(k), k) = 1 (quarter period), sn(2K) = 0.
  const double k = std::sin(0.5 * 40 * kDegToRad);
  EXPECT_NEAR(JacobiSn(std::comp_ellint_1(k), k), 1.0, 1e-14);
  EXPECT_NEAR(JacobiSn(2 * std::comp_ellint_1(k), k), 0.0, 1e-14);
  // θ̈ = −(g/L) sin θ by a 5-point second difference (error ≲ 1e-6 rad/s²).
  const double L = 700.0;
  const AngleFunction theta = FreeSwingAngle(40 * kDegToRad, L, kG);
  EXPECT_NEAR(theta(0.0), 40 * kDegToRad, 1e-14);
  const double h = 1e-3;
  for (double t : {0.1, 0.55, 1.3, 2.9}) {
    const double dd = SecondDerivative5(theta(t - 2 * h), theta(t - h), theta(t),
                                        theta(t + h), theta(t + 2 * h), h);
    EXPECT_NEAR(dd, -(kG / L) * std::sin(theta(t)), 1e-5) << t;
  }
}

// The free swing at the pendulum's own frequency: the specific force at the {H} origin
// (the bob) is purely radial. mp_x: tangential = y of {H}; mp_y (mount Rz(90°)):
// tangential = x of {H}. Radially, energy conservation θ̇² = 2(g/L)(cos θ − cos A) gives
// (a₀ − g)_z = L θ̇² + g cos θ = g (3 cos θ − 2 cos A).
TEST(PhysicsTest, FreeSwingHasNoTangentialSpecificForce) {
  CampaignOptions options;
  options.mp_free_swing = true;
  options.duration_scale = 0.25;
  options.noise = NoiseOptions::NoiseFree();
  StatusOr<Campaign> campaign = Campaign::Create(options);
  ASSERT_TRUE(campaign.ok()) << campaign.status().message();
  const double amplitude = options.truth.mp_free_swing_amplitude_deg * kDegToRad;
  for (const char* file : {"mp_x.csv", "mp_y.csv"}) {
    const SimulatedTrial sim = campaign->Simulate(campaign->FindTrial(0, file));
    const RigDescription& rig =
        std::string(file) == "mp_x.csv" ? campaign->mp_x_rig() : campaign->mp_y_rig();
    const Eigen::Vector3d tangential =
        rig.mount.rotation.transpose() * Eigen::Vector3d::UnitY();
    double max_tangential = 0.0, max_force = 0.0;
    for (size_t k = 0; k < sim.trial.frames(); ++k) {
      const KinematicsSample& s = sim.truth_kinematics[k];
      max_tangential = std::max(max_tangential, std::abs(s.a.dot(tangential)));
      const double theta =
          (sim.trial.Column("enc_1")[k] - rig.joints[0].zero_deg) * kDegToRad;
      max_force = std::max(max_force, std::abs(kG * std::sin(theta)));
      // Tolerance: enc_1 is exact here (no quantisation); differentiation ≲ 1e-5 mm/s².
      ASSERT_NEAR(s.a.z(), kG * (3 * std::cos(theta) - 2 * std::cos(amplitude)), 1e-3);
    }
    // Gravity alone would give up to g₀ sin A ≈ 4900 mm/s² tangentially.
    EXPECT_GT(max_force, 4000.0);
    EXPECT_LT(max_tangential, 1e-3) << file;
  }
}

// The rest trial: R = Rz(ψ), so −g in {H} is (0, 0, g₀) and V_i = S nᵀ(0, 0, g₀) + O
// exactly (a still pose differentiates to exactly 0); gyros read their offsets.
TEST(PhysicsTest, RestVoltagesAreGravityOnly) {
  CampaignOptions options;
  options.duration_scale = 0.1;
  options.noise = NoiseOptions::NoiseFree();
  StatusOr<Campaign> campaign = Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  const PlannedTrial rest = campaign->FindTrial(0, "rest.csv");
  EXPECT_EQ(rest.entry.gravity_in_helmet, Eigen::Vector3d(0, 0, -1));
  const SimulatedTrial sim = campaign->Simulate(rest);
  for (const AccelerometerTruth& a : campaign->helmet().accelerometers) {
    const double expected = a.sensitivity * a.axis.z() * kG + a.offset_v;
    for (double v : sim.trial.Column(a.channel))
      ASSERT_NEAR(v, expected, 1e-12) << a.channel;
  }
  for (const GyroscopeTruth& g : campaign->helmet().gyroscopes)
    for (double v : sim.trial.Column(g.channel)) ASSERT_NEAR(v, g.offset_v, 1e-12);
}

// DP static: every held attitude is exactly still (ω = ω̇ = 0 mid-hold) and the gravity
// directions in {H} are well spread: not coplanar, smallest singular value of the
// stacked unit vectors a good fraction of the isotropic sqrt(n/3).
TEST(PhysicsTest, DpStaticHoldsAreStillAndSpreadOverTheSphere) {
  CampaignOptions options;
  options.duration_scale = 0.2;
  options.noise = NoiseOptions::NoiseFree();
  StatusOr<Campaign> campaign = Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  const SimulatedTrial sim = campaign->Simulate(campaign->FindTrial(0, "dp_static.csv"));
  const size_t n = options.truth.dp_static_attitudes.size();
  ASSERT_GE(n, 12u);
  const double hold =
      std::max(0.3, options.truth.dp_static_hold_s * options.duration_scale);
  Eigen::MatrixXd dirs(n, 3);
  for (size_t i = 0; i < n; ++i) {
    const auto [t0, t1] = HoldInterval(i, hold, options.truth.dp_static_move_s);
    const size_t k =
        static_cast<size_t>(std::llround(0.5 * (t0 + t1) * sim.trial.sample_rate_hz));
    const KinematicsSample& s = sim.truth_kinematics[k];
    EXPECT_EQ(s.w.norm(), 0.0);
    EXPECT_EQ(s.wdot.norm(), 0.0);
    EXPECT_NEAR(s.a.norm(), kG, 1e-6);            // still: a₀ − g = −g
    dirs.row(i) = -s.a.normalized().transpose();  // direction of g in {H}
  }
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(dirs).singularValues();
  EXPECT_GT(sv.minCoeff(), 0.5 * std::sqrt(n / 3.0)) << sv.transpose();
  // Encoders carry the non-zero zero offsets (first attitude is θ = (0, 0)).
  EXPECT_DOUBLE_EQ(sim.trial.Column("enc_1")[0], options.truth.dp_zero1_deg);
  EXPECT_DOUBLE_EQ(sim.trial.Column("enc_2")[0], options.truth.dp_zero2_deg);
}

// so_motion at the default duration: gravity in {H} visits every octant, and the motion
// is quasi-static (inertial acceleration of the origin ≪ g₀, slow rotation).
TEST(PhysicsTest, SoMotionCoversTheSphereQuasiStatically) {
  CampaignOptions options;
  options.noise = NoiseOptions::NoiseFree();
  StatusOr<Campaign> campaign = Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  const SimulatedTrial sim = campaign->Simulate(campaign->FindTrial(0, "so_motion.csv"));
  int octants[8] = {0};
  double max_inertial = 0.0, max_w = 0.0;
  for (size_t k = 0; k < sim.trial.frames(); ++k) {
    const KinematicsSample& s = sim.truth_kinematics[k];
    const Eigen::Vector3d g_h =
        sim.world_from_helmet[k].R.transpose() * Eigen::Vector3d(0, 0, -kG);
    octants[(g_h.x() > 0) + 2 * (g_h.y() > 0) + 4 * (g_h.z() > 0)]++;
    max_inertial = std::max(max_inertial, (s.a + g_h).norm());  // |a₀|
    max_w = std::max(max_w, s.w.norm());
  }
  for (int o = 0; o < 8; ++o) EXPECT_GT(octants[o], 50) << "octant " << o;
  EXPECT_LT(max_inertial, 50.0);  // mm/s², < 0.5 % of g₀
  EXPECT_GT(max_inertial, 1.0);   // but not perfectly still
  EXPECT_LT(max_w, 0.7);          // rad/s
}

}  // namespace
}  // namespace shct::sim

namespace shct::sim {
namespace {

// Every sensor trial of the default design stays well inside the ADC range (no
// clipping: the calibration data are not saturated), and the SVVP presets are what
// they say.
TEST(PhysicsTest, DefaultMotionsStayInsideTheAdcRangeAndSvvpPresetsAreRight) {
  CampaignOptions options;
  options.duration_scale = 0.2;
  options.noise = NoiseOptions::NoiseFree();
  StatusOr<Campaign> campaign = Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  for (const PlannedTrial& p : campaign->Plan(0)) {
    if (!p.plan.sensors) continue;
    const SimulatedTrial sim = campaign->Simulate(p);
    for (size_t c = 0; c < sim.trial.names.size(); ++c) {
      const ColumnClass cls = ClassifyColumn(sim.trial.names[c]);
      if (cls != ColumnClass::kAccelerometer && cls != ColumnClass::kGyroscope) continue;
      const auto [lo, hi] =
          std::minmax_element(sim.trial.columns[c].begin(), sim.trial.columns[c].end());
      EXPECT_GT(*lo, 0.5) << p.entry.file << " " << sim.trial.names[c];
      EXPECT_LT(*hi, 4.5) << p.entry.file << " " << sim.trial.names[c];
    }
  }
  const auto same = DpMotion(DpMotionPreset::kSvvpSame);
  const auto diff = DpMotion(DpMotionPreset::kSvvpDifferent);
  const auto single = DpMotion(DpMotionPreset::kSvvpSingleAxis);
  const AngleFunction s1 = MultiSineAngle(same.first, 5),
                      s2 = MultiSineAngle(same.second, 5);
  const AngleFunction d1 = MultiSineAngle(diff.first, 5),
                      d2 = MultiSineAngle(diff.second, 5);
  const AngleFunction z2 = MultiSineAngle(single.second, 5);
  for (double t : {0.1, 0.7, 1.9}) {
    EXPECT_DOUBLE_EQ(s1(t), s2(t));
    EXPECT_DOUBLE_EQ(s1(t), 30 * kDegToRad * std::sin(2 * kPi * 0.8 * t));
    EXPECT_DOUBLE_EQ(d2(t), 45 * kDegToRad * std::sin(2 * kPi * 0.5 * t));
    EXPECT_DOUBLE_EQ(d1(t), s1(t));
    EXPECT_EQ(z2(t), 0.0);
  }
}

TEST(CampaignTest, FreeFunctionTruthEqualsTheCampaigns) {
  CampaignOptions options;
  options.sessions = 3;
  const Calibration a = TrueCalibration(options);
  StatusOr<Campaign> campaign = Campaign::Create(options);
  ASSERT_TRUE(campaign.ok());
  const Calibration b = campaign->TrueCalibration();
  ASSERT_EQ(a.session_offsets.size(), 3u);
  EXPECT_EQ(a.session_offsets[2].session, "session_3");
  for (size_t i = 0; i < a.accelerometers.size(); ++i) {
    EXPECT_EQ(a.accelerometers[i].offset, b.accelerometers[i].offset);
    EXPECT_EQ(a.accelerometers[i].offset, a.session_offsets[2].channels[i].second.offset);
  }
  EXPECT_EQ(a.provenance, b.provenance);
}

}  // namespace
}  // namespace shct::sim
