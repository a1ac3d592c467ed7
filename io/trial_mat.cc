// Trial .mat reader (SPEC §5.1); see io/trial_mat.h.
#include "io/trial_mat.h"

#include <glog/logging.h>
#include <matio.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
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

// The file opened and its variables listed: which are columns (their names and
// infos, in the file's order) and the plan of the kept ones; the "ignoring variable(s)"
// warning into `warnings` (may be null).
struct MatListing {
  MatPtr mat;
  std::vector<std::string> names;  // the columns, file order
  std::vector<VarPtr> infos;       // per column: its header (Mat_VarReadNextInfo)
  internal::ColumnPlan plan;
};

Status ListMat(const std::string& path,
               const TrialReadOptions& options,
               Warnings* warnings,
               MatListing* out) {
  SHCT_RETURN_IF_ERROR(ValidateTrialReadOptions(options));
  {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) return SystemFileError(path, "cannot open");
    std::fclose(f);
  }
  // Before matio: it stops quietly at a cut element, and the trial would then look
  // like one whose columns are missing.
  SHCT_RETURN_IF_ERROR(CheckMatFileNotTruncated(path));
  out->mat.reset(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (out->mat == nullptr)
    return InputError(path,
                      "expected a MATLAB .mat file (v5, v7 or v7.3), cannot read it");

  std::unordered_set<std::string> named(options.required_columns.begin(),
                                        options.required_columns.end());
  named.insert(options.wanted_columns.begin(), options.wanted_columns.end());
  named.insert("t");

  // Which variables are columns.
  std::vector<std::string> where, not_columns;
  for (;;) {
    VarPtr info(Mat_VarReadNextInfo(out->mat.get()));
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
    out->names.push_back(name);
    out->infos.push_back(std::move(info));
    where.push_back(path + ": variable '" + name + "'");
  }
  if (!not_columns.empty() && warnings != nullptr) {
    std::string list;
    for (const std::string& n : not_columns) list += (list.empty() ? "" : ", ") + n;
    warnings->push_back(
        {path + ": ignoring variable(s) that are not numeric vectors: " + list});
  }
  return internal::PlanColumns(out->names, options, where, path, &out->plan);
}

// "variable 'b' has 9 elements, expected 10 as 'a'": a kept column's length differs
// from the first kept column's.
std::string LengthMismatch(const std::string& name,
                           size_t n,
                           const std::string& first_name,
                           size_t frames) {
  return "variable '" + name + "' has " + std::to_string(n) + " elements, expected " +
         std::to_string(frames) + " as '" + first_name + "'";
}

// ReadTrialMat; `progress` (may be null) counts the kept columns read.
StatusOr<Trial> ReadMat(const std::string& path,
                        const TrialReadOptions& options,
                        Warnings* warnings,
                        ProgressMeter* progress) {
  MatListing listing;
  SHCT_RETURN_IF_ERROR(ListMat(path, options, warnings, &listing));
  mat_t* const mat_file = listing.mat.get();
  const std::vector<std::string>& names = listing.names;
  const internal::ColumnPlan& plan = listing.plan;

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
    // An uncompressed v5 column of class double is read straight into the trial's
    // column (reserved in huge pages where the kernel gives them: io/trial_checks.h),
    // not through matio's own buffer and a copy (issue 19: twice the memory, and a page
    // fault per 4 KiB of each, most of the time of a long trial). Its stored type is
    // known only once its data is read (a variable's header leaves data_type unknown;
    // matio converts whatever it stores, e.g. a compacted miUINT8, to doubles).
    // The listing's header (not Mat_VarReadInfo by name: a scan of the file from its
    // start for each column).
    matvar_t* const info = listing.infos[i].get();
    if (info != nullptr && Mat_GetVersion(mat_file) == MAT_FT_MAT5 &&
        info->class_type == MAT_C_DOUBLE && info->compression == MAT_COMPRESSION_NONE &&
        info->isComplex == 0 &&
        Elements(*info) < static_cast<size_t>(std::numeric_limits<int>::max())) {
      std::vector<double>& c = trial.columns[k];
      const size_t n = Elements(*info);
      c.reserve(n);
      internal::AdviseHugePages(c);
      c.resize(n);
      if (Mat_VarReadDataLinear(mat_file, info, c.data(), 0, 1, static_cast<int>(n)) != 0)
        return InputError(path, "variable '" + names[i] + "': cannot read its data");
    } else {
      VarPtr var(Mat_VarRead(mat_file, names[i].c_str()));
      if (var == nullptr || !ToDoubles(*var, &trial.columns[k]))
        return InputError(path, "variable '" + names[i] + "': cannot read its data");
    }
    const size_t n = trial.columns[k].size();
    if (first_name.empty()) {
      frames = n;
      first_name = names[i];
    } else if (n != frames) {
      return InputError(path, LengthMismatch(names[i], n, first_name, frames));
    }
  }

  SHCT_RETURN_IF_ERROR(internal::CheckColumnsInMemory(path, "variable", plan, options,
                                                      frames, &trial, warnings));
  if (progress != nullptr) progress->Update(plan.names.size());
  return trial;
}

}  // namespace

// ---- MatTrialStream ----

// The first of c[0 .. n) that is not finite (NaN allowed when may_gap), or n. Looked at
// 16 together without a branch (an exponent of all ones: an infinity or a NaN) where
// none is (most samples of most trials), then one by one.
size_t FirstRefused(const double* c, size_t n, bool may_gap) {
  constexpr size_t kGroup = 16;
  constexpr uint64_t kExponent = uint64_t{0x7ff} << 52;
  const auto refused = [may_gap](double v) {
    return !(std::isfinite(v) || (may_gap && std::isnan(v)));
  };
  size_t i = 0;
  for (; i + kGroup <= n; i += kGroup) {
    uint64_t any = 0;
    for (size_t j = 0; j < kGroup; ++j) {
      uint64_t bits;
      std::memcpy(&bits, &c[i + j], sizeof bits);
      any |= static_cast<uint64_t>((bits & kExponent) == kExponent);
    }
    if (any == 0) continue;
    for (size_t j = 0; j < kGroup; ++j)
      if (refused(c[i + j])) return i + j;
  }
  for (; i < n; ++i)
    if (refused(c[i])) return i;
  return n;
}

struct MatTrialStream::State {
  State(const std::string& p, const TrialReadOptions& o)
      : path(p), options(o), time(o.max_time_jitter) {}
  std::string path;
  TrialReadOptions options;
  MatListing listing;
  std::vector<matvar_t*> info;  // per kept column: its header in `listing`
  size_t frames = 0;            // of the trial
  size_t read = 0;              // frames read from the file (the head's included)
  internal::TimeChecker time;
  std::optional<internal::Trackers> trackers;
  std::vector<char> gap;  // per marker: a gap in the frame
  double t_last = 0.0;
  Warnings warnings;
  Status error;
  bool finished = false;  // the end-of-trial checks and warnings done
  Trial pending;          // the head read by Open and not yet handed out
  size_t pending_pos = 0;

  // Reads frames [read, read + n) of every kept column into out[k][0 .. n).
  Status ReadSlab(size_t n, const std::vector<double*>& out) {
    const internal::ColumnPlan& plan = listing.plan;
    for (size_t k = 0; k < plan.names.size(); ++k) {
      if (Mat_VarReadDataLinear(listing.mat.get(), info[k], out[k],
                                static_cast<int>(read), 1, static_cast<int>(n)) != 0)
        return InputError(path, "variable '" + plan.names[k] + "': cannot read its data");
    }
    return Status::Ok();
  }

  // The checks of CheckColumnsInMemory over frames [first, first + n), columns
  // col[k][0 .. n), in frame order: the first frame with a value not finite (NaN allowed
  // in marker coordinates; the first such column of the frame) or a `t` off its grid.
  Status Check(const std::vector<const double*>& col, size_t first, size_t n) {
    const internal::ColumnPlan& plan = listing.plan;
    size_t bad = n;
    size_t bad_k = 0;
    for (size_t k = 0; k < plan.names.size(); ++k) {
      const size_t i = FirstRefused(col[k], bad, plan.may_gap[k] != 0);
      if (i < bad) {
        bad = i;
        bad_k = k;
      }
    }
    const double* t = col[plan.time];
    internal::TimeIssue issue;
    for (size_t i = 0; i < bad; ++i) {
      if (!time.Add(t[i], &issue))
        return Status::Error(At(path, "variable", "t", issue.frame) + ": " + issue.what);
    }
    if (bad < n) {
      const bool may_gap = plan.may_gap[bad_k] != 0;
      return Status::Error(At(path, "variable", plan.names[bad_k], first + bad) +
                           ": expected a finite number" +
                           (may_gap ? " or a gap (NaN)" : "") + ", found " +
                           internal::FormatNumber(col[bad_k][bad]) +
                           (may_gap ? "" : " (only marker coordinates may have gaps)"));
    }
    for (size_t k = 0; k < plan.names.size(); ++k)
      if (plan.rail[k] >= 0)
        trackers->saturation[plan.rail[k]].AddColumn(first, col[k], n);
    if (!gap.empty()) {
      for (size_t i = 0; i < n; ++i) {
        std::fill(gap.begin(), gap.end(), 0);
        for (size_t k = 0; k < plan.names.size(); ++k)
          if (plan.marker[k] >= 0 && std::isnan(col[k][i])) gap[plan.marker[k]] = 1;
        for (size_t g = 0; g < gap.size(); ++g)
          trackers->gaps[g].Add(first + i, t[i], gap[g] != 0);
      }
    }
    if (n > 0) t_last = t[n - 1];
    return Status::Ok();
  }

  // After the last frame: the runs still open, then the warnings in ReadTrialMat's order.
  Status Finish() {
    finished = true;
    internal::TimeIssue issue;
    if (!time.Finish(&issue))
      return Status::Error(At(path, "variable", "t", issue.frame) + ": " + issue.what);
    trackers->Finish(frames, t_last);
    if (options.warn_ignored_columns)
      internal::AppendIgnoredWarning(path, listing.plan, &warnings);
    trackers->TakeWarnings(path, listing.plan, options, &warnings);
    internal::AppendTimingWarning(path, time.Timing(), &warnings);
    return Status::Ok();
  }
};

MatTrialStream::MatTrialStream(std::unique_ptr<State> state) : s_(std::move(state)) {}
MatTrialStream::~MatTrialStream() = default;

StatusOr<std::unique_ptr<MatTrialStream>> MatTrialStream::Open(
    const std::string& path, const TrialReadOptions& options) {
  auto s = std::make_unique<State>(path, options);
  SHCT_RETURN_IF_ERROR(ListMat(path, options, &s->warnings, &s->listing));
  const internal::ColumnPlan& plan = s->listing.plan;
  // Streamed only when every kept column is an uncompressed v5 vector of doubles (the
  // slabs read in place; ReadTrialMat's own fast case).
  if (Mat_GetVersion(s->listing.mat.get()) != MAT_FT_MAT5)
    return std::unique_ptr<MatTrialStream>();
  s->info.assign(plan.names.size(), nullptr);
  std::string first_name;
  for (size_t i = 0; i < s->listing.names.size(); ++i) {
    const int k = plan.kept_of_source[i];
    if (k < 0) continue;
    matvar_t* info = s->listing.infos[i].get();
    const size_t n = Elements(*info);
    if (info->class_type != MAT_C_DOUBLE || info->compression != MAT_COMPRESSION_NONE ||
        info->isComplex != 0 || n >= static_cast<size_t>(std::numeric_limits<int>::max()))
      return std::unique_ptr<MatTrialStream>();
    s->info[k] = info;
    if (first_name.empty()) {
      s->frames = n;
      first_name = s->listing.names[i];
    } else if (n != s->frames) {
      return InputError(path,
                        LengthMismatch(s->listing.names[i], n, first_name, s->frames));
    }
  }
  s->trackers.emplace(plan, options);
  s->gap.assign(plan.marker_names.size(), 0);
  // The head: enough frames to fix the nominal interval (or the whole of a short trial).
  Trial& head = s->pending;
  head.path = path;
  head.names = plan.names;
  head.columns.resize(plan.names.size());
  const size_t n = std::min(s->frames, internal::TimeChecker::kHeadIntervals + size_t{1});
  std::vector<double*> out(plan.names.size());
  std::vector<const double*> in(plan.names.size());
  for (size_t k = 0; k < plan.names.size(); ++k) {
    head.columns[k].resize(n);
    in[k] = out[k] = head.columns[k].data();
  }
  SHCT_RETURN_IF_ERROR(s->ReadSlab(n, out));
  SHCT_RETURN_IF_ERROR(s->Check(in, 0, n));
  s->read = n;
  if (n == s->frames) {
    internal::TimeIssue issue;
    if (!s->time.Finish(&issue))
      return Status::Error(At(path, "variable", "t", issue.frame) + ": " + issue.what);
  }
  return std::unique_ptr<MatTrialStream>(new MatTrialStream(std::move(s)));
}

const std::vector<std::string>& MatTrialStream::names() const {
  return s_->listing.plan.names;
}

double MatTrialStream::sample_rate_hz() const { return 1.0 / s_->time.nominal_dt(); }

TrialTiming MatTrialStream::timing() const { return s_->time.Timing(); }

StatusOr<size_t> MatTrialStream::Next(size_t max_frames, Trial* chunk) {
  CHECK_GT(max_frames, 0u);
  if (!s_->error.ok()) return s_->error;
  State& s = *s_;
  const size_t columns = s.listing.plan.names.size();
  chunk->path = s.path;
  chunk->names = names();
  chunk->sample_rate_hz = sample_rate_hz();
  chunk->timing = timing();
  chunk->columns.resize(columns);
  const size_t held = s.pending.frames() - s.pending_pos;
  const size_t from_head = std::min(held, max_frames);
  const size_t from_file = std::min(max_frames - from_head, s.frames - s.read);
  std::vector<double*> out(columns);
  std::vector<const double*> in(columns);
  for (size_t k = 0; k < columns; ++k) {
    std::vector<double>& c = chunk->columns[k];
    c.resize(from_head + from_file);
    if (from_head > 0)
      std::memcpy(c.data(), s.pending.columns[k].data() + s.pending_pos,
                  from_head * sizeof(double));
    in[k] = out[k] = c.data() + from_head;
  }
  s.pending_pos += from_head;
  if (from_head > 0 && s.pending_pos == s.pending.frames()) {
    s.pending.columns.clear();
    s.pending.columns.shrink_to_fit();
    s.pending_pos = 0;
  }
  Status st;
  if (from_file > 0) {
    st = s.ReadSlab(from_file, out);
    if (st.ok()) st = s.Check(in, s.read, from_file);
    s.read += from_file;
  }
  if (st.ok() && !s.finished && s.read == s.frames && s.pending.frames() == 0)
    st = s.Finish();
  if (!st.ok()) {
    s.error = st;
    return st;
  }
  return from_head + from_file;
}

Warnings MatTrialStream::TakeWarnings() {
  Warnings w = std::move(s_->warnings);
  s_->warnings.clear();
  return w;
}

size_t MatTrialStream::EstimatedFrames() const { return s_->frames; }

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
