#include "sim/multipos_trial.h"

#include <glog/logging.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/units.h"
#include "models/geometry.h"
#include "sim/random.h"

namespace shct::sim {
namespace {

// Redraws of the direction set until it spans three directions (header).
constexpr int kMaxSetDraws = 100;
constexpr double kMinSpread = 0.3;
// Draws of one direction before the turn window is given up (never reached with the
// windows options.cc accepts: ≥ 30° wide, min ≤ 90°, i.e. ≥ 6 % of the sphere).
constexpr int kMaxDirectionDraws = 100000;

double Spread(const std::vector<Eigen::Vector3d>& d) {
  Eigen::MatrixXd m(d.size(), 3);
  for (size_t k = 0; k < d.size(); ++k) m.row(k) = d[k].transpose();
  const Eigen::MatrixXd c = m.rowwise() - m.colwise().mean();
  // σ of the n×3 c (n ≥ 3: the caller checks) are those of the 3×3 R of its QR; a
  // fixed-size SVD of R compiles in a fraction of the time of a JacobiSVD<MatrixXd>.
  const Eigen::HouseholderQR<Eigen::MatrixX3d> qr(c);
  const Eigen::Matrix3d r = qr.matrixQR().topRows<3>().triangularView<Eigen::Upper>();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(r).singularValues();
  return sv(0) > 0.0 ? sv(2) / sv(0) : 0.0;
}

}  // namespace

MultiposMotion MakeMultiposMotion(const TruthOptions& truth,
                                  double rest_s,
                                  double hold_s,
                                  const RigidTransform& rest_pose,
                                  uint64_t seed) {
  const int n = truth.multipos_attitudes;
  CHECK_GE(n, 1);
  CHECK_GT(rest_s, 0.0);
  CHECK_GT(hold_s, 0.0);
  const double move_s = truth.multipos_move_s;
  Rng rng(seed);

  // Gravity directions in {H} (header).
  const Eigen::Vector3d down(0.0, 0.0, -1.0);
  std::vector<Eigen::Vector3d> d;
  for (int set = 0; set < kMaxSetDraws; ++set) {
    d = {rest_pose.R.transpose() * down};
    for (int k = 1; k <= n; ++k) {
      Eigen::Vector3d c = rng.UnitVector();
      for (int tries = 1; tries < kMaxDirectionDraws; ++tries) {
        const double turn = AngleBetweenDeg(d.back(), c);
        if (turn >= truth.multipos_min_turn_deg && turn <= truth.multipos_max_turn_deg)
          break;
        c = rng.UnitVector();
      }
      d.push_back(c);
    }
    if (n < 3 || Spread(d) >= kMinSpread) break;
  }

  MultiposMotion m;
  m.gravity_in_helmet = d;
  m.attitudes.push_back(rest_pose);
  for (int k = 1; k <= n; ++k) {
    const Eigen::Matrix3d Bt =
        Eigen::Quaterniond::FromTwoVectors(d[k - 1], d[k]).toRotationMatrix();
    const double yaw = rng.Uniform(-1.0, 1.0) * truth.multipos_yaw_deg * kDegToRad;
    RigidTransform p;
    p.R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
          m.attitudes.back().R * Bt.transpose();
    // Re-orthonormalise (products of rotations drift by rounding over many holds).
    p.R = Eigen::Quaterniond(p.R).normalized().toRotationMatrix();
    p.t = rest_pose.t;
    for (int c = 0; c < 3; ++c)
      p.t[c] += rng.Uniform(-1.0, 1.0) * truth.multipos_translation_mm;
    m.attitudes.push_back(p);
    // The direction of the re-orthonormalised pose (equal to d[k] to rounding).
    m.gravity_in_helmet[k] = p.R.transpose() * down;
  }
  const Eigen::Vector3d sway_axis = rng.UnitVector();
  const Eigen::Vector3d d1 = rng.UnitVector(), d2 = rng.UnitVector();
  double phase[4];
  for (double& p : phase) p = rng.Uniform(0.0, 2.0 * kPi);

  // Moves: angle-axis of R_{k−1}ᵀ R_k.
  std::vector<Eigen::AngleAxisd> turns;
  for (int k = 1; k <= n; ++k)
    turns.emplace_back(m.attitudes[k - 1].R.transpose() * m.attitudes[k].R);

  const double period = move_s + hold_s;
  m.duration_s = rest_s + n * period;
  m.holds.push_back({0.0, rest_s});
  for (int k = 1; k <= n; ++k) {
    const double start = rest_s + (k - 1) * period + move_s;
    m.holds.push_back({start, start + hold_s});
  }

  const std::vector<RigidTransform> att = m.attitudes;
  const double sway_rad = truth.multipos_sway_deg * kDegToRad;
  const double sway_mm = truth.multipos_sway_mm;
  m.world_from_helmet = [=](double t) {
    RigidTransform pose;
    if (t <= rest_s) {
      pose = att[0];
    } else {
      const double j = std::floor((t - rest_s) / period);
      if (j >= n) {
        pose = att[n];
      } else {
        const size_t k = static_cast<size_t>(j);
        const double in = t - rest_s - j * period;
        if (in >= move_s) {
          pose = att[k + 1];
        } else {
          const double s = SmoothStep(in / move_s);
          pose.R =
              att[k].R *
              Eigen::AngleAxisd(s * turns[k].angle(), turns[k].axis()).toRotationMatrix();
          pose.t = att[k].t + s * (att[k + 1].t - att[k].t);
        }
      }
    }
    // The hand's sway (header), faded in over the first move: none on the table.
    const double fade = SmoothStep((t - rest_s) / move_s);
    if (fade > 0.0) {
      const double w = 0.6 * std::sin(2.0 * kPi * 0.23 * t + phase[2]) +
                       0.4 * std::sin(2.0 * kPi * 0.41 * t + phase[3]);
      pose.R =
          pose.R * Eigen::AngleAxisd(fade * sway_rad * w, sway_axis).toRotationMatrix();
      pose.t += fade * sway_mm *
                (0.6 * std::sin(2.0 * kPi * 0.19 * t + phase[0]) * d1 +
                 0.4 * std::sin(2.0 * kPi * 0.31 * t + phase[1]) * d2);
    }
    return pose;
  };
  return m;
}

TrialPlan MultiposPlan(const MultiposMotion& motion, double rate_hz) {
  TrialPlan plan;
  plan.rate_hz = rate_hz;
  plan.frames = std::max<size_t>(
      2, static_cast<size_t>(std::llround(motion.duration_s * rate_hz)) + 1);
  plan.world_from_helmet = motion.world_from_helmet;
  plan.sensors = true;
  plan.gyros = true;
  return plan;
}

}  // namespace shct::sim
