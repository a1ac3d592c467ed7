// ReadTrial: the trial reader chosen by content or extension (SPEC §5.1); see
// io/trial_reader.h.
#include "io/trial_reader.h"

#include <cmath>

#include "io/c3d_reader.h"
#include "io/trial_checks.h"
#include "io/trial_csv.h"
#include "io/trial_mat.h"
#include "io/trial_source.h"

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
  StatusOr<TrialFormat> format = DetectTrialFormat(path);
  if (!format.ok()) return format.status();
  switch (*format) {
    case TrialFormat::kCsv:
      return ReadTrialCsv(path, options, warnings);
    case TrialFormat::kMat:
      return ReadTrialMat(path, options, warnings);
    case TrialFormat::kC3d:
      return ReadTrialC3d(path, options, warnings);
  }
  return InputError(path, "unknown trial format");
}

}  // namespace shct
