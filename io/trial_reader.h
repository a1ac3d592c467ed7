#pragma once
// Reading trial files (SPEC §5.1): the options shared by the CSV, .mat and C3D readers,
// and ReadTrial, which picks the reader by the file's content (io/trial_source.h).
//
// Example usage:
//   TrialReadOptions options;
//   options.required_columns = {"enc_1", "enc_2"};
//   Warnings warnings;
//   StatusOr<Trial> trial = ReadTrial("dp_dynamic.csv", options, &warnings);
//   if (!trial.ok()) return trial.status();    // "dp_dynamic.csv:12:5: ..."
//   for (const Warning& w : warnings) LOG(WARNING) << w.message;
//
// What both readers check (SPEC §5, "every reader rejects bad input with a message
// naming the file, the line and column, and what was expected"):
//   - a column `t` exists, holds finite values, strictly increasing, on one uniform
//     grid: the samples were taken at a nominal interval T and may have been stamped
//     unevenly (a host stamping a USB/serial sensor), t_k = t0 + k·T + e_k. Every
//     timestamp must lie within max_time_jitter · T of the grid predicted by the
//     frames before it (a running least-squares fit of t on k, io/trial_checks.h):
//     a repeat, a reversal, a gap (one lost sample is a full interval off) or a change
//     of rate is refused, naming the frame, its t and what was expected;
//   - at least 2 frames (the sample rate is derived from `t`);
//   - column names are unique and every required column is present;
//   - only marker coordinates (`<MARKER>_x|_y|_z`, ClassifyColumn in core/trial.h) may
//     hold gaps (NaN; in CSV also an empty field); every other kept column is finite.
// And what they warn about (not errors):
//   - acc_/gyro_ samples within rail_margin_v of an ADC rail (saturation), with the
//     frame ranges; frames are 0-based indices into Trial::columns;
//   - marker gaps longer than long_gap_s, with their frame ranges; a gap lasts from the
//     last frame the marker was seen to the next frame it is seen again;
//   - columns present in the file but not kept (only when wanted_columns is set);
//   - timestamps jittering by more than 1 % of an interval (host-stamped): the
//     intervals, the nominal interval and rate, the jitter rms and max.
// Trial::timing (core/trial.h) is the summary; Trial::sample_rate_hz = 1 / T of the
// fit of every frame (the nominal rate). `t` is kept as recorded.

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "core/progress.h"
#include "core/status.h"
#include "core/trial.h"

namespace shct {

struct TrialReadOptions {
  // Missing → error naming them. Required columns are always kept.
  std::vector<std::string> required_columns;
  // Columns to keep. Empty = keep all. Columns not kept are skipped (not stored, their
  // fields not parsed) and reported once as a Warning "file: ignoring unknown column(s)
  // a, b". `t` is always kept.
  std::vector<std::string> wanted_columns;
  // Whether skipped columns are reported. Off for readers that want a few columns of a
  // richer trial (dp-reference reads only t and the encoders of a dp_verify trial).
  bool warn_ignored_columns = true;
  // Columns skipped without a word even when warn_ignored_columns is on: channels the
  // user excluded (--exclude_channels), known and left out on purpose.
  std::vector<std::string> silent_columns;
  // The file's name of a column, by the project's name (SPEC §5.1 mapping from the
  // manifest or helmet file): {"acc_1", "Voltage.1"}, {"H1_x", "helmet:H1_x"}. A
  // source column so named is read under the key (classified, required, kept and
  // reported by that name); unmapped columns keep their own name. Every format.
  std::map<std::string, std::string> column_labels;
  // Columns that must be finite even though their names look like marker coordinates
  // (e.g. the kinematics columns `wdot_x`, `a_x`, ... of SPEC §5.5).
  std::vector<std::string> finite_columns;
  // Largest deviation of a timestamp from the uniform grid, as a fraction of the
  // sampling interval (default and its reasons: core/trial.h kDefaultMaxTimeJitter).
  // Up to 0.5 every sample's index stays unambiguous; infinity accepts any sampling
  // (`t` must still increase strictly).
  double max_time_jitter = kDefaultMaxTimeJitter;
  double rail_low_v = 0.0, rail_high_v = 5.0;  // ADC rails of acc_/gyro_ channels (V)
  double rail_margin_v = 1e-3;  // a sample within this of a rail counts as saturated
  double long_gap_s = 0.1;      // marker gaps longer than this (s) are warned about
  // Not owned; null = silent. ReadTrial/ReadTrialCsv report "reading <file>" in bytes
  // read / file size, ReadTrialMat in columns read; the phase is finished on return
  // (success or error). TrialCsvStream does not report: its callers count frames.
  ProgressMeter* progress = nullptr;
};

// "nominal 9.99900 ms (100.010 Hz), intervals 9.00–10.4 ms, jitter 0.260 ms rms,
// 0.536 ms max (5.4 % of an interval)": a trial's timing in one phrase (inspect).
std::string FormatTiming(const TrialTiming& timing);

// The options themselves, checked once (negative tolerance, rails the wrong way...).
Status ValidateTrialReadOptions(const TrialReadOptions& options);

// The reader chosen by the file's content where it has a signature (C3D, MAT v5/v7/
// v7.3), else by extension (`.csv`, `.mat`, `.c3d`, any case): ReadTrialCsv,
// ReadTrialMat, ReadTrialC3d (io/trial_source.h DetectTrialFormat). `warnings` may be
// null (warnings are then dropped).
StatusOr<Trial> ReadTrial(const std::string& path,
                          const TrialReadOptions& options,
                          Warnings* warnings);

// A trial from columns already in memory (the Python module's arrays), checked and
// warned about as a file's (the .mat reader's checks: io/trial_checks.h): `names[k]`
// names `columns[k]`, mapped, required and kept per `options` as a reader does; every
// column of the same length. `name` stands for the file in messages ("<name>: column
// 't' element 7 (frame 6): ..."). Errors as ReadTrial's.
StatusOr<Trial> TrialFromColumns(const std::string& name,
                                 const std::vector<std::string>& names,
                                 std::vector<std::vector<double>> columns,
                                 const TrialReadOptions& options,
                                 Warnings* warnings);

}  // namespace shct
