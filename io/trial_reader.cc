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

StatusOr<Trial> TrialFromColumns(const std::string& name,
                                 const std::vector<std::string>& names,
                                 std::vector<std::vector<double>> columns,
                                 const TrialReadOptions& options,
                                 Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(ValidateTrialReadOptions(options));
  if (names.size() != columns.size())
    return InputError(name, std::to_string(names.size()) + " names for " +
                                std::to_string(columns.size()) + " columns");
  std::vector<std::string> where;
  for (const std::string& n : names) where.push_back(name + ": column '" + n + "'");
  internal::ColumnPlan plan;
  SHCT_RETURN_IF_ERROR(internal::PlanColumns(names, options, where, name, &plan));
  Trial trial;
  trial.path = name;
  trial.names = plan.names;
  trial.columns.resize(plan.names.size());
  size_t frames = 0;
  std::string first_name;
  for (size_t i = 0; i < names.size(); ++i) {
    const int k = plan.kept_of_source[i];
    if (k < 0) continue;
    const size_t n = columns[i].size();
    if (first_name.empty()) {
      frames = n;
      first_name = names[i];
    } else if (n != frames) {
      return InputError(name, "column '" + names[i] + "' has " + std::to_string(n) +
                                  " elements, expected " + std::to_string(frames) +
                                  " as '" + first_name + "'");
    }
    trial.columns[k] = std::move(columns[i]);
  }
  if (frames < 2)
    return InputError(
        name, "expected at least 2 frames to derive the sample rate from t, found " +
                  std::to_string(frames));
  SHCT_RETURN_IF_ERROR(internal::CheckColumnsInMemory(name, "column", plan, options,
                                                      frames, &trial, warnings));
  return trial;
}

}  // namespace shct
