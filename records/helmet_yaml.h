#pragma once
// Helmet description YAML (SPEC §5.2): the helmet's channels, sites and markers.
//
//   accelerometers: [acc_1, acc_2, acc_3]        # required, at least one
//   gyroscopes: [gyro_1, gyro_2, gyro_3]         # optional, default none
//   sites:                                       # optional, default none
//     - {name: s1, channels: [acc_1, acc_2, acc_3]}
//   markers: [H1, H2, H3, H4]                    # optional; if any, at least 3
//
// Checks (SPEC §5: "file:line:col: what was expected", nothing else reported):
// - channel names are trial column names: accelerometers `acc_<N>`, gyroscopes
//   `gyro_<N>` (core/trial.h ClassifyColumn); no channel listed twice;
// - a site has a unique non-empty name and a non-empty list of channels, each one of
//   the listed accelerometers and none in two sites;
// - markers are unique names usable as `<M>_x` column prefixes (no comma, quote or
//   white space); 1 or 2 markers is refused because the SO rigid fit needs 3.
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
