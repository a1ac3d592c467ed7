#pragma once
// Helmet description YAML (SPEC §5.2): the helmet's channels, sites and markers.
//
//   accelerometers: [acc_1, acc_2, acc_3]        # required, at least one
//   gyroscopes: [gyro_1, gyro_2, gyro_3]         # optional, default none
//   sites:                                       # optional, default none
//     - {name: s1, channels: [acc_1, acc_2, acc_3]}
//     - {name: s2, channels: [acc_4], element_location_tolerance_mm: [0.5, 0.5, 0.5]}
//   markers: [H1, H2, H3, H4]                    # optional; if any, at least 3
//   element_location_tolerance_mm: [2, 2, 2]     # optional, default [2, 2, 2]
//
// element_location_tolerance_mm (issue 18; core/helmet.h, where the default is
// reasoned): the 1-σ, mm per axis of {H}, of where a sensing element sits relative to
// the point the SO wand touches; a site's own value overrides the helmet's for its
// channels. Absent: the default applies, HelmetDescription::
// element_location_tolerance_is_default says so (inspect and calibrate-so report it).
//
// Checks (SPEC §5: "file:line:col: what was expected", nothing else reported):
// - channel names are trial column names: accelerometers `acc_<N>`, gyroscopes
//   `gyro_<N>` (core/trial.h ClassifyColumn); no channel listed twice;
// - a site has a unique non-empty name and a non-empty list of channels, each one of
//   the listed accelerometers and none in two sites;
// - markers are unique names usable as `<M>_x` column prefixes (no comma, quote or
//   white space); 1 or 2 markers is refused because the SO rigid fit needs 3;
// - element_location_tolerance_mm is 3 finite numbers ≥ 0 (negative, NaN, .inf or a
//   list of another length is refused).
// Unknown keys are ignored (extend, never break).
//
// Example usage:
//   StatusOr<HelmetDescription> helmet = ReadHelmetYaml("helmet.yaml");
//   if (!helmet.ok()) return helmet.status();

#include <string>
#include <string_view>

#include "core/helmet.h"
#include "core/status.h"

namespace shct {

// Reads and validates `path`; the result's `path` is set to it.
StatusOr<HelmetDescription> ReadHelmetYaml(const std::string& path);
// Same, from text; `name` is used in messages and as the result's `path`.
StatusOr<HelmetDescription> ParseHelmetYaml(std::string_view text,
                                            const std::string& name);
// Writes atomically (SPEC §5); refuses (writing nothing) a description that would not
// read back.
Status WriteHelmetYaml(const std::string& path, const HelmetDescription& helmet);

}  // namespace shct
