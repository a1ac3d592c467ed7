// ReadTrial: the trial reader chosen by extension (SPEC §5.1); see io/trial_reader.h.
#include "io/trial_reader.h"

#include <cctype>
#include <cmath>

#include "io/trial_checks.h"
#include "io/trial_csv.h"
#include "io/trial_mat.h"

namespace shct {

Status ValidateTrialReadOptions(const TrialReadOptions& o) {
  using internal::FormatNumber;
  if (!(o.max_time_jitter >= 0.0))
    return Status::Error(
        "trial options: max_time_jitter (a fraction of the sampling interval) must be "
        ">= 0, got " +
        FormatNumber(o.max_time_jitter));
  if (!(o.rail_low_v < o.rail_high_v))
    return Status::Error("trial options: rail_low_v (" + FormatNumber(o.rail_low_v) +
                         ") must be below rail_high_v (" + FormatNumber(o.rail_high_v) +
                         ")");
  if (!(o.rail_margin_v >= 0.0) || !std::isfinite(o.rail_margin_v))
    return Status::Error("trial options: rail_margin_v must be finite and >= 0, got " +
                         FormatNumber(o.rail_margin_v));
  if (!(o.long_gap_s >= 0.0))
    return Status::Error("trial options: long_gap_s must be >= 0, got " +
                         FormatNumber(o.long_gap_s));
  return Status::Ok();
}

std::string FormatTiming(const TrialTiming& timing) {
  return internal::FormatTimingText(timing);
}

StatusOr<Trial> ReadTrial(const std::string& path,
                          const TrialReadOptions& options,
                          Warnings* warnings) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  std::string ext;
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    ext = path.substr(dot);
    for (char& c : ext)
      c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (ext == ".csv") return ReadTrialCsv(path, options, warnings);
  if (ext == ".mat") return ReadTrialMat(path, options, warnings);
  return InputError(path, "expected a trial file ending in .csv or .mat");
}

}  // namespace shct
