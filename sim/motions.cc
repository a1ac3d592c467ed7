#include "sim/motions.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/units.h"

namespace shct::sim {
namespace {

Eigen::Matrix3d Rot(const Eigen::Vector3d& axis, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

}  // namespace

double SmoothStep(double s) {
  if (s <= 0.0) return 0.0;
  if (s >= 1.0) return 1.0;
  const double s4 = s * s * s * s;
  return s4 * (35.0 + s * (-84.0 + s * (70.0 - 20.0 * s)));
}

AngleFunction MultiSineAngle(const MultiSine& spec, double duration_s) {
  return [spec, duration_s](double t) {
    double sum = 0.0;
    for (const Sinusoid& c : spec.components)
      sum += c.amplitude_deg * std::sin(2.0 * kPi * c.frequency_hz * t + c.phase_rad);
    double fade = 1.0;
    if (spec.fade_s > 0.0)
      fade = SmoothStep(t / spec.fade_s) * SmoothStep((duration_s - t) / spec.fade_s);
    return (spec.offset_deg + fade * sum) * kDegToRad;
  };
}

AngleFunction ConstantRateAngle(double theta0_rad, double rate_rad_s) {
  return [theta0_rad, rate_rad_s](double t) { return theta0_rad + rate_rad_s * t; };
}

double HoldAndMoveDuration(size_t attitudes, double hold_s, double move_s) {
  if (attitudes == 0) return 0.0;
  return attitudes * hold_s + (attitudes - 1) * move_s;
}

std::pair<double, double> HoldInterval(size_t k, double hold_s, double move_s) {
  const double start = k * (hold_s + move_s);
  return {start, start + hold_s};
}

AngleFunction HoldAndMoveAngle(const std::vector<double>& angles_rad,
                               double hold_s,
                               double move_s) {
  CHECK(!angles_rad.empty());
  return [angles_rad, hold_s, move_s](double t) {
    const double period = hold_s + move_s;
    const double n = static_cast<double>(angles_rad.size());
    if (t <= 0.0) return angles_rad.front();
    const double k = std::floor(t / period);
    if (k >= n - 1.0) return angles_rad.back();
    const size_t i = static_cast<size_t>(k);
    const double in_period = t - k * period;
    if (in_period <= hold_s) return angles_rad[i];
    const double s = SmoothStep((in_period - hold_s) / move_s);
    return angles_rad[i] + s * (angles_rad[i + 1] - angles_rad[i]);
  };
}

double JacobiSn(double u, double k) {
  // A&S 16.4: a₀ = 1, b₀ = k' = sqrt(1 − k²), c₀ = k; aₙ = (aₙ₋₁ + bₙ₋₁)/2,
  // bₙ = sqrt(aₙ₋₁ bₙ₋₁), cₙ = (aₙ₋₁ − bₙ₋₁)/2 until cₙ is at rounding level;
  // φ_N = 2^N a_N u, φₙ₋₁ = (φₙ + asin(cₙ sin φₙ / aₙ))/2, sn = sin φ₀.
  CHECK(k >= 0.0 && k < 1.0) << "JacobiSn: modulus must be in [0, 1)";
  constexpr int kMaxIterations = 16;  // quadratic convergence: 5–6 suffice for k < 0.99
  double a[kMaxIterations + 1], c[kMaxIterations + 1];
  a[0] = 1.0;
  double b = std::sqrt(1.0 - k * k);
  c[0] = k;
  int n = 0;
  while (std::abs(c[n]) > 1e-16 && n < kMaxIterations) {
    const double an = 0.5 * (a[n] + b);
    c[n + 1] = 0.5 * (a[n] - b);
    b = std::sqrt(a[n] * b);
    a[++n] = an;
  }
  double phi = std::ldexp(a[n] * u, n);
  for (int i = n; i > 0; --i) phi = 0.5 * (phi + std::asin(c[i] * std::sin(phi) / a[i]));
  return std::sin(phi);
}

AngleFunction FreeSwingAngle(double amplitude_rad,
                             double length_mm,
                             double gravity_mm_s2) {
  const double k = std::sin(0.5 * amplitude_rad);
  const double w0 = std::sqrt(gravity_mm_s2 / length_mm);
  const double big_k = std::comp_ellint_1(k);  // K(k), modulus convention
  return [k, w0, big_k](double t) {
    const double s = std::clamp(k * JacobiSn(w0 * t + big_k, k), -1.0, 1.0);
    return 2.0 * std::asin(s);
  };
}

RigidTransform RigPose(const RigDescription& rig, const std::vector<double>& theta_rad) {
  CHECK_EQ(theta_rad.size(), rig.joints.size());
  // world_from_link, starting at link 0 = world.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < rig.joints.size(); ++k) {
    const RevoluteJoint& j = rig.joints[k];
    const Eigen::Matrix3d Rk = Rot(j.axis, theta_rad[k]);
    // prev_from_link_k: x ↦ p + Rk (x − p) = Rk x + (p − Rk p).
    o += R * (j.point_mm - Rk * j.point_mm);
    R = R * Rk;
  }
  RigidTransform pose;
  pose.t = o + R * rig.mount.origin_mm;
  pose.R = R * rig.mount.rotation;
  return pose;
}

PoseFunction RigMotion(const RigDescription& rig, std::vector<AngleFunction> angles) {
  CHECK_EQ(angles.size(), rig.joints.size());
  return [rig, angles = std::move(angles)](double t) {
    std::vector<double> theta(angles.size());
    for (size_t k = 0; k < angles.size(); ++k) theta[k] = angles[k](t);
    return RigPose(rig, theta);
  };
}

PoseFunction StillPose(const RigidTransform& world_from_helmet) {
  return [world_from_helmet](double) { return world_from_helmet; };
}

PoseFunction SoMotionPose(const RigidTransform& base,
                          double duration_s,
                          double yaw_rate_rad_s,
                          double sway_mm) {
  return [base, duration_s, yaw_rate_rad_s, sway_mm](double t) {
    const double beta = 0.5 * kPi * (1.0 - std::cos(2.0 * kPi * t / duration_s));
    const double psi = yaw_rate_rad_s * t;
    RigidTransform pose;
    pose.R =
        base.R * Rot(Eigen::Vector3d::UnitY(), beta) * Rot(Eigen::Vector3d::UnitZ(), psi);
    pose.t =
        base.t + sway_mm * Eigen::Vector3d(std::sin(2.0 * kPi * 0.37 * t),
                                           std::sin(2.0 * kPi * 0.23 * t + 1.0),
                                           0.5 * std::sin(2.0 * kPi * 0.31 * t + 2.0));
    return pose;
  };
}

PoseFunction HeldPose(const RigidTransform& base, double sway_mm, double sway_deg) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  return [base, sway_mm, sway_deg, axis](double t) {
    const double s = std::sin(2.0 * kPi * 0.3 * t);
    RigidTransform pose;
    pose.R = base.R * Rot(axis, sway_deg * kDegToRad * s);
    pose.t = base.t + sway_mm * s * Eigen::Vector3d(0.6, 0.8, 0.0);
    return pose;
  };
}

WandMarkers WandAt(const RigidTransform& world_from_helmet,
                   const Eigen::Vector3d& tip_in_helmet_mm,
                   double t_s,
                   double tip_mm,
                   double wand_length_mm,
                   double cone_rad,
                   double precession_hz) {
  const Eigen::Vector3d inward = -tip_in_helmet_mm.normalized();
  const Eigen::Vector3d helper =
      std::abs(inward.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e1 = inward.cross(helper).normalized();
  const Eigen::Vector3d e2 = inward.cross(e1);
  const double phi = 2.0 * kPi * precession_hz * t_s;
  const Eigen::Vector3d u_h =
      std::cos(cone_rad) * inward +
      std::sin(cone_rad) * (std::cos(phi) * e1 + std::sin(phi) * e2);
  const Eigen::Vector3d u = world_from_helmet.R * u_h;
  const Eigen::Vector3d tip =
      world_from_helmet.R * tip_in_helmet_mm + world_from_helmet.t;
  WandMarkers w;
  w.wand_2 = tip - tip_mm * u;
  w.wand_1 = w.wand_2 - wand_length_mm * u;
  return w;
}

}  // namespace shct::sim
