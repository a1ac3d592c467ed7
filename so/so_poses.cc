// The geometry of calibrate-so per trial (so/so_poses.h).
#include "so/so_poses.h"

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

std::vector<Eigen::Vector3d> WandTipsInHelmet(const Trial& trial,
                                              const std::vector<std::string>& names,
                                              const Eigen::Matrix3Xd& model,
                                              double tip_mm,
                                              double max_fit_rms_mm,
                                              double max_point_deviation_mm,
                                              FrameCounts* counts) {
  counts->frames = trial.frames();
  const std::vector<std::optional<RigidTransform>> poses =
      FitPoses(trial, names, model, max_fit_rms_mm, counts);
  std::vector<Eigen::Vector3d> tips;
  for (size_t f = 0; f < trial.frames(); ++f) {
    if (!poses[f]) continue;
    const Eigen::Vector3d tip =
        WandTip(trial.Marker(kWand1, f), trial.Marker(kWand2, f), tip_mm);
    if (!tip.allFinite()) {
      ++counts->point_gap;
      continue;
    }
    tips.push_back(poses[f]->Inverse() * tip);
  }
  std::vector<Eigen::Vector3d> kept =
      DropFarFromMedian(tips, max_point_deviation_mm, &counts->outliers);
  counts->used = kept.size();
  return kept;
}

std::vector<std::vector<Eigen::Vector3d>> SiteAccelerations(
    const std::vector<std::optional<RigidTransform>>& poses,
    const std::vector<bool>& valid,
    const std::vector<Eigen::Vector3d>& sites_mm,
    double rate_hz,
    const LowPassOptions& differentiation) {
  const size_t n = poses.size();
  std::vector<std::vector<Eigen::Vector3d>> accel(sites_mm.size(),
                                                  std::vector<Eigen::Vector3d>(n));
  for (size_t s = 0; s < sites_mm.size(); ++s) {
    for (int c = 0; c < 3; ++c) {
      std::vector<double> p(n, 0.0);
      for (size_t f = 0; f < n; ++f) {
        if (valid[f]) p[f] = ((*poses[f]) * sites_mm[s])[c];
      }
      BridgeGaps(valid, &p);
      const std::vector<double> pdd = SecondDerivative(p, rate_hz, differentiation);
      for (size_t f = 0; f < n; ++f) accel[s][f][c] = pdd[f];
    }
  }
  return accel;
}

}  // namespace shct::so
