#include "calib/channel_fit.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>  // cross()

#include "core/units.h"

namespace shct {

AxisFit AxisFitFromRegression(const Eigen::Vector4d& x, const Eigen::Matrix4d& cov) {
  AxisFit f;
  const Eigen::Vector3d p = x.head<3>();
  f.sensitivity = p.norm();
  f.axis = p / f.sensitivity;
  f.offset = x[3];
  const Eigen::Matrix3d cov_p = cov.topLeftCorner<3, 3>();
  f.sensitivity_std = std::sqrt(std::max(0.0, f.axis.dot(cov_p * f.axis)));
  const Eigen::Matrix3d J =
      (Eigen::Matrix3d::Identity() - f.axis * f.axis.transpose()) / f.sensitivity;
  f.axis_std_deg = std::sqrt(std::max(0.0, (J * cov_p * J.transpose()).trace())) *
                   kRadToDeg;
  f.offset_std = std::sqrt(std::max(0.0, cov(3, 3)));
  return f;
}

double AngleBetweenDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 of |a×b| and a·b: accurate for small angles, unlike acos.
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kRadToDeg;
}

}  // namespace shct
