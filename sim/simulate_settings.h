#pragma once
// The settings of `shct simulate` as a user gives them (apps/flags.cc and
// shct.simulate's keyword arguments: the same names, units and defaults), and their one
// translation into the simulator's CampaignOptions (sim/options.h).
// Both front ends fill a SimulateSettings and call CampaignOptionsFrom, so that a value
// the CLI refuses is refused by Python with the same message.

#include <cstdint>
#include <optional>
#include <string>

#include "core/status.h"
#include "sim/options.h"

namespace shct::sim {

struct SimulateSettings {
  uint64_t seed = 1;            // random seed of the campaign (same seed, same files)
  int sessions = 1;             // calibration sessions (days) with drifted offsets
  double duration_scale = 1.0;  // multiplies every trial's duration (0 < x ≤ 10)
  bool mp_free_swing = false;   // the single pendulum swings freely (ill-conditioned)
  // Noise, mV rms; unset: 0.4 and 0.3, or the impact helmet's own (0.5, 1) with
  // impact_helmet.
  std::optional<double> acc_noise_mv, gyro_noise_mv;
  double marker_noise_mm = 0.4;          // mm rms per coordinate
  double encoder_resolution_deg = 0.01;  // quantisation step, deg
  int adc_bits = 16;                     // over 0–5 V (0 = no quantisation)
  double marker_outlier_fraction = 0.0;  // SO marker frames with one marker jumped
  double acc_spike_fraction = 0.0;       // accelerometer samples spiked
  double offset_drift_v = 0.02;          // rms drift of the offsets between sessions, V
  double rest_tilt_deg = 0.0;            // rest trials turned about x of {H}, deg
  // Comma-separated session numbers (1 = the first) without gyro columns; "" = none.
  std::string accelerometer_only_sessions;
  bool c3d = false;                // SO trials as C3D
  bool multipos = false;           // a multipos trial in every session
  uint64_t helmet_seed = 0;        // seed of the helmet's manufacturing spread (0 = seed)
  std::string sensitivity_change;  // CHANNEL:PERCENT, e.g. "acc_5:1"; "" = none
  int impact_trials = 0;           // head-impact trials in session 1
  bool impact_helmet = false;      // an impact-grade helmet
  std::string fault;               // channel faults (sim/faults.h ParseFaults); "" = none
};

// The campaign options of `s`. Errors, one line each naming the flag
// (--accelerometer_only_sessions, --sensitivity_change, --fault): the messages of
// `shct simulate`. The ranges are CampaignOptions::Check's, which the caller runs on the
// result (`shct demo` changes some options first).
StatusOr<CampaignOptions> CampaignOptionsFrom(const SimulateSettings& s);

}  // namespace shct::sim
