#pragma once
// `shct inspect`: validates a session manifest and every trial it names, without
// calibrating anything, and describes each trial (frames, rate, channels, marker gaps,
// saturation, encoder ranges, the timing of `t`, and what the trial can calibrate).

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/session.h"
#include "core/status.h"
#include "health/rest_check.h"
#include "io/trial_csv.h"

namespace shct {

struct TrialInspection {
  std::string file;   // path as resolved
  std::string kind;   // trial kind name, or "trial" for a lone --trial
  bool ok = false;    // read and validated
  std::string error;  // when !ok: the reader's one-line message
  size_t frames = 0;
  double rate_hz = 0.0;
  TrialTiming timing;  // of `t`: nominal interval, jitter (core/trial.h)
  double duration_s = 0.0;
  int accelerometers = 0, gyroscopes = 0, encoders = 0, markers = 0;
  double marker_gap_percent = 0.0;  // over every marker coordinate sample
  size_t saturated_samples = 0;     // acc_/gyro_ samples within the rail margin
  std::vector<std::pair<std::string, std::pair<double, double>>> encoder_ranges_deg;
  std::string can_calibrate;  // what this trial is used for
  // Format-specific lines (C3D: vendor, processor, storage, rates, frames, every point
  // with its gap fraction, every analog channel with its unit); empty for CSV/.mat.
  std::string details;
  Warnings warnings;
};

struct SessionInspection {
  // What the session's files leave to documented defaults (issue 18): the helmet's
  // element_location_tolerance_mm, so_wand entries without tip_std_mm. One line each,
  // printed before the trials; not problems.
  std::vector<std::string> defaults_used;
  std::vector<TrialInspection> trials;
  std::vector<std::string> problems;  // every error found, one line each
  bool ok() const { return problems.empty(); }
};

// Reads and validates every trial of the manifest (keeps going after a failure so that
// every problem is listed). `progress` (may be null) shows the reading of each trial.
// A rest trial that moves or is too short for the offsets (CheckRestTrial with
// `rest_check` on every channel of the helmet) is a problem too.
SessionInspection InspectSession(const SessionManifest& session,
                                 ProgressMeter* progress = nullptr,
                                 const RestCheckOptions& rest_check = RestCheckOptions());
// A lone trial file; `required` columns may be empty; `max_time_jitter` as in
// TrialReadOptions (a session's trials use SessionManifest::max_time_jitter);
// `column_labels`: the name mapping (e.g. ColumnLabels of a --helmet).
TrialInspection InspectTrial(
    const std::string& path,
    const std::vector<std::string>& required,
    ProgressMeter* progress = nullptr,
    double max_time_jitter = kDefaultMaxTimeJitter,
    const std::map<std::string, std::string>& column_labels = {});

// The human-readable table (one block per trial), for stdout.
std::string FormatInspection(const SessionInspection& inspection);

}  // namespace shct
