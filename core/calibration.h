#pragma once
// Helmet calibration (SPEC §5.4, the seed's 'cluster casco'): per accelerometer channel
// sensitivity S (V/(mm/s²)), unit axis n, offset O (V), position r (mm, {H}); per gyro
// S (V/(rad/s)), n, O. Optional 1-σ uncertainties, covariance and provenance.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/units.h"

namespace shct {

constexpr const char* kCalibrationFormat = "shct-calibration/1";

struct AccelerometerStd {
  double sensitivity = 0.0;  // V/(mm/s²)
  double axis_deg = 0.0;     // sqrt(trace of the axis' 2×2 tangent covariance), degrees
  double offset = 0.0;       // V
  std::optional<Eigen::Vector3d> position_mm;  // per coordinate; absent if not estimated
};

struct AccelerometerCalibration {
  std::string channel;
  double sensitivity = 0.0;  // V/(mm/s²), > 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit, {H}
  double offset = 0.0;                               // V
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // {H}
  std::optional<AccelerometerStd> std;
};

struct GyroscopeStd {
  double sensitivity = 0.0;  // V/(rad/s)
  double axis_deg = 0.0;
  double offset = 0.0;  // V
};

struct GyroscopeCalibration {
  std::string channel;
  double sensitivity = 0.0;  // V/(rad/s), > 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double offset = 0.0;  // V
  std::optional<GyroscopeStd> std;
};

struct ChannelOffset {
  double offset = 0.0;  // V
  std::optional<double> std;
};

struct SessionOffsets {
  std::string session;
  std::vector<std::pair<std::string, ChannelOffset>> channels;  // channel → offset
};

struct Calibration {
  double gravity_mm_s2 = kDefaultGravityMmS2;
  std::vector<AccelerometerCalibration> accelerometers;
  std::vector<GyroscopeCalibration> gyroscopes;
  // Order as listed in the file; the top-level offsets are those of the last session.
  std::vector<SessionOffsets> session_offsets;
  nlohmann::ordered_json covariance;  // null when absent
  nlohmann::ordered_json provenance;  // null when absent: method, trials, residuals, version

  const AccelerometerCalibration* FindAccelerometer(const std::string& channel) const;
  const GyroscopeCalibration* FindGyroscope(const std::string& channel) const;
  // The offset of `channel` in session_offsets of `session`, if there is one.
  std::optional<double> SessionOffset(const std::string& session,
                                      const std::string& channel) const;
};

}  // namespace shct
