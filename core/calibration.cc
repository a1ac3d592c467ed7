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

std::optional<double> Calibration::SessionOffset(const std::string& session,
                                                 const std::string& channel) const {
  for (const SessionOffsets& so : session_offsets) {
    if (so.session != session) continue;
    for (const auto& [name, off] : so.channels)
      if (name == channel) return off.offset;
  }
  return std::nullopt;
}

}  // namespace shct
