// SimulateSettings → CampaignOptions; see sim/simulate_settings.h.
#include "sim/simulate_settings.h"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "sim/faults.h"

namespace shct::sim {
namespace {

// "2" or "2,3" → {2, 3}; an empty list is none.
Status ParseSessionNumbers(const std::string& flag,
                           const std::string& text,
                           std::vector<int>* out) {
  out->clear();
  if (text.empty()) return Status::Ok();
  std::stringstream list(text);
  for (std::string item; std::getline(list, item, ',');) {
    size_t used = 0;
    int n = 0;
    try {
      n = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || n < 1)
      return Status::Error("--" + flag + ": \"" + item +
                           "\" is not a session number (expected e.g. 2 or 2,3; 1 = the "
                           "first session)");
    out->push_back(n);
  }
  if (!text.empty() && text.back() == ',')
    return Status::Error("--" + flag + ": empty item at the end of \"" + text + "\"");
  return Status::Ok();
}

// "acc_5:1" → {acc_5, 0.01}; empty is none.
Status ParseSensitivityChange(const std::string& flag,
                              const std::string& text,
                              CampaignOptions::SensitivityChange* out) {
  *out = {};
  if (text.empty()) return Status::Ok();
  const size_t colon = text.find(':');
  double percent = 0.0;
  size_t used = 0;
  if (colon != std::string::npos && colon > 0) {
    try {
      percent = std::stod(text.substr(colon + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
  }
  if (colon == std::string::npos || colon == 0 || used == 0 ||
      used != text.size() - colon - 1 || !std::isfinite(percent))
    return Status::Error("--" + flag + ": \"" + text +
                         "\" is not CHANNEL:PERCENT (expected e.g. acc_5:1 for +1 %)");
  out->channel = text.substr(0, colon);
  out->fraction = percent / 100.0;
  return Status::Ok();
}

}  // namespace

StatusOr<CampaignOptions> CampaignOptionsFrom(const SimulateSettings& s) {
  CampaignOptions o =
      s.impact_helmet ? CampaignOptions::ImpactHelmet() : CampaignOptions();
  o.seed = s.seed;
  o.sessions = s.sessions;
  o.duration_scale = s.duration_scale;
  o.mp_free_swing = s.mp_free_swing;
  o.offset_drift_v = s.offset_drift_v;
  o.truth.rest_tilt_deg = s.rest_tilt_deg;
  // The impact helmet keeps its own noise unless given.
  if (s.acc_noise_mv || !s.impact_helmet)
    o.noise.acc_noise_v = s.acc_noise_mv.value_or(0.4) * 1e-3;
  if (s.gyro_noise_mv || !s.impact_helmet)
    o.noise.gyro_noise_v = s.gyro_noise_mv.value_or(0.3) * 1e-3;
  o.impact_trials = s.impact_trials;
  o.noise.marker_noise_mm = s.marker_noise_mm;
  o.noise.encoder_resolution_deg = s.encoder_resolution_deg;
  o.noise.adc_bits = s.adc_bits;
  o.noise.marker_outlier_fraction = s.marker_outlier_fraction;
  o.noise.acc_spike_fraction = s.acc_spike_fraction;
  SHCT_RETURN_IF_ERROR(ParseSessionNumbers("accelerometer_only_sessions",
                                           s.accelerometer_only_sessions,
                                           &o.accelerometer_only_sessions));
  if (s.c3d) o.so_format = SoTrialFormat::kC3d;
  o.multipos_trial = s.multipos;
  o.truth.seed = s.helmet_seed;
  SHCT_RETURN_IF_ERROR(ParseSensitivityChange("sensitivity_change", s.sensitivity_change,
                                              &o.sensitivity_change));
  StatusOr<std::vector<ChannelFault>> faults = ParseFaults(s.fault);
  if (!faults.ok()) return Status::Error("--fault: " + faults.status().message());
  o.faults = *faults;
  return o;
}

}  // namespace shct::sim
