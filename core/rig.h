#pragma once
// Rig description (SPEC §4.2, §5.3): a serial chain of revolute joints and the helmet
// mount in the last link. Plain data; the kinematics is models/rig_kinematics.h.
//
// Uncertainty of the description (issue 18; rig file keys in records/rig_yaml.h): the
// optional 1-σ of what the file states, independent per parameter and per rig file.
// 0 (the default, when the file states none) means "exact as described": no component
// enters the uncertainty budget (core/uncertainty_budget.h rig_geometry, encoder_zero,
// gravity). The encoder resolution, when the file does not state it, is read from the
// trial's encoder column (rig/rig_regression.h EncoderResolutionFromColumn).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/units.h"

namespace shct {

struct RevoluteJoint {
  // Unit axis u_k and a point p_k on it, both in the frame of the previous link
  // (link 0 = world {0}); at zero angles every link frame coincides with {0}.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  Eigen::Vector3d point_mm = Eigen::Vector3d::Zero();
  std::string encoder;    // trial column holding this joint's angle, degrees
  double zero_deg = 0.0;  // θ_k = rad(enc_k − zero_k), right-handed about u_k

  // 1-σ of the description (≥ 0; 0 = exact as described):
  double axis_std_deg = 0.0;  // direction of u_k: each of the two tilts ⟂ u_k, deg
  double point_std_mm = 0.0;  // p_k: each coordinate, mm
  double zero_std_deg = 0.0;  // zero_k, deg
  // Encoder resolution, deg per count (> 0; quantisation σ = q/√12); nullopt = not
  // stated: taken from the trial's column (its smallest non-zero step).
  std::optional<double> resolution_deg;
};

struct RigMount {
  // Helmet frame {H} in the last link: x_link = rotation · x_H + origin_mm.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();
  // 1-σ (≥ 0; 0 = exact): a small rotation of the mount about each axis of the last
  // link (R_mount ← Exp(φ) R_mount, each component of φ), deg; origin_mm, each
  // coordinate, mm.
  double rotation_std_deg = 0.0;
  double origin_std_mm = 0.0;
};

struct RigDescription {
  std::string path;  // file it was read from (for messages)
  double gravity_mm_s2 = kDefaultGravityMmS2;
  // Line (1-based) of gravity_mm_s2 in `path`; 0: not stated, the default applies (a
  // session then gives it its own, records/session_yaml.h "One g₀").
  int gravity_line = 0;
  double gravity_std_mm_s2 = 0.0;     // 1-σ of g₀, mm/s² (≥ 0; 0 = exact)
  std::vector<RevoluteJoint> joints;  // empty for SO; one for MP, two for DP
  RigMount mount;
};

}  // namespace shct
