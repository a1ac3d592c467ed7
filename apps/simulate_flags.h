#pragma once
// The simulator's options from the flags of `simulate` (shared with `demo`).

#include "core/status.h"
#include "sim/options.h"

namespace shct::apps {

// Errors: a --accelerometer_only_sessions list that is not comma-separated positive
// session numbers (the range is checked by CampaignOptions::Check).
StatusOr<sim::CampaignOptions> CampaignOptionsFromFlags();

}  // namespace shct::apps
