#pragma once
// The verification section of `shct report`: the helmet's kinematics against the
// encoder reference (ReportInputs measured_path, reference_path), exactly as
// verify/verify.h compares them (PairAndFilter, VerificationRmse): the RMSE table and,
// over the paired frames, the two series and their difference as the RMSE sees it
// (both filtered alike, the trimmed span), as min/max envelopes (report/decimate.h).
//
// Data (data["verification"]): quantities [{key, label, unit, t, decimated, helmet,
// reference}], errors [{key, label, unit, t, decimated, series}] (ω̇, a₀ − g, ω);
// the summary's row (data["summary"]["verification"]): measured, reference, frames,
// filter, trim_s, rows [{quantity, unit, norm, xyz, reference_rms, percent}].

#include <cstddef>
#include <nlohmann/json.hpp>

#include "core/status.h"
#include "report/report.h"

namespace shct {

// `summary` receives the summary's row; `points` is increased by the values plotted.
// Errors: a file that cannot be read, series that cannot be paired (naming both).
StatusOr<nlohmann::ordered_json> VerificationSection(const ReportInputs& inputs,
                                                     const ReportOptions& options,
                                                     nlohmann::ordered_json* summary,
                                                     size_t* points);

}  // namespace shct
