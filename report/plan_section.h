#pragma once
// The plan section of `shct report --plan=prediction.json` (issue 22): the σ predicted
// before the session was recorded (`shct plan`, format shct-plan-prediction/1, data
// contract §15) against the σ the calibration reports. The prediction is of refine's
// STATISTICAL part, so the obtained σ is the calibration's uncertainty_budget component
// "statistical" where the provenance has one (refine and the linear commands write it),
// else its std (and the section says so).
//
// Data (data["plan"]): file, obtained ("statistical" or "std"), rows [{channel, class,
// unit, predicted, obtained, ratio}], classes [{class, n, median_ratio, worst_ratio,
// worst_channel}] (ratio = obtained / predicted: 1 when the session went as planned).

#include <nlohmann/json.hpp>
#include <string>

#include "core/calibration.h"
#include "core/status.h"

namespace shct {

// Errors: a file that cannot be read or is not a plan prediction (naming it).
StatusOr<nlohmann::ordered_json> PlanSection(const std::string& prediction_path,
                                             const Calibration& calibration);

}  // namespace shct
