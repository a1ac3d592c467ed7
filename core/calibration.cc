#include "core/calibration.h"

namespace shct {

const AccelerometerCalibration* Calibration::FindAccelerometer(
    const std::string& channel) const {
  for (const auto& a : accelerometers)
    if (a.channel == channel) return &a;
  return nullptr;
}

const GyroscopeCalibration* Calibration::FindGyroscope(const std::string& channel) const {
  for (const auto& g : gyroscopes)
    if (g.channel == channel) return &g;
  return nullptr;
}

}  // namespace shct
