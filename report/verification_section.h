#pragma once
// The verification section of `shct report`: the helmet's kinematics against the
// encoder reference (ReportInputs measured_path, reference_path), exactly as
// verify/verify.h compares them (PairAndFilter, VerificationRmse): the RMSE table and,
// over the paired frames, the two series and their difference as the RMSE sees it
// (both filtered alike, the trimmed span), as min/max envelopes (report/decimate.h).
// And the helmet kinematics' consistency verdict (issue 19): its file's first comment
// line (io/kinematics_csv.h ReadKinematicsConsistency) — consistent, or the channel(s),
// kind and span, and the policy applied (warn: every channel kept; exclude: "re-estimated
// without …") — and, when the file has the consistency_chi2 column, χ²/dof over its
// frames (decimated like the others); a file without the line (written before the
// check, or not by `kinematics`) says "not checked (written before the consistency
// check)".
//
// Data (data["verification"]): quantities [{key, label, unit, t, decimated, helmet,
// reference}], errors [{key, label, unit, t, decimated, series}] (ω̇, a₀ − g, ω),
// consistency {state ("consistent", "inconsistent", "not checked", "absent"), verdict
// (the sentence shown), line (the file's verdict as written, "" when absent),
// channels, kind, t_start, t_end, finding, policy, rest_finding, dof, method,
// mean_chi2, chi2: null or {per_dof (false: raw χ², the dof unknown), t, decimated,
// series [χ²/dof]}};
// the summary's row (data["summary"]["verification"]): measured, reference, frames,
// filter, trim_s, rows [{quantity, unit, norm, xyz, reference_rms, percent}],
// consistency {state, verdict}.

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
