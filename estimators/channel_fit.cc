#include "estimators/channel_fit.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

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
  f.axis_std_deg =
      std::sqrt(std::max(0.0, (J * cov_p * J.transpose()).trace())) * kRadToDeg;
  f.offset_std = std::sqrt(std::max(0.0, cov(3, 3)));
  return f;
}

void AddAxisFitToBudget(const AxisFit& fit,
                        const std::string& component,
                        ChannelBudget* budget) {
  (*budget)[budget::kSensitivity].Add(component, fit.sensitivity_std);
  (*budget)[budget::kAxisDeg].Add(component, fit.axis_std_deg);
  (*budget)[budget::kOffset].Add(component, fit.offset_std);
}

AccelerometerStd StdFromAxisFit(const AxisFit& fit) {
  AccelerometerStd s;
  s.sensitivity = fit.sensitivity_std;
  s.axis_deg = fit.axis_std_deg;
  s.offset = fit.offset_std;
  return s;
}

std::pair<double, Eigen::Vector3d> DirectionSpread(
    const std::vector<Eigen::Vector3d>& u) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : u) mean += x;
  mean /= static_cast<double>(u.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& x : u) cov += (x - mean) * (x - mean).transpose();
  cov /= static_cast<double>(u.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  return {std::sqrt(std::max(0.0, eig.eigenvalues()[0])), eig.eigenvectors().col(0)};
}

}  // namespace shct
