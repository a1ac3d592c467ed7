// Trial .mat reader (SPEC §5.1); see io/trial_mat.h.
#include "io/trial_mat.h"

#include <matio.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <unordered_set>

#include "io/mat_check.h"
#include "io/trial_checks.h"

namespace shct {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

bool IsRealNumeric(const matvar_t& v) {
  if (v.isComplex || v.isLogical) return false;
  switch (v.class_type) {
    case MAT_C_DOUBLE:
    case MAT_C_SINGLE:
    case MAT_C_INT8:
    case MAT_C_UINT8:
    case MAT_C_INT16:
    case MAT_C_UINT16:
    case MAT_C_INT32:
    case MAT_C_UINT32:
    case MAT_C_INT64:
    case MAT_C_UINT64:
      return true;
    default:
      return false;
  }
}

size_t Elements(const matvar_t& v) {
  if (v.rank <= 0 || v.dims == nullptr) return 0;
  size_t n = 1;
  for (int i = 0; i < v.rank; ++i) n *= v.dims[i];
  return n;
}

// A row or column vector (every dimension but one is 1).
bool IsVector(const matvar_t& v) {
  if (v.rank <= 0 || v.dims == nullptr) return false;
  int long_dims = 0;
  for (int i = 0; i < v.rank; ++i) long_dims += v.dims[i] != 1 ? 1 : 0;
  return long_dims <= 1;
}

std::string Shape(const matvar_t& v) {
  std::string s;
  for (int i = 0; i < v.rank && v.dims != nullptr; ++i) {
    if (i > 0) s += "\u00d7";
    s += std::to_string(v.dims[i]);
  }
  return s.empty() ? "empty" : s;
}

template <typename T>
void Convert(const void* data, size_t n, std::vector<double>* out) {
  const T* p = static_cast<const T*>(data);
  out->resize(n);
  for (size_t i = 0; i < n; ++i) (*out)[i] = static_cast<double>(p[i]);
}

// The data of a real numeric variable as doubles; false if its storage is unexpected.
bool ToDoubles(const matvar_t& v, std::vector<double>* out) {
  const size_t n = Elements(v);
  if (v.data == nullptr) return n == 0;
  switch (v.data_type) {
    case MAT_T_DOUBLE:
      Convert<double>(v.data, n, out);
      return true;
    case MAT_T_SINGLE:
      Convert<float>(v.data, n, out);
      return true;
    case MAT_T_INT8:
      Convert<int8_t>(v.data, n, out);
      return true;
    case MAT_T_UINT8:
      Convert<uint8_t>(v.data, n, out);
      return true;
    case MAT_T_INT16:
      Convert<int16_t>(v.data, n, out);
      return true;
    case MAT_T_UINT16:
      Convert<uint16_t>(v.data, n, out);
      return true;
    case MAT_T_INT32:
      Convert<int32_t>(v.data, n, out);
      return true;
    case MAT_T_UINT32:
      Convert<uint32_t>(v.data, n, out);
      return true;
    case MAT_T_INT64:
      Convert<int64_t>(v.data, n, out);
      return true;
    case MAT_T_UINT64:
      Convert<uint64_t>(v.data, n, out);
      return true;
    default:
      return false;
  }
}

// "<path>: variable 'acc_1' element 5 (frame 4)" (kind "variable": a .mat file's;
// "column": a trial from arrays).
std::string At(const std::string& path,
               const char* kind,
               const std::string& name,
               size_t frame) {
  return path + ": " + kind + " '" + name + "' element " + std::to_string(frame + 1) +
         " (frame " + std::to_string(frame) + ")";
}

}  // namespace

namespace internal {

// The checks and warnings of a trial whose columns are all in memory, of equal length
// `frames` (ReadTrialMat, TrialFromColumns): values finite (NaN only in marker
// coordinates), the time axis, saturation and marker gaps, ignored columns, timing.
Status CheckColumnsInMemory(const std::string& path,
                            const char* kind,
                            const ColumnPlan& plan,
                            const TrialReadOptions& options,
                            size_t frames,
                            Trial* trial,
                            Warnings* warnings) {
  // Values: finite, or NaN in marker coordinates.
  for (size_t k = 0; k < plan.names.size(); ++k) {
    const std::vector<double>& c = trial->columns[k];
    for (size_t i = 0; i < c.size(); ++i) {
      if (std::isfinite(c[i]) || (plan.may_gap[k] && std::isnan(c[i]))) continue;
      return Status::Error(
          At(path, kind, plan.names[k], i) + ": expected a finite number" +
          (plan.may_gap[k] ? " or a gap (NaN)" : "") + ", found " +
          internal::FormatNumber(c[i]) +
          (plan.may_gap[k] ? "" : " (only marker coordinates may have gaps)"));
    }
  }
  // Time axis.
  const std::vector<double>& t = trial->columns[plan.time];
  internal::TimeChecker time(options.max_time_jitter);
  internal::TimeIssue issue;
  bool ok = true;
  for (size_t i = 0; i < t.size() && ok; ++i) ok = time.Add(t[i], &issue);
  if (ok) ok = time.Finish(&issue);
  if (!ok) return Status::Error(At(path, kind, "t", issue.frame) + ": " + issue.what);
  // Warnings: saturation, marker gaps.
  internal::Trackers trackers(plan, options);
  for (size_t k = 0; k < plan.names.size(); ++k) {
    if (plan.rail[k] < 0) continue;
    internal::SaturationTracker& s = trackers.saturation[plan.rail[k]];
    const std::vector<double>& c = trial->columns[k];
    for (size_t i = 0; i < c.size(); ++i) s.Add(i, c[i]);
  }
  if (!plan.marker_names.empty()) {
    std::vector<char> gap(plan.marker_names.size());
    for (size_t i = 0; i < frames; ++i) {
      std::fill(gap.begin(), gap.end(), 0);
      for (size_t k = 0; k < plan.names.size(); ++k)
        if (plan.marker[k] >= 0 && std::isnan(trial->columns[k][i]))
          gap[plan.marker[k]] = 1;
      for (size_t g = 0; g < gap.size(); ++g) trackers.gaps[g].Add(i, t[i], gap[g] != 0);
    }
  }
  trackers.Finish(frames, t.back());
  if (options.warn_ignored_columns) internal::AppendIgnoredWarning(path, plan, warnings);
  trackers.TakeWarnings(path, plan, options, warnings);
  trial->timing = time.Timing();
  trial->sample_rate_hz = trial->timing.nominal_rate_hz;
  internal::AppendTimingWarning(path, trial->timing, warnings);
  return Status::Ok();
}

}  // namespace internal

namespace {

// ReadTrialMat; `progress` (may be null) counts the kept columns read.
StatusOr<Trial> ReadMat(const std::string& path,
                        const TrialReadOptions& options,
                        Warnings* warnings,
                        ProgressMeter* progress) {
  SHCT_RETURN_IF_ERROR(ValidateTrialReadOptions(options));
  {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return SystemFileError(path, "cannot open");
    std::fclose(f);
  }
  // Before matio: it stops quietly at a cut element, and the trial would then look
  // like one whose columns are missing.
  SHCT_RETURN_IF_ERROR(CheckMatFileNotTruncated(path));
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (mat == nullptr)
    return InputError(path,
                      "expected a MATLAB .mat file (v5, v7 or v7.3), cannot read it");

  std::unordered_set<std::string> named(options.required_columns.begin(),
                                        options.required_columns.end());
  named.insert(options.wanted_columns.begin(), options.wanted_columns.end());
  named.insert("t");

  // Which variables are columns.
  std::vector<std::string> names, where, not_columns;
  for (;;) {
    VarPtr info(Mat_VarReadNextInfo(mat.get()));
    if (info == nullptr) break;
    const std::string name = internal::Printable(info->name != nullptr ? info->name : "");
    const size_t n = Elements(*info);
    const bool column = IsRealNumeric(*info) && IsVector(*info) && n > 1;
    if (!column) {
      if (named.count(name) != 0) {
        return InputError(
            path, "variable '" + name + "': expected a real numeric vector, found a " +
                      Shape(*info) + " " +
                      (IsRealNumeric(*info) ? "array" : "non-numeric value"));
      }
      not_columns.push_back(name);
      continue;
    }
    names.push_back(name);
    where.push_back(path + ": variable '" + name + "'");
  }
  if (!not_columns.empty() && warnings != nullptr) {
    std::string list;
    for (const std::string& n : not_columns) list += (list.empty() ? "" : ", ") + n;
    warnings->push_back(
        {path + ": ignoring variable(s) that are not numeric vectors: " + list});
  }

  internal::ColumnPlan plan;
  SHCT_RETURN_IF_ERROR(internal::PlanColumns(names, options, where, path, &plan));

  Trial trial;
  trial.path = path;
  trial.names = plan.names;
  trial.columns.resize(plan.names.size());
  size_t frames = 0;
  std::string first_name;
  if (progress != nullptr)
    progress->Start("reading " + ProgressFileLabel(path), plan.names.size(), "columns");
  size_t columns_read = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    const int k = plan.kept_of_source[i];
    if (k < 0) continue;
    if (progress != nullptr) progress->Update(columns_read++);
    // An uncompressed v5 column of doubles is read straight into the trial's column
    // (reserved in huge pages where the kernel gives them: io/trial_checks.h), not
    // through matio's own buffer and a copy (issue 19: twice the memory, and a page
    // fault per 4 KiB of each, most of the time of a long trial).
    VarPtr info(Mat_VarReadInfo(mat.get(), names[i].c_str()));
    if (info != nullptr && Mat_GetVersion(mat.get()) == MAT_FT_MAT5 &&
        info->class_type == MAT_C_DOUBLE && info->data_type == MAT_T_DOUBLE &&
        info->compression == MAT_COMPRESSION_NONE && info->isComplex == 0 &&
        Elements(*info) < static_cast<size_t>(std::numeric_limits<int>::max())) {
      std::vector<double>& c = trial.columns[k];
      const size_t n = Elements(*info);
      c.reserve(n);
      internal::AdviseHugePages(c);
      c.resize(n);
      if (Mat_VarReadDataLinear(mat.get(), info.get(), c.data(), 0, 1,
                                static_cast<int>(n)) != 0)
        return InputError(path, "variable '" + names[i] + "': cannot read its data");
    } else {
      VarPtr var(Mat_VarRead(mat.get(), names[i].c_str()));
      if (var == nullptr || !ToDoubles(*var, &trial.columns[k]))
        return InputError(path, "variable '" + names[i] + "': cannot read its data");
    }
    const size_t n = trial.columns[k].size();
    if (first_name.empty()) {
      frames = n;
      first_name = names[i];
    } else if (n != frames) {
      return InputError(path, "variable '" + names[i] + "' has " + std::to_string(n) +
                                  " elements, expected " + std::to_string(frames) +
                                  " as '" + first_name + "'");
    }
  }

  SHCT_RETURN_IF_ERROR(internal::CheckColumnsInMemory(path, "variable", plan, options,
                                                      frames, &trial, warnings));
  if (progress != nullptr) progress->Update(plan.names.size());
  return trial;
}

}  // namespace

StatusOr<Trial> ReadTrialMat(const std::string& path,
                             const TrialReadOptions& options,
                             Warnings* warnings) {
  StatusOr<Trial> trial = ReadMat(path, options, warnings, options.progress);
  if (options.progress != nullptr) {
    if (trial.ok()) {
      options.progress->Finish();
    } else {
      options.progress->Abandon();
    }
  }
  return trial;
}

}  // namespace shct
