#pragma once
// Readable summaries of calibrations: the per-channel table the calibrate-* commands
// print, and the comparison of an estimated calibration with a known truth (the
// simulator's truth.json) that `shct demo` prints and the tests assert on.

#include <string>
#include <vector>

#include "core/calibration.h"

namespace shct {

// One row per channel: S (with σ), axis and its angle σ, offset, position (with σ).
// Units: volts, or the unit of a multi-position calibration's trial (provenance
// "channel_unit", e.g. counts: S in counts/(mm/s²), offsets and σ_O in counts).
std::string FormatCalibrationTable(const Calibration& c);

// Errors of `estimated` against `truth`, over the channels present in both.
struct ErrorSummary {
  int channels = 0;
  double sensitivity_pct_rms = 0.0;  // rms of (S − S_true)/S_true, %
  double axis_deg_rms = 0.0;         // rms angle between n and n_true, deg
  double offset_mv_rms = 0.0;        // rms of O − O_true, mV
  double position_mm_rms = 0.0;      // rms per coordinate of r − r_true, mm (accels)
  // Mean of the reported σ over the same channels (0 when not reported), same units.
  double sensitivity_std_pct = 0.0, axis_std_deg = 0.0, offset_std_mv = 0.0,
         position_std_mm = 0.0;
};
ErrorSummary CompareAccelerometers(const Calibration& estimated,
                                   const Calibration& truth);
ErrorSummary CompareGyroscopes(const Calibration& estimated, const Calibration& truth);

// "label  S 0.031 % (σ 0.02)  axis 0.05° ..." one line.
std::string FormatErrorSummary(const std::string& label,
                               const ErrorSummary& e,
                               bool positions);

// `c` with the top-level offsets of `session` (its session_offsets; a channel without
// one keeps its own), to compare a calibration of that session alone with a truth whose
// top level is another session's (the simulator's truth.json: the last session's,
// SPEC §5.4).
Calibration WithSessionOffsets(Calibration c, const std::string& session);

}  // namespace shct
