#pragma once
// Session manifest YAML (SPEC §5.7): one calibration session and its trials.
//
//   session: 2026-12-01          # required; kept as the text written (not a date)
//   helmet: helmet.yaml          # required; path relative to the manifest's folder
//   gravity_mm_s2: 9810          # optional, default 9810, > 0
//   sample_rate_std_ppm: 20      # optional, default 0 (the time base exact), >= 0:
//                                #   1-σ of every trial's sample rate, ppm (issue 18)
//   trials:                      # required (may be empty)
//     - {kind: so_wand, file: wand_s1.csv, site: s1, tip_mm: 100, tip_std_mm: 0.2}
//     - {kind: mp, file: mp_x.csv, rig: mp_x.yaml}
//     - {kind: rest, file: rest.csv, gravity_in_helmet: [0, 0, -1]}
//
// Every trial needs `kind` (one of so_reference, so_wand, so_motion, mp, dp_static,
// dp_dynamic, dp_verify, rest) and `file`. so_wand needs `site` (a site of the helmet)
// and `tip_mm` (> 0), and takes `tip_std_mm`, the 1-σ of tip_mm in mm (≥ 0; default
// core/session.h kDefaultTipStdMm = 0.5 mm, reasoned there); mp and dp_* need `rig`. rest
// takes `gravity_in_helmet`, the direction of g in {H}: any non-zero 3-vector, normalised
// on reading (so [0, 0, -9.81] is accepted and means upright); default [0, 0, -1]. Keys a
// kind does not use, and unknown keys, are ignored (extend, never break).
//
// Relative paths (trial files, helmet, rigs) are resolved against the manifest's
// folder; absolute ones are kept. A referenced file that does not exist is reported at
// the manifest's line:col with the resolved path. The helmet and every rig are read and
// validated (their own errors name their own file); a rig shared by several trials is
// read once.
//
// One g₀ (issue 18). The manifest's gravity_mm_s2 and its rigs' (records/rig_yaml.h)
// must agree: a stated value that differs from another stated one by more than 1e-5 of
// it (0.1 mm/s² at 9810: room for rounding, e.g. 9806.65 written as 9806.7, not for
// 9810 against 9806.65) is refused, naming both values and files ("session.yaml:3:16:
// gravity_mm_s2: 9810 mm/s² disagrees with the rig file dp.yaml:1 (gravity_mm_s2
// 9806.65, trial dp_static.csv); ..."; two rigs that disagree: the second rig's
// file:line). A value not stated is not a disagreement: the stated one wins — the
// manifest's if it states one, else the first rig's that does, else the default 9810 —
// and after reading the session and every rig_description carry that one value.

#include <string>

#include "core/session.h"
#include "core/status.h"

namespace shct {

// Reads the manifest, resolves trial/helmet/rig paths relative to the manifest's
// folder, reads the helmet and every rig, and validates. Records each entry's
// manifest_line (1-based).
StatusOr<SessionManifest> ReadSessionYaml(const std::string& path);
// Writes manifest fields as written (TrialEntry::file, ::rig, SessionManifest::helmet —
// relative paths), not the resolved ones; atomically, and only if the result would
// parse (the referenced files are not checked).
Status WriteSessionYaml(const std::string& path, const SessionManifest& session);

}  // namespace shct
