#pragma once
// Head kinematics in {H} (SPEC §1, §5.5): ω̇ (rad/s²), (a₀ − g) (mm/s²), ω (rad/s).

#include <Eigen/Core>
#include <string>
#include <vector>

namespace shct {

struct KinematicsSample {
  double t = 0.0;                                  // s
  Eigen::Vector3d wdot = Eigen::Vector3d::Zero();  // ω̇, rad/s²
  Eigen::Vector3d a = Eigen::Vector3d::Zero();     // a₀ − g, mm/s²
  Eigen::Vector3d w = Eigen::Vector3d::Zero();     // ω, rad/s
};

using KinematicsSeries = std::vector<KinematicsSample>;

// SPEC §5.6: RMSE of the magnitudes (seed eq. 30–32) and per axis.
struct VerificationResult {
  size_t frames = 0;
  double wdot_norm = 0.0, a_norm = 0.0, w_norm = 0.0;
  Eigen::Vector3d wdot_xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_xyz = Eigen::Vector3d::Zero();
};

}  // namespace shct
