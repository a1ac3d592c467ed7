// The geometry of calibrate-so per trial (so/so_poses.h).
#include "so/so_poses.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>  // operatorNorm()
#include <cmath>
#include <sstream>

#include "estimators/robust_statistics.h"

namespace shct::so {
namespace {

// Observed helmet markers of one frame, columns in model order, NaN = gap.
Eigen::Matrix3Xd ObservedMarkers(const Trial& trial,
                                 const std::vector<std::string>& names,
                                 size_t frame) {
  Eigen::Matrix3Xd obs(3, names.size());
  for (size_t k = 0; k < names.size(); ++k) obs.col(k) = trial.Marker(names[k], frame);
  return obs;
}

}  // namespace

std::vector<Eigen::Vector3d> DropFarFromMedian(const std::vector<Eigen::Vector3d>& p,
                                               double max_dev,
                                               size_t* dropped) {
  if (p.empty()) return p;
  Eigen::Vector3d median;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v(p.size());
    for (size_t k = 0; k < p.size(); ++k) v[k] = p[k][c];
    median[c] = Median(std::move(v));
  }
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(p.size());
  for (const Eigen::Vector3d& x : p) {
    if ((x - median).norm() <= max_dev) kept.push_back(x);
  }
  *dropped += p.size() - kept.size();
  return kept;
}

Eigen::Vector3d Mean(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : p) m += x;
  return m / static_cast<double>(p.size());
}

std::vector<std::vector<Eigen::Vector3d>> MarkersInHelmet(
    const Trial& trial,
    const std::vector<std::string>& names,
    double max_point_deviation_mm,
    FrameCounts* counts) {
  counts->frames = trial.frames();
  std::vector<std::vector<Eigen::Vector3d>> samples(names.size());
  for (size_t f = 0; f < trial.frames(); ++f) {
    std::optional<RigidTransform> world_from_helmet = FrameFromCross(
        trial.Marker(kCrossO, f), trial.Marker(kCrossX, f), trial.Marker(kCrossY, f));
    if (!world_from_helmet) {
      ++counts->point_gap;
      continue;
    }
    const RigidTransform helmet_from_world = world_from_helmet->Inverse();
    for (size_t k = 0; k < names.size(); ++k) {
      const Eigen::Vector3d m = trial.Marker(names[k], f);
      if (m.allFinite()) samples[k].push_back(helmet_from_world * m);
    }
    ++counts->used;
  }
  size_t outliers = 0;
  for (size_t k = 0; k < names.size(); ++k)
    samples[k] = DropFarFromMedian(samples[k], max_point_deviation_mm, &outliers);
  counts->outliers = outliers;  // marker samples, not frames
  return samples;
}

std::vector<std::optional<RigidTransform>> FitPoses(const Trial& trial,
                                                    const std::vector<std::string>& names,
                                                    const Eigen::Matrix3Xd& model,
                                                    double max_rms_mm,
                                                    FrameCounts* counts) {
  std::vector<std::optional<RigidTransform>> poses(trial.frames());
  for (size_t f = 0; f < trial.frames(); ++f) {
    double rms = 0.0;
    std::optional<RigidTransform> T =
        FitRigidTransform(model, ObservedMarkers(trial, names, f), &rms);
    if (!T) {
      ++counts->no_fit;
    } else if (!(rms <= max_rms_mm)) {
      ++counts->fit_rms;
    } else {
      poses[f] = T;
    }
  }
  return poses;
}

std::vector<Eigen::Vector3d> WandTipsInHelmet(
    const Trial& trial,
    const std::vector<std::string>& names,
    const Eigen::Matrix3Xd& model,
    double tip_mm,
    double max_fit_rms_mm,
    double max_point_deviation_mm,
    FrameCounts* counts,
    std::vector<Eigen::Vector3d>* directions_in_helmet) {
  counts->frames = trial.frames();
  const std::vector<std::optional<RigidTransform>> poses =
      FitPoses(trial, names, model, max_fit_rms_mm, counts);
  std::vector<Eigen::Vector3d> tips, directions;
  for (size_t f = 0; f < trial.frames(); ++f) {
    if (!poses[f]) continue;
    const Eigen::Vector3d w1 = trial.Marker(kWand1, f), w2 = trial.Marker(kWand2, f);
    const Eigen::Vector3d tip = WandTip(w1, w2, tip_mm);
    if (!tip.allFinite()) {
      ++counts->point_gap;
      continue;
    }
    tips.push_back(poses[f]->Inverse() * tip);
    directions.push_back(poses[f]->R.transpose() * (w2 - w1).normalized());
  }
  size_t dropped = 0;
  std::vector<Eigen::Vector3d> kept =
      DropFarFromMedian(tips, max_point_deviation_mm, &dropped);
  counts->outliers += dropped;
  if (directions_in_helmet) {
    // The same test as DropFarFromMedian's, to keep the directions of the kept tips.
    directions_in_helmet->clear();
    if (dropped == 0) {
      *directions_in_helmet = directions;
    } else {
      Eigen::Vector3d median;
      for (int c = 0; c < 3; ++c) {
        std::vector<double> v(tips.size());
        for (size_t k = 0; k < tips.size(); ++k) v[k] = tips[k][c];
        median[c] = Median(std::move(v));
      }
      for (size_t k = 0; k < tips.size(); ++k)
        if ((tips[k] - median).norm() <= max_point_deviation_mm)
          directions_in_helmet->push_back(directions[k]);
    }
  }
  counts->used = kept.size();
  return kept;
}

Eigen::Matrix3d MarkerModelPointCovariance(const Eigen::Matrix3Xd& model,
                                           const Eigen::Matrix3Xd& model_std_mm,
                                           const Eigen::Vector3d& p_mm) {
  const Eigen::Index n = model.cols();
  // Centred on the markers' centroid for conditioning (the result does not depend on
  // the origin: a shift of origin is absorbed by δt).
  const Eigen::Vector3d c = model.rowwise().mean();
  Eigen::MatrixXd A(3 * n, 6);
  for (Eigen::Index k = 0; k < n; ++k) {
    A.block<3, 3>(3 * k, 0) = -Skew(model.col(k) - c);
    A.block<3, 3>(3 * k, 3).setIdentity();
  }
  Eigen::Matrix<double, 3, 6> P;
  P.leftCols<3>() = -Skew(p_mm - c);
  P.rightCols<3>().setIdentity();
  const Eigen::Matrix<double, 6, 6> AtA = A.transpose() * A;
  const Eigen::MatrixXd L = P * AtA.ldlt().solve(A.transpose());  // 3 × 3N
  Eigen::VectorXd var(3 * n);
  for (Eigen::Index k = 0; k < n; ++k)
    var.segment<3>(3 * k) = model_std_mm.col(k).cwiseAbs2();
  return L * var.asDiagonal() * L.transpose();
}

std::vector<PoseAcceleration> PoseAccelerations(
    const std::vector<std::optional<RigidTransform>>& poses,
    const std::vector<bool>& valid,
    double rate_hz,
    const LowPassOptions& differentiation) {
  const size_t n = poses.size();
  std::vector<PoseAcceleration> out(n);
  // Signal c: o₀ₕ[c] for c < 3, else R₀ₕ(row, col) row-major.
  for (int c = 0; c < 12; ++c) {
    std::vector<double> x(n, 0.0);
    for (size_t f = 0; f < n; ++f) {
      if (valid[f]) x[f] = c < 3 ? poses[f]->t[c] : poses[f]->R((c - 3) / 3, (c - 3) % 3);
    }
    BridgeGaps(valid, &x);
    const std::vector<double> xdd = SecondDerivative(x, rate_hz, differentiation);
    for (size_t f = 0; f < n; ++f) {
      if (c < 3) {
        out[f].origin_mm_s2[c] = xdd[f];
      } else {
        out[f].rotation_s2((c - 3) / 3, (c - 3) % 3) = xdd[f];
      }
    }
  }
  return out;
}

StatusOr<std::vector<MotionFrame>> MotionFrames(const Trial& trial,
                                                const std::string& file,
                                                const std::vector<std::string>& names,
                                                const Eigen::Matrix3Xd& model,
                                                const MotionFrameRules& rules,
                                                FrameCounts* counts) {
  const size_t n = trial.frames();
  const double rate_hz = trial.sample_rate_hz;
  const Status filter_ok = rules.differentiation.Check(rate_hz);
  if (!filter_ok.ok()) {
    return InputError(file, "differentiation filter at " + std::to_string(rate_hz) +
                                " Hz: " + filter_ok.message());
  }
  counts->frames = n;
  // 1. Poses.
  const std::vector<std::optional<RigidTransform>> poses =
      FitPoses(trial, names, model, rules.max_fit_rms_mm, counts);
  std::vector<bool> valid(n);
  size_t n_valid = 0;
  for (size_t f = 0; f < n; ++f) n_valid += (valid[f] = poses[f].has_value());
  if (n_valid < rules.min_frames) {
    return InputError(file, "only " + std::to_string(n_valid) + " of " +
                                std::to_string(n) +
                                " frames have a good helmet pose (need ≥ " +
                                std::to_string(rules.min_frames) + ")");
  }
  // 2. ö₀ₕ, R̈₀ₕ, bridged over the frames without a pose.
  const std::vector<PoseAcceleration> accel =
      PoseAccelerations(poses, valid, rate_hz, rules.differentiation);
  // 3. Edges, where p̈ is read (header).
  const bool reads_acceleration =
      rules.inertial_compensation || std::isfinite(rules.max_inertial_acceleration_mm_s2);
  const size_t edge =
      reads_acceleration && rules.differentiation.Enabled()
          ? static_cast<size_t>(std::ceil(rate_hz / rules.differentiation.cutoff_hz))
          : 0;
  std::vector<MotionFrame> kept;
  kept.reserve(n_valid);
  for (size_t f = 0; f < n; ++f) {
    if (!valid[f]) continue;
    if (f < edge || f + edge >= n) {
      ++counts->edges;
      continue;
    }
    // 4. Bumps: the bound of |p̈| over the ball of inertial_radius_mm (header).
    const PoseAcceleration& a = accel[f];
    const double bound =
        a.origin_mm_s2.norm() + a.rotation_s2.operatorNorm() * rules.inertial_radius_mm;
    if (!(bound <= rules.max_inertial_acceleration_mm_s2)) {
      ++counts->inertial;
      continue;
    }
    kept.push_back({f, *poses[f], a});
  }
  counts->used = kept.size();
  if (kept.size() < rules.min_frames) {
    return InputError(file, "only " + std::to_string(kept.size()) +
                                " usable frames (need ≥ " +
                                std::to_string(rules.min_frames) + "; " +
                                DroppedSummary(*counts) + ")");
  }
  return kept;
}

std::string DroppedSummary(const FrameCounts& c) {
  std::ostringstream s;
  s << (c.frames - c.used) << " of " << c.frames << " frames not used (";
  const char* sep = "";
  auto add = [&](size_t n, const char* what) {
    if (n == 0) return;
    s << sep << n << " " << what;
    sep = ", ";
  };
  add(c.no_fit, "without a rigid fit");
  add(c.fit_rms, "fit rms too large");
  add(c.point_gap, "marker gaps");
  add(c.outliers, "point outliers");
  add(c.edges, "filter edges");
  add(c.inertial, "inertial acceleration too large");
  s << ")";
  return s.str();
}

bool DropsWorthAWarning(const FrameCounts& c) {
  const size_t bad = c.fit_rms + c.outliers + c.inertial;
  return bad > c.frames / 20 || c.used < c.frames / 2;
}

}  // namespace shct::so
