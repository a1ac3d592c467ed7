#pragma once
// The multi-position section of `shct report` (issue 11): a calibration written by
// `shct calibrate-static` (multipos/multipos_calibration.h) shown against the session's
// `multipos` trial. report/report.cc uses it instead of the rig trials' residuals when
// IsMultiposCalibration; report/web/report.js draws it (data key "multipos").
//
// Everything shown comes from the calibration's provenance (the holds, the residuals,
// the noise, |a| − g, the gyros, the drift verdict) or from the trial itself (the
// accelerometer channels over time and the detector's statistic m(t), recomputed with
// calib's HoldStatistic and the provenance's noise and hold rule). The holds' frame
// indices are the trial's frames as the calibration read them (LoadSessionTrial).
//
// Data (data["multipos"]):
//   id, session, file, frames, sample_rate_hz, unit (the channels' unit, e.g.
//   "counts"), method, gauge, covariance
//   summary      holds (count), hold_frames, norm {rms, within_hold, hold_mean,
//                initial_rms} (|a| − g, mm/s²), gyros {moves, angle_rms_deg,
//                initial_angle_rms_deg, initialisation} or null, drift (the
//                provenance's "drift", calib DriftJson) or null, hold_rule
//   signal       t, decimated, channels (names), values (one series per channel, in
//                the unit; min/max envelope of report/decimate.h), statistic {t,
//                decimated, m, threshold} or null
//   channels     the accelerometers shown (helmet order), with noise σ_i, inflation
//                r_i, rms of the hold residuals (unit, σ)
//   holds        per hold: index (1-based), start_frame, end_frame (exclusive),
//                frames, start_s, end_s, mid_s, norm_error_mm_s2, gravity_in_helmet,
//                residual (V̄ − model per channel, unit), sigma (the σ of that hold
//                mean as the fit weighs it: σ_i · r_i / √frames), z = residual / sigma,
//                z_white = residual / (σ_i / √frames) (white noise alone)
//   worst        the 10 (hold, channel) residuals of largest |z|: hold, channel,
//                residual, sigma, z, z_white
//   moves        per gyro move: from_hold, to_hold (1-based), mid_s, angle_deg (the
//                angle between gravity carried by the integrated gyros and gravity
//                measured after the move)
//
// Errors (one line): more than one session, no multipos trial, a provenance that
// lacks or garbles the holds, a trial that is not the one calibrated (another file, or
// fewer frames than the holds reach), a unit that differs from the calibration's.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/session.h"
#include "core/status.h"
#include "report/report.h"

namespace shct {

// True for a calibration of `shct calibrate-static`: its provenance has "holds".
bool IsMultiposCalibration(const Calibration& calibration);

// A multi-position calibration calibrates the gyros only when its trial has three gyro
// columns and enough moves between the holds: the session's helmet gyros that
// `calibration` lacks are left out of `session` (health/channel_selection.h) and named
// in the returned warning ("" when none), so that CheckSameHelmet holds.
StatusOr<std::string> LeaveOutUncalibratedGyros(const Calibration& calibration,
                                                const std::string& calibration_path,
                                                SessionManifest* session);

struct MultiposSection {
  nlohmann::ordered_json section;  // data["multipos"] (header)
  // The summary's row of the trial: {id, session, kind, file, frames}.
  nlohmann::ordered_json trial;
  std::string unit;
  // Per channel of the helmet (its order), σ of a sample, in the unit: the
  // provenance's noise (accelerometers), the first hold's std (gyros).
  std::vector<double> acc_noise, gyro_noise;
  size_t points = 0;  // plotted values
  size_t plots = 0;   // charts the page draws for the section
};

// `session`, `calibration`: after the report's channel exclusion and helmet check.
StatusOr<MultiposSection> BuildMultiposSection(const SessionManifest& session,
                                               const Calibration& calibration,
                                               const std::string& calibration_path,
                                               const ReportOptions& options,
                                               Warnings* warnings);

}  // namespace shct
