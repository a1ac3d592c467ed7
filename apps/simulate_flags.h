#pragma once
// The simulator's options from the flags of `simulate` (shared with `demo`).

#include <nlohmann/json.hpp>

#include "core/kinematics.h"
#include "core/status.h"
#include "sim/options.h"

namespace shct::apps {

// The flags as a sim::SimulateSettings, through its one translation
// sim::CampaignOptionsFrom (sim/simulate_settings.h; shct.simulate uses the same).
// Errors: a --accelerometer_only_sessions list that is not comma-separated positive
// session numbers (the range is checked by CampaignOptions::Check); a
// --sensitivity_change that is not CHANNEL:PERCENT; a --fault that sim::ParseFaults
// refuses (its channels and times are checked by Campaign::Create).
StatusOr<sim::CampaignOptions> CampaignOptionsFromFlags();

// The truth metrics of one simulated impact (impacts_truth.json "metrics"): the impact
// criteria of impact/ with their default filters, from its truth kinematics —
// the same definitions `shct impact` applies to the measured kinematics.
nlohmann::ordered_json ImpactTruthMetrics(const KinematicsSeries& truth);

}  // namespace shct::apps
