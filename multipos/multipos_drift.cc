#include "multipos/multipos_drift.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "core/format.h"
#include "core/units.h"
#include "models/geometry.h"

namespace shct {
namespace {

// Δ / √(σ² + σ_ref²), NaN where the combined σ is 0.
double Z(double d, double s1, double s2) {
  const double s = std::sqrt(s1 * s1 + s2 * s2);
  return s > 0.0 ? d / s : std::nan("");
}

// One channel's drift. `Channel` is AccelerometerCalibration or GyroscopeCalibration:
// both have sensitivity, axis, offset and an optional std with sensitivity, axis_deg,
// offset (core/calibration.h).
template <typename Channel>
ChannelDrift Drift(const Channel& now, const Channel& ref, bool gyro, double max_sigmas) {
  using Std = typename decltype(now.std)::value_type;
  const Std s = now.std.value_or(Std());
  const Std s0 = ref.std.value_or(Std());
  ChannelDrift d;
  d.channel = now.channel;
  d.gyro = gyro;
  d.d_sensitivity = now.sensitivity - ref.sensitivity;
  d.relative_sensitivity = ref.sensitivity != 0.0
                               ? (now.sensitivity - ref.sensitivity) / ref.sensitivity
                               : std::nan("");
  d.d_axis_deg = AngleBetweenDeg(now.axis, ref.axis);
  d.d_offset = now.offset - ref.offset;
  d.z_sensitivity = Z(d.d_sensitivity, s.sensitivity, s0.sensitivity);
  d.z_axis = Z(d.d_axis_deg, s.axis_deg, s0.axis_deg);
  d.z_offset = Z(d.d_offset, s.offset, s0.offset);
  for (double v : {d.z_sensitivity, d.z_axis, d.z_offset})
    if (std::abs(v) > max_sigmas) d.flagged = true;
  return d;
}

// The drift of every channel of `now` that `find` (channel → reference's channel or
// null) finds in the reference.
template <typename Channel, typename Find>
void AddDrifts(const std::vector<Channel>& now,
               Find find,
               bool gyro,
               double max_sigmas,
               std::vector<ChannelDrift>* out) {
  for (const Channel& c : now)
    if (const Channel* r = find(c.channel))
      out->push_back(Drift(c, *r, gyro, max_sigmas));
}

}  // namespace

std::vector<ChannelDrift> CompareCalibrations(const Calibration& now,
                                              const Calibration& reference,
                                              double max_sigmas) {
  std::vector<ChannelDrift> out;
  AddDrifts(
      now.accelerometers,
      [&](const std::string& c) { return reference.FindAccelerometer(c); }, false,
      max_sigmas, &out);
  AddDrifts(
      now.gyroscopes, [&](const std::string& c) { return reference.FindGyroscope(c); },
      true, max_sigmas, &out);
  return out;
}

std::string FormatDriftTable(const std::vector<ChannelDrift>& drift, double max_sigmas) {
  std::string out =
      "drift against the reference (Δ and Δ/σ, σ combined; flagged beyond " +
      internal::FormatFixed(max_sigmas, 1) + " σ):\n";
  char buf[256];
  std::snprintf(buf, sizeof(buf), "  %-10s %12s %8s %10s %8s %12s %8s\n", "channel",
                "dS/S", "dS/σ", "daxis_deg", "/σ", "dO", "dO/σ");
  out += buf;
  size_t flagged = 0;
  for (const ChannelDrift& d : drift) {
    // ΔS relative to the reference's S (the sensitivity's unit is the channel's own).
    std::snprintf(
        buf, sizeof(buf), "  %-10s %11.3f%% %8.1f %10.3f %8.1f %12.4g %8.1f%s\n",
        d.channel.c_str(), 100.0 * d.relative_sensitivity, d.z_sensitivity, d.d_axis_deg,
        d.z_axis, d.d_offset, d.z_offset, d.flagged ? "  DRIFT" : "");
    out += buf;
    flagged += d.flagged;
  }
  out += std::to_string(flagged) + " channel(s) flagged\n";
  return out;
}

nlohmann::ordered_json DriftJson(const std::vector<ChannelDrift>& drift,
                                 double max_sigmas,
                                 const std::string& reference_path) {
  using Json = nlohmann::ordered_json;
  auto finite = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  Json channels = Json::array();
  size_t flagged = 0;
  for (const ChannelDrift& d : drift) {
    channels.push_back({{"channel", d.channel},
                        {"gyro", d.gyro},
                        {"d_sensitivity", d.d_sensitivity},
                        {"relative_sensitivity", finite(d.relative_sensitivity)},
                        {"d_axis_deg", d.d_axis_deg},
                        {"d_offset", d.d_offset},
                        {"z_sensitivity", finite(d.z_sensitivity)},
                        {"z_axis", finite(d.z_axis)},
                        {"z_offset", finite(d.z_offset)},
                        {"flagged", d.flagged}});
    flagged += d.flagged;
  }
  return {{"reference", reference_path},
          {"max_sigmas", max_sigmas},
          {"flagged", flagged},
          {"channels", channels}};
}

}  // namespace shct
