#pragma once
// Helmet calibration (SPEC §5.4, the seed's 'cluster casco'): per accelerometer channel
// sensitivity S (V/(mm/s²)), unit axis n, offset O (V), position r (mm, {H}); per gyro
// S (V/(rad/s)), n, O. Optional 1-σ uncertainties, covariance and provenance, and a
// health mark on a channel that a calibration command found unusable (dead, railed or
// implausible; health/channel_health.h): such a channel keeps the numbers its command
// estimated, but they are not a calibration, and `kinematics` refuses to use it.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/units.h"

namespace shct {

constexpr const char* kCalibrationFormat = "shct-calibration/1";

// The mark of a channel found unusable (health/channel_health.h). In the JSON (SPEC §5.4,
// an extra key of the channel's entry):
//   "health": {"state": "dead", "command": "calibrate-dp", "trial": "dp_static.csv",
//              "detail": "constant 2.5013 V over 16000 frames"}
// A channel without it is healthy (files written before the mark existed included).
struct ChannelHealth {
  std::string state;    // kChannelDead, kChannelRailed or kChannelImplausible
  std::string command;  // the command that found it, e.g. "calibrate-dp"
  std::string trial;    // the trial it was seen in; empty for a finding on the fit
  std::string detail;   // what was measured, one phrase
};
constexpr const char* kChannelDead = "dead";                // no variation
constexpr const char* kChannelRailed = "railed";            // stuck at an ADC rail
constexpr const char* kChannelImplausible = "implausible";  // S or residual off
// True for the three states above.
bool IsChannelHealthState(const std::string& state);

struct AccelerometerStd {
  double sensitivity = 0.0;  // V/(mm/s²)
  double axis_deg = 0.0;     // sqrt(trace of the axis' 2×2 tangent covariance), degrees
  double offset = 0.0;       // V
  std::optional<Eigen::Vector3d> position_mm;  // per coordinate; absent if not estimated
};

struct AccelerometerCalibration {
  std::string channel;
  double sensitivity = 0.0;                               // V/(mm/s²), > 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();        // unit, {H}
  double offset = 0.0;                                    // V
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // {H}
  std::optional<AccelerometerStd> std;
  std::optional<ChannelHealth> health;  // present: unusable (see ChannelHealth)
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
  std::optional<ChannelHealth> health;  // present: unusable (see ChannelHealth)
};

struct ChannelOffset {
  double offset = 0.0;  // V
  std::optional<double> std;
};

struct SessionOffsets {
  std::string session;
  std::vector<std::pair<std::string, ChannelOffset>> channels;  // channel → offset
};

// A cross-channel mode of the calibration's covariance (issue 18): the change of every
// channel's parameters for a 1-σ move of one stated parameter common to them (a rig
// file's joint point or axis tilt, its mount, an encoder zero, g₀, the time base). A draw
// of the calibration is θ += Σ_m z_m d_m with ONE z_m ~ N(0, 1) per mode shared by all
// the channels it lists (records/calibration_json.h "covariance.modes"). The per-channel
// std (the budget's total) includes the modes; what is independent between channels is
// the rest (kinematics/kinematics_ml.h CalibrationUncertainty).
struct ChannelModeDelta {
  double sensitivity = 0.0;                               // δS, the channel's S unit
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();         // δn (⟂ n to first order)
  double offset = 0.0;                                    // δO, V
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // δr, mm (accelerometers)
};
struct CalibrationMode {
  std::string name;       // the parameter, e.g. "dp_rig.yaml mount origin y"; unique
  std::string component;  // its budget component (core/uncertainty_budget.h budget::k*)
  std::vector<std::pair<std::string, ChannelModeDelta>> channels;  // file order
  const ChannelModeDelta* Find(const std::string& channel) const;
};

struct Calibration {
  double gravity_mm_s2 = kDefaultGravityMmS2;
  std::vector<AccelerometerCalibration> accelerometers;
  std::vector<GyroscopeCalibration> gyroscopes;
  // Order as listed in the file; the top-level offsets are those of the last session.
  std::vector<SessionOffsets> session_offsets;
  nlohmann::ordered_json covariance;   // null when absent; without its "modes":
  std::vector<CalibrationMode> modes;  // covariance.modes (above); empty when absent
  nlohmann::ordered_json
      provenance;  // null when absent: method, trials, residuals, version
  // The file it was read from (records/calibration_json.h), for messages; empty if built
  // in memory.
  std::string path;

  const AccelerometerCalibration* FindAccelerometer(const std::string& channel) const;
  const GyroscopeCalibration* FindGyroscope(const std::string& channel) const;
  // The offset of `channel` in session_offsets of `session`, if there is one.
  std::optional<double> SessionOffset(const std::string& session,
                                      const std::string& channel) const;
  // The channels carrying a health mark, accelerometers then gyros, in file order.
  std::vector<std::pair<std::string, ChannelHealth>> MarkedChannels() const;
};

}  // namespace shct
