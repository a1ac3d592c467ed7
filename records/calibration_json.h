#pragma once
// Helmet calibration JSON (SPEC §5.4, the seed's 'cluster casco').
//
//   {
//     "format": "shct-calibration/1",              required, exactly this
//     "gravity_mm_s2": 9810,                       optional, default 9810, > 0
//     "accelerometers": [{"channel": "acc_1", "sensitivity": 2.04e-6,
//                         "axis": [1, 0, 0], "offset": 2.5, "position_mm": [105, 0, 40],
//                         "std": {"sensitivity": .., "axis_deg": .., "offset": ..,
//                                 "position_mm": [..]}}],   std and its position_mm
//                                 optional; "health": {...} optional (below)
//     "gyroscopes": [{"channel": "gyro_1", "sensitivity": 0.076, "axis": [1, 0, 0],
//                     "offset": 2.5, "std": {"sensitivity": .., "axis_deg": .., "offset":
//                     ..}, "health": {...}}],          health optional (below)
//     "session_offsets": {"<session>": {"<channel>": {"offset": .., "std": ..}}},
//     optional "covariance": {...},                         optional, free-form, kept as
//     is "provenance": {...}                          optional, free-form, kept as is
//   }
//
// Reading checks: accelerometer channels are `acc_<N>`, gyroscopes `gyro_<N>`, no
// channel twice; at least one channel; sensitivity > 0; every number finite; every
// std ≥ 0; an axis is a unit vector within kCalibrationAxisTolerance (1e-3) of norm 1
// and is normalised on reading (so files printed with a few digits, e.g. from MATLAB,
// still load; anything further off is a mistake, not rounding); session_offsets name
// only channels of this calibration and keep the file order (sessions and channels).
// `accelerometers` and `gyroscopes` may be absent (an accelerometer-only cluster A, a
// gyro-only cluster G). The reader does not enforce that the top-level offsets equal
// the last session's (SPEC §5.4 states it for writers). Unknown keys are ignored.
// "health" marks a channel a calibration command found unusable (core/calibration.h
// ChannelHealth): {"state": "dead" | "railed" | "implausible", "command": ..,
// "trial": .., "detail": ..} (command, trial, detail optional strings), or the state
// alone as a string; absent = healthy, so files without it read as before, and
// readers that do not know the key still read every channel. The reader keeps it
// (Calibration::MarkedChannels) and the writer writes it back; Calibration::path is
// set to the file read.
// "covariance.modes" (optional; core/calibration.h CalibrationMode, docs/data-contract.md
// §7) is read into Calibration::modes and removed from Calibration::covariance (the rest
// of the covariance stays free-form); the writer puts it back (creating the covariance
// object if needed). Each entry: {"name": unique non-empty string, "component": a
// budget component (core/uncertainty_budget.h), "channels": {"<channel of this
// calibration>": {"sensitivity": δS, "axis": [3], "offset": δO, "position_mm": [3]
// (accelerometers only)}}}, every key of a channel optional (0), numbers finite.
// Errors: "file:line:col: malformed JSON: ..." for syntax, "file: <path>: what" for
// content, e.g. "A.json: accelerometers[3].axis: expected 3 numbers [x, y, z], ...",
// with 0-based indices.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "core/calibration.h"
#include "core/status.h"

namespace shct {

// Largest accepted | |axis| − 1 | in a calibration file.
constexpr double kCalibrationAxisTolerance = 1e-3;

StatusOr<Calibration> ReadCalibrationJson(const std::string& path);
// Same, from text; `name` is used in messages.
StatusOr<Calibration> ParseCalibrationJson(std::string_view text,
                                           const std::string& name);
// Same, from a parsed document.
StatusOr<Calibration> CalibrationFromJson(const nlohmann::ordered_json& json,
                                          const std::string& name);
// Writes atomically (SPEC §5), 2-space indent, doubles in round-trip precision; refuses
// (writing nothing) a calibration that would not read back.
Status WriteCalibrationJson(const std::string& path, const Calibration& calibration);
// The text WriteCalibrationJson writes (same refusals, `path` only for messages), for
// writers that commit it together with other files (io/atomic_file.h CommitTogether).
StatusOr<std::string> FormatCalibrationJson(const std::string& path,
                                            const Calibration& calibration);
// The same content the writer writes; keys in SPEC order, absent optional parts
// omitted (std, std.position_mm, session_offsets, covariance, provenance).
nlohmann::ordered_json CalibrationToJson(const Calibration& c);

}  // namespace shct
