#pragma once
// Rig description YAML (SPEC §4.2, §5.3): a serial chain of revolute joints and the
// helmet mount in the last link.
//
//   gravity_mm_s2: 9810          # optional, default 9810, > 0
//   gravity_std_mm_s2: 0.5       # optional 1-σ of g₀, default 0
//   joints:                      # required; [] for SO, one for MP, two for DP
//     - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1, zero_deg: 0,
//        axis_std_deg: 0.01, point_std_mm: 0.1, zero_std_deg: 0.01,
//        resolution_deg: 0.01}
//   mount:                       # required: helmet frame in the last link
//     rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
//     origin_mm: [80, 0, -700]
//     rotation_std_deg: 0.01     # optional
//     origin_std_mm: 0.1         # optional
//
// Uncertainty of the description (issue 18, core/rig.h; every key optional): the 1-σ
// of the joint's axis direction (`axis_std_deg`, each of the two tilts ⟂ the axis),
// point (`point_std_mm`, each coordinate), encoder zero (`zero_std_deg`), of the
// mount's rotation (`rotation_std_deg`, about each axis of the last link) and origin
// (`origin_std_mm`, each coordinate), and of g₀ (`gravity_std_mm_s2`). Absent = 0 =
// exact as described. `resolution_deg`: the encoder's step, deg per count; absent = read
// from the trial (the smallest non-zero step of its column). A 1-σ must be a finite
// number >= 0 and the resolution > 0, else file:line:col names the key. Written only
// when non-zero (stated), so that a file without them reads back unchanged.
//
// Checks (SPEC §5: "file:line:col: what was expected"):
// - joint `axis`, `point_mm`, `encoder` are required, `zero_deg` defaults to 0;
// - an axis must be a unit vector: zero is refused, and so is a norm differing from 1
//   by more than kRigUnitTolerance (1e-6); an accepted axis is normalised exactly;
// - `encoder` is a trial column `enc_<N>`, no encoder used by two joints;
// - the mount rotation must be a rotation: max |RᵀR − I| ≤ 1e-6 and |det R − 1| ≤ 1e-6
//   (a reflection, det −1, is refused); it is kept as written.
// Unknown keys are ignored (extend, never break).

#include <string>
#include <string_view>

#include "core/rig.h"
#include "core/status.h"

namespace shct {

// Tolerance on |axis| − 1 and on the orthonormality of the mount rotation.
constexpr double kRigUnitTolerance = 1e-6;

// Reads and validates `path`; the result's `path` is set to it.
StatusOr<RigDescription> ReadRigYaml(const std::string& path);
// Same, from text; `name` is used in messages and as the result's `path`.
StatusOr<RigDescription> ParseRigYaml(std::string_view text, const std::string& name);
// Writes atomically (SPEC §5); refuses (writing nothing) a rig that would not read back.
Status WriteRigYaml(const std::string& path, const RigDescription& rig);

}  // namespace shct
