#pragma once
// The simulator's options from the flags of `simulate` (shared with `demo`).

#include "sim/options.h"

namespace shct::apps {

sim::CampaignOptions CampaignOptionsFromFlags();

}  // namespace shct::apps
