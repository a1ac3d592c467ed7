#pragma once
// Rig description (SPEC §4.2, §5.3): a serial chain of revolute joints and the helmet
// mount in the last link. Plain data; the kinematics is models/rig_kinematics.h.

#include <Eigen/Core>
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
};

struct RigMount {
  // Helmet frame {H} in the last link: x_link = rotation · x_H + origin_mm.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();
};

struct RigDescription {
  std::string path;  // file it was read from (for messages)
  double gravity_mm_s2 = kDefaultGravityMmS2;
  // Line (1-based) of gravity_mm_s2 in `path`; 0: not stated, the default applies (a
  // session then gives it its own, records/session_yaml.h "One g₀").
  int gravity_line = 0;
  std::vector<RevoluteJoint> joints;  // empty for SO; one for MP, two for DP
  RigMount mount;
};

}  // namespace shct
