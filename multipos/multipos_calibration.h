#pragma once
// `shct calibrate-static` (issue 11): field check without a rig. The helmet is put by
// hand in a series of static attitudes ("holds") after a first rest period; every
// accelerometer's sensitivity, axis and offset follow from gravity alone
// (models/multipos.h), every gyro's from the rotations between the holds.
//
// CalibrateMultipos runs three stages, each described in its header:
//   holds (multipos/multipos_holds.h, public: DetectHolds, HoldStatistic) — the static
//     periods and the accelerometers' rest noise σ_i;
//   accelerometers (multipos/multipos_accelerometers.h) — hold means, the linear
//     (ellipsoid) initial guess, the joint robust Ceres solve, the gauge (by the
//     reference, else by the channels), the covariance and that of the gravity
//     directions Σ_u; refusal when the holds do not span gravity in three directions;
//   gyros (multipos/multipos_gyros.h) — the moves between the holds, the integrated
//     gyros carrying gravity from one hold to the next, the covariance propagated
//     from Σ_u and the residuals.
// The drift of the result against a reference (`--reference`) is in
// multipos/multipos_drift.h.
//
// Example usage:
//   StatusOr<MultiposResult> r = CalibrateMultipos(session, MultiposOptions(), nullptr,
//                                                  &warnings);

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "core/trial.h"
#include "multipos/multipos_drift.h"
#include "multipos/multipos_holds.h"
#include "multipos/multipos_types.h"

namespace shct {

// The first `multipos` trial of `session`; `reference` (may be null) fixes the gauge
// (header). Errors: no multipos trial, fewer than min_holds holds, holds not spanning
// gravity, a solver failure. `warnings` receives the readers' and the procedure's.
StatusOr<MultiposResult> CalibrateMultipos(const SessionManifest& session,
                                           const MultiposOptions& options,
                                           const Calibration* reference,
                                           Warnings* warnings);

// What `calibrate-static` prints before the calibration table: the holds found (start
// and end s, frames), the frame's gauge, |a| − g over the holds (rms, within holds,
// hold means; the linear guess's) and, with gyro moves, the gravity carried by the
// gyros against the measured one.
std::string FormatMultiposSummary(const MultiposResult& r);

}  // namespace shct
