// Optional rig parameters of the refinement (refine/rig_parameters.h): the per-frame
// Jacobians against analytic cases, and the refinement of a wrong encoder zero on a
// simulated campaign.

#include "refine/rig_parameters.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "core/units.h"
#include "models/rig_kinematics.h"
#include "refine/refine.h"
#include "sim/campaign.h"
#include "tests/support/rig_campaign.h"

namespace shct {
namespace {

using testing_util::AccelerometerErrors;
using testing_util::ChannelErrors;
using testing_util::ShortCampaign;
using testing_util::SimulatedSession;
using testing_util::SimulateSession;

constexpr double kPi = 3.14159265358979323846;

// A moving rig trial: every encoder a sine (deg) at 1 kHz, 2 s.
Trial SwingTrial(const RigDescription& rig) {
  Trial t;
  t.path = "swing.csv";
  t.sample_rate_hz = 1000.0;
  const size_t n = 2000;
  std::vector<double> time(n);
  for (size_t f = 0; f < n; ++f) time[f] = static_cast<double>(f) / t.sample_rate_hz;
  t.SetColumn("t", time);
  for (size_t k = 0; k < rig.joints.size(); ++k) {
    std::vector<double> enc(n);
    for (size_t f = 0; f < n; ++f)
      enc[f] = rig.joints[k].zero_deg +
               (30.0 - 10.0 * k) * std::sin(2 * kPi * (0.7 + 0.4 * k) * time[f]);
    t.SetColumn(rig.joints[k].encoder, enc);
  }
  return t;
}

RigParameters Selected(const RigDescription& rig, std::initializer_list<int> slots) {
  RigParameters p;
  p.name = "rig.yaml";
  p.nominal = rig;
  for (int s : slots) p.selected[s] = true;
  return p;
}

// Single pendulum, helmet remounted by Rz(90°) (the mp_y mounting). Only gravity in {H}
// depends on the zero: (a₀ − g)_H = R_mᵀ Rot(u, θ)ᵀ (a₀,link + (0, 0, g₀)) with the
// inertial part fixed in the link, θ = rad(enc − zero), so
//     ∂(a₀ − g)_H/∂zero_deg = (π/180) u_H × R_mᵀ Rot(u, −θ) (0, 0, g₀),  u_H = R_mᵀ u:
// the offset turns gravity in {H} about the joint axis. W and ω do not depend on it.
TEST(RigKinematicJacobians, PendulumZeroTurnsGravityAboutTheJointAxis) {
  RigDescription rig;
  rig.gravity_mm_s2 = 9810.0;
  RevoluteJoint j;
  j.axis = Eigen::Vector3d::UnitX();
  j.point_mm = Eigen::Vector3d(0, 0, 1500);
  j.encoder = "enc_1";
  j.zero_deg = -2.0;
  rig.joints = {j};
  rig.mount.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  rig.mount.origin_mm = Eigen::Vector3d(0, 0, 800);
  const Trial trial = SwingTrial(rig);
  const RigParameters p = Selected(rig, {kRigZero1});
  StatusOr<RigTrialJacobians> J =
      RigKinematicJacobians(p, trial, LowPassOptions{4, 10.0});
  ASSERT_TRUE(J.ok()) << J.status().message();
  const Eigen::Matrix3d Rm = rig.mount.rotation;
  const Eigen::Vector3d u_h = Rm.transpose() * j.axis;
  const std::vector<double>& enc = trial.Column("enc_1");
  double max_err = 0.0, max_other = 0.0;
  for (size_t f = 0; f < trial.frames(); ++f) {
    const double theta = (enc[f] - j.zero_deg) * kPi / 180.0;
    const Eigen::Vector3d g_h = Rm.transpose() *
                                Eigen::AngleAxisd(-theta, j.axis).toRotationMatrix() *
                                Eigen::Vector3d(0, 0, 9810.0);
    const Eigen::Vector3d expected = kPi / 180.0 * u_h.cross(g_h);
    max_err = std::max(max_err, (J->acc[f].a0_minus_g.col(kRigZero1) - expected).norm());
    max_other = std::max({max_other, J->acc[f].W.col(kRigZero1).norm(),
                          J->omega[f].col(kRigZero1).norm()});
    // Unselected slots stay zero.
    for (int q = 1; q < kMaxRigParameters; ++q)
      ASSERT_EQ(J->acc[f].a0_minus_g.col(q).norm(), 0.0);
  }
  // |J| ≈ 171 mm/s² per degree. The central difference (h = 1e-2 deg) truncates at
  // ~(h π/180)²/6 ≈ 5e-9 relative; the rounding of θ̈ (second differences at 1 kHz
  // through the order-4 IIR low-pass, ~1e-9 rad/s²) times the 700 mm arm over 2h leaves
  // ~1e-4 mm/s² per degree in (a₀ − g) and ~1e-7 s⁻² in W (measured 6e-5 and 1e-7):
  // bounds 1e-3 and 1e-5, i.e. 6e-6 of J.
  std::printf("max |dJ|: (a0 - g) %.2g mm/s2/deg, W and w %.2g\n", max_err, max_other);
  EXPECT_LT(max_err, 1e-3);
  EXPECT_LT(max_other, 1e-5);
}

// DP (the campaign's geometry, mount rotated): moving the mount origin by δo (last
// link) moves the helmet origin by R_mᵀ δo in {H} within the rigid helmet, so
// ∂(a₀ − g)_H/∂δo = W_H R_mᵀ (W = F(ω̇) + F(ω)², the rigid-body relation a_p = a₀ + W p);
// turning the mount by φ (deg, last link) turns every {H} vector v_H = R_mᵀ v_link by
// −φ: ∂v_H/∂φ = (π/180) R_mᵀ F(R_m v_H), for (a₀ − g) and ω alike.
TEST(RigKinematicJacobians, MountOriginAndRotationMatchTheRigidBodyRelations) {
  sim::TruthOptions truth;
  RigDescription rig = sim::MakeDpRig(truth);
  rig.mount.rotation =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Trial trial = SwingTrial(rig);
  const RigParameters p = Selected(
      rig, {kRigRotX, kRigRotY, kRigRotZ, kRigOriginX, kRigOriginY, kRigOriginZ});
  const LowPassOptions lowpass{4, 10.0};
  StatusOr<RigTrialJacobians> J = RigKinematicJacobians(p, trial, lowpass);
  ASSERT_TRUE(J.ok()) << J.status().message();
  StatusOr<std::vector<RigState>> states = RigStatesFromTrial(rig, trial, lowpass);
  ASSERT_TRUE(states.ok());
  const Eigen::Matrix3d Rm = rig.mount.rotation;
  auto skew = [](const Eigen::Vector3d& v) {
    Eigen::Matrix3d m;
    m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return m;
  };
  double origin_err = 0.0, rot_err = 0.0, rot_w_err = 0.0, scale = 0.0;
  for (size_t f = 0; f < trial.frames(); ++f) {
    const RigState& s = (*states)[f];
    const Eigen::Matrix3d Fw = skew(s.omega_in_helmet);
    const Eigen::Matrix3d W = skew(s.omegadot_in_helmet) + Fw * Fw;
    const Eigen::Matrix3d expected_o = W * Rm.transpose();
    const Eigen::Matrix3d got_o = J->acc[f].a0_minus_g.block<3, 3>(0, kRigOriginX);
    origin_err = std::max(origin_err, (got_o - expected_o).norm());
    const Eigen::Matrix3d expected_r =
        kPi / 180.0 * Rm.transpose() * skew(Rm * s.a0_minus_g_in_helmet);
    rot_err = std::max(
        rot_err, (J->acc[f].a0_minus_g.block<3, 3>(0, kRigRotX) - expected_r).norm());
    const Eigen::Matrix3d expected_w =
        kPi / 180.0 * Rm.transpose() * skew(Rm * s.omega_in_helmet);
    rot_w_err =
        std::max(rot_w_err, (J->omega[f].block<3, 3>(0, kRigRotX) - expected_w).norm());
    scale = std::max(scale, expected_r.norm());
  }
  ASSERT_GT(scale, 100.0);  // gravity turned: ~171 mm/s² per degree
  // The origin enters linearly: exact up to rounding of f (1e-16 · 1e4 mm/s²) over
  // 2h = 0.02 mm. The rotation's central difference truncates at (h π/180)²/6 |f| ≈
  // 5e-5 mm/s² per degree at h = 0.01 deg (|f| ≈ 1e4 mm/s²); ω (≈ 3 rad/s) at 1e-8.
  std::printf("max |dJ|: origin %.2g, rotation %.2g, rotation of w %.2g\n", origin_err,
              rot_err, rot_w_err);
  EXPECT_LT(origin_err, 1e-6);
  EXPECT_LT(rot_err, 1e-4);
  EXPECT_LT(rot_w_err, 1e-7);
}

TEST(RigParameterOptions, RefusesTheSliderWithTheOrigin) {
  RigParameterOptions o;
  o.mount_origin = true;
  o.dp_slider = true;
  EXPECT_FALSE(o.Check().ok());
  o.mount_origin = false;
  EXPECT_TRUE(o.Check().ok());
  o.max_passes = 0;
  EXPECT_FALSE(o.Check().ok());
}

// The lab's dp.yaml is wrong by +0.3° in the first joint's zero and by +2 mm in the
// slider (the helmet was simulated on the true rig). Without the flags the axes are
// biased by it; with --refine_encoder_zeros --refine_dp_slider the zero and the slider
// are recovered within 3σ and the axes improve; with the flags off the output carries
// nothing new.
TEST(RefineRigParameters, RecoversAWrongEncoderZeroAndSlider) {
  const double kZeroError = 0.3;    // deg
  const double kSliderError = 2.0;  // mm, along +x (the slider direction of dp.yaml)
  // The rig descriptions otherwise exact (issue 18): refine's σ of a zero does not hold
  // the unrefined parameters (the mount rotation about the last axis is nearly the same
  // as its zero, rig_parameters.h "Gauge"); with the simulator's default draws (0.005°)
  // zero_2 lands 3.5σ off.
  sim::CampaignOptions options = testing_util::ExactRigs(ShortCampaign(0.25, 5));
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_rig_zero");
  ASSERT_TRUE(s.ok()) << s.status().message();
  SessionManifest session = s->session;
  const double true_zero = options.truth.dp_zero1_deg;
  for (TrialEntry& e : session.trials)
    if (e.rig == "dp.yaml" && e.rig_description) {
      e.rig_description->joints[0].zero_deg += kZeroError;
      e.rig_description->mount.origin_mm.x() += kSliderError;
    }

  RefineOptions off;
  StatusOr<RefineResult> r_off = Refine({session}, std::nullopt, off, nullptr);
  ASSERT_TRUE(r_off.ok()) << r_off.status().message();
  RefineOptions on;
  on.rig.encoder_zeros = true;
  on.rig.dp_slider = true;
  StatusOr<RefineResult> r_on = Refine({session}, std::nullopt, on, nullptr);
  ASSERT_TRUE(r_on.ok()) << r_on.status().message();

  // Flags off: the contract as before (no rig keys, channels uncorrelated).
  const Calibration& c_off = r_off->calibration;
  EXPECT_FALSE(c_off.provenance.contains("rig_parameters"));
  EXPECT_FALSE(c_off.covariance.contains("joint"));
  EXPECT_FALSE(c_off.covariance.contains("rig_parameters"));
  EXPECT_EQ(c_off.covariance["cross_channel"], "zero (channels share no parameter)");
  EXPECT_TRUE(r_off->rigs.empty());

  // Flags on: three rigs (mp_x, mp_y, dp), the dp zero recovered.
  ASSERT_EQ(r_on->rigs.size(), 3u);
  EXPECT_TRUE(r_on->rig_converged);
  EXPECT_LE(r_on->rig_passes, 3);
  for (const RigParameters& rig : r_on->rigs) {
    ASSERT_TRUE(rig.has_covariance) << rig.name;
    for (int k : {kRigZero1, kRigZero2}) {
      if (!rig.selected[k]) continue;
      ASSERT_TRUE(rig.Free(k)) << rig.name << " " << RigSlotName(k);
      const double nominal = rig.nominal.joints[k].zero_deg;
      // The zero the trials were simulated with: the stated one plus the simulator's
      // draw within its σ (truth.json "rigs", issue 18); dp.yaml's first joint
      // stated kZeroError off the campaign's own statement on top of that.
      (void)true_zero;
      const double truth =
          s->truth.provenance["rigs"][rig.name]["joints"][k]["zero_deg"].get<double>();
      const double sd = std::sqrt(rig.covariance(k, k));
      std::printf("%s %s: refined %.4f true %.4f σ %.4f\n", rig.name.c_str(),
                  RigSlotName(k), nominal + rig.p[k], truth, sd);
      // 3σ: the refinement's σ is honest (Refine.ReportedStdMatchesTheErrorSpread).
      EXPECT_LT(std::abs(nominal + rig.p[k] - truth), 3.0 * sd)
          << rig.name << " " << RigSlotName(k);
      EXPECT_GT(sd, 0.0);
      EXPECT_LT(sd, 0.05);  // degrees: a zero is located, not merely bounded
    }
  }
  const RigParameters& dp = r_on->rigs[2];
  ASSERT_EQ(dp.name, "dp.yaml");
  ASSERT_TRUE(dp.Free(kRigSlider));
  const double slider = (dp.nominal.mount.origin_mm.x() + dp.p[kRigSlider]);
  const double slider_sd = std::sqrt(dp.covariance(kRigSlider, kRigSlider));
  // The true origin x: the stated slider plus the simulator's draw (truth.json "rigs").
  const double true_slider =
      s->truth.provenance["rigs"]["dp.yaml"]["mount"]["origin_mm"][0].get<double>();
  std::printf("dp.yaml slider: refined %.3f mm true %.3f σ %.3f\n", slider, true_slider,
              slider_sd);
  EXPECT_LT(std::abs(slider - true_slider), 3.0 * slider_sd);
  EXPECT_LT(slider_sd, 0.5);  // mm: the dynamic DP trial locates it
  const ChannelErrors e_off = AccelerometerErrors(c_off, s->truth);
  const ChannelErrors e_on = AccelerometerErrors(r_on->calibration, s->truth);
  std::printf("axis error rms: flag off %.4f°, on %.4f° (reported σ %.4f°)\n",
              e_off.axis_deg_rms, e_on.axis_deg_rms, e_on.axis_std_deg_rms);
  EXPECT_LT(e_on.axis_deg_rms, e_off.axis_deg_rms);
  // With the zero refined the axes are as good as their σ (2× for the rms of a
  // 2-D error over 20 channels at a fixed seed).
  EXPECT_LT(e_on.axis_deg_rms, 2.0 * e_on.axis_std_deg_rms);
  // The contract extended: provenance and covariance carry the rigs.
  const nlohmann::ordered_json& prov = r_on->calibration.provenance;
  ASSERT_TRUE(prov.contains("rig_parameters"));
  EXPECT_EQ(prov["rig_parameters"]["rigs"].size(), 3u);
  const nlohmann::ordered_json& cov = r_on->calibration.covariance;
  ASSERT_TRUE(cov.contains("joint"));
  EXPECT_NE(cov["cross_channel"], "zero (channels share no parameter)");
  // 20 × (7 + 1) + 3 × (4 + 1) channel coordinates + 1 + 1 + 2 zeros + the slider.
  EXPECT_EQ(cov["joint"]["parameters"].size(), 20u * 8 + 3 * 5 + 5);
}

// Exact gauges are reported and held, never hidden (refine/rig_parameters.h "Gauge"):
// with zeros, mount rotation and origin refined, the DP's last joint zero is a mount
// rotation about that axis, the MP mount origin along its only axis moves nothing, and
// each MP's zero is a mount rotation about its axis line (rotation + origin): 5 exact
// gauges. Without so_motion trials, the common rotation about gravity_in_helmet and the
// common translation of the origins are free too: 4 more.
TEST(RefineRigParameters, ReportsTheGaugeOfTheLastJointZeroAndTheMount) {
  sim::CampaignOptions options = ShortCampaign(0.25, 6);
  StatusOr<SimulatedSession> s = SimulateSession(options, "refine_rig_gauge");
  ASSERT_TRUE(s.ok()) << s.status().message();
  RefineOptions o;
  o.rig.encoder_zeros = true;
  o.rig.mount_rotation = true;
  o.rig.mount_origin = true;
  o.rig.max_passes = 1;
  o.compute_covariance = false;
  StatusOr<RefineResult> r = Refine({s->session}, std::nullopt, o, nullptr);
  ASSERT_TRUE(r.ok()) << r.status().message();
  auto reported = [&](const std::string& what) {
    for (const std::string& u : r->unobservable)
      if (u.rfind(what, 0) == 0) return true;
    return false;
  };
  for (const std::string& u : r->unobservable) std::printf("%s\n", u.c_str());
  // DP: zero_2 and rot_z about the same axis (one of the pair is held).
  EXPECT_TRUE(reported("dp.yaml:zero_2_deg") || reported("dp.yaml:rot_z_deg"));
  // MP: the origin along the joint axis x has no effect at all.
  EXPECT_TRUE(
      reported("mp_x.yaml:origin_x_mm: not observable by these trials (no frame"));
  EXPECT_TRUE(
      reported("mp_y.yaml:origin_x_mm: not observable by these trials (no frame"));
  // The DP's first joint zero is observable on its own (a rotation of gravity in the
  // rig).
  EXPECT_FALSE(reported("dp.yaml:zero_1_deg"));
  for (const RigParameters& rig : r->rigs)
    for (int k = 0; k < kMaxRigParameters; ++k)
      if (rig.held[k]) {
        EXPECT_EQ(rig.p[k], 0.0) << rig.name << " " << RigSlotName(k);
      }
  EXPECT_EQ(r->calibration.provenance["unobservable"].size(), r->unobservable.size());
  auto held = [](const RefineResult& res, int first, int last) {
    int n = 0;
    for (const RigParameters& rig : res.rigs)
      for (int k = first; k <= last; ++k) n += rig.held[k] ? 1 : 0;
    return n;
  };
  EXPECT_EQ(held(*r, 0, kMaxRigParameters - 1), 5);

  o.use_so_motion = false;
  StatusOr<RefineResult> no_so = Refine({s->session}, std::nullopt, o, nullptr);
  ASSERT_TRUE(no_so.ok()) << no_so.status().message();
  for (const std::string& u : no_so->unobservable) std::printf("no SO: %s\n", u.c_str());
  // The null space has 4 more dimensions (which slot of a mixed null vector is held is
  // the largest weight's, not fixed by the physics: only the count is).
  EXPECT_EQ(held(*no_so, 0, kMaxRigParameters - 1), 9);
}

}  // namespace
}  // namespace shct
