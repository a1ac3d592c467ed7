#include "core/calibration.h"

namespace shct {

bool IsChannelHealthState(const std::string& state) {
  return state == kChannelDead || state == kChannelRailed || state == kChannelImplausible;
}

const ChannelModeDelta* CalibrationMode::Find(const std::string& channel) const {
  for (const auto& [name, d] : channels)
    if (name == channel) return &d;
  return nullptr;
}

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

std::vector<std::pair<std::string, ChannelHealth>> Calibration::MarkedChannels() const {
  std::vector<std::pair<std::string, ChannelHealth>> out;
  for (const auto& a : accelerometers)
    if (a.health) out.emplace_back(a.channel, *a.health);
  for (const auto& g : gyroscopes)
    if (g.health) out.emplace_back(g.channel, *g.health);
  return out;
}

}  // namespace shct
