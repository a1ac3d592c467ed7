#pragma once
// Verification result JSON (SPEC §5.6): RMSE between helmet and reference kinematics.
//
//   {"frames": N, "rmse": {"wdot_norm": .., "a_norm": .., "w_norm": ..,
//    "wdot_xyz": [.., .., ..], "a_xyz": [..], "w_xyz": [..]}}
//
// Units as the kinematics (SPEC §5.5): ω̇ rad/s², a mm/s², ω rad/s. Every key is
// required on reading; `frames` is a non-negative integer, every RMSE a finite number
// ≥ 0. Unknown keys are ignored. Errors: "file:line:col: malformed JSON: ..." or
// "file: rmse.a_xyz: expected 3 numbers ...".

#include <string>
#include <string_view>

#include "core/kinematics.h"
#include "core/status.h"

namespace shct {

StatusOr<VerificationResult> ReadVerificationJson(const std::string& path);
// Same, from text; `name` is used in messages.
StatusOr<VerificationResult> ParseVerificationJson(std::string_view text,
                                                   const std::string& name);
// Writes atomically (SPEC §5), 2-space indent, doubles in round-trip precision; refuses
// (writing nothing) non-finite or negative values.
Status WriteVerificationJson(const std::string& path, const VerificationResult& result);

}  // namespace shct
