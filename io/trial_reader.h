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
//   - a column `t` exists, holds finite values, strictly increasing, uniformly sampled:
//     every interval t[k] − t[k−1] is within max_jitter_fraction of the nominal
//     interval (the median of the first 64 intervals);
//   - at least 2 frames (the sample rate is derived from `t`);
//   - column names are unique and every required column is present;
//   - only marker coordinates (`<MARKER>_x|_y|_z`, ClassifyColumn in core/trial.h) may
//     hold gaps (NaN; in CSV also an empty field); every other kept column is finite.
// And what they warn about (not errors):
//   - acc_/gyro_ samples within rail_margin_v of an ADC rail (saturation), with the
//     frame ranges; frames are 0-based indices into Trial::columns;
//   - marker gaps longer than long_gap_s, with their frame ranges; a gap lasts from the
//     last frame the marker was seen to the next frame it is seen again;
//   - columns present in the file but not kept (only when wanted_columns is set).
// Trial::sample_rate_hz = 1 / mean interval = (frames − 1) / (t_last − t_first).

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
  // The file's name of a column, by the project's name (SPEC §5.1 mapping from the
  // manifest or helmet file): {"acc_1", "Voltage.1"}, {"H1_x", "helmet:H1_x"}. A
  // source column so named is read under the key (classified, required, kept and
  // reported by that name); unmapped columns keep their own name. Every format.
  std::map<std::string, std::string> column_labels;
  // Columns that must be finite even though their names look like marker coordinates
  // (e.g. the kinematics columns `wdot_x`, `a_x`, ... of SPEC §5.5).
  std::vector<std::string> finite_columns;
  // |dt_k − dt_nominal| / dt_nominal allowed; infinity accepts any sampling (`t` must
  // still increase strictly).
  double max_jitter_fraction = 0.01;
  double rail_low_v = 0.0, rail_high_v = 5.0;  // ADC rails of acc_/gyro_ channels (V)
  double rail_margin_v = 1e-3;  // a sample within this of a rail counts as saturated
  double long_gap_s = 0.1;      // marker gaps longer than this (s) are warned about
  // Not owned; null = silent. ReadTrial/ReadTrialCsv report "reading <file>" in bytes
  // read / file size, ReadTrialMat in columns read; the phase is finished on return
  // (success or error). TrialCsvStream does not report: its callers count frames.
  ProgressMeter* progress = nullptr;
};

// The options themselves, checked once (negative tolerance, rails the wrong way...).
Status ValidateTrialReadOptions(const TrialReadOptions& options);

// The reader chosen by the file's content where it has a signature (C3D, MAT v5/v7/
// v7.3), else by extension (`.csv`, `.mat`, `.c3d`, any case): ReadTrialCsv,
// ReadTrialMat, ReadTrialC3d (io/trial_source.h DetectTrialFormat). `warnings` may be
// null (warnings are then dropped).
StatusOr<Trial> ReadTrial(const std::string& path,
                          const TrialReadOptions& options,
                          Warnings* warnings);

}  // namespace shct
