#pragma once
// Drift of a calibration against a reference (`shct calibrate-static --reference`):
// per channel present in both, ΔS, Δaxis (deg), ΔO and each in units of the combined
// σ = √(σ² + σ_ref²) (σ_ref 0 where the reference has no std; the z is NaN where the
// combined σ is 0). A channel is flagged when any |z| exceeds max_sigmas.
//
// Example usage:
//   std::vector<ChannelDrift> d = CompareCalibrations(now, reference, 3.0);
//   std::cout << FormatDriftTable(d, 3.0);

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration.h"

namespace shct {

struct ChannelDrift {
  std::string channel;
  bool gyro = false;
  double d_sensitivity = 0.0, d_axis_deg = 0.0, d_offset = 0.0;
  double relative_sensitivity = 0.0;  // ΔS / S_ref
  double z_sensitivity = 0.0, z_axis = 0.0, z_offset = 0.0;
  bool flagged = false;
};

// Accelerometers first, then gyros, each in the order of `now`.
std::vector<ChannelDrift> CompareCalibrations(const Calibration& now,
                                              const Calibration& reference,
                                              double max_sigmas = 3.0);
std::string FormatDriftTable(const std::vector<ChannelDrift>& drift, double max_sigmas);

// The drift table for a calibration's provenance (key "drift", written by
// `calibrate-static --reference`): {"reference": path, "max_sigmas", "flagged": count,
// "channels": [{channel, gyro, d_sensitivity, relative_sensitivity, d_axis_deg,
// d_offset, z_sensitivity, z_axis, z_offset, flagged}]}; d_sensitivity in the channel
// unit per mm/s² (accelerometers) or per rad/s (gyros), d_offset in the channel unit;
// a z whose combined σ is 0 is null.
nlohmann::ordered_json DriftJson(const std::vector<ChannelDrift>& drift,
                                 double max_sigmas,
                                 const std::string& reference_path);

}  // namespace shct
