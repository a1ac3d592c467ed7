// Trial CSV reader and stream (SPEC §5.1); see io/trial_csv.h. The writer is
// io/trial_csv_writer.cc.
//
// The parser works on lines handed out by a LineSource, which is either text in memory
// (no copy) or a file read in 1 MiB blocks (a line longer than the block grows the
// buffer). A row is parsed in a single pass: each kept field is read straight from the
// line up to the ',' that ends it — a plain decimal by ParsePlainDecimal (the same
// double, issue 19), anything else by std::from_chars; skipped fields are jumped over
// with memchr. No std::string is made per field; the slow paths (errors, gaps)
// are out of line.
//
// The stream's blocks (io/trial_block.h, issue 19): after the head, the line source
// hands over its bytes and the file (LineSource::Detach); ReadBlock cuts reads of
// block_bytes after their last line end; DecodeBlock runs the same field parser
// (ParseFields<false>: the row's own checks, none of the running state) on a block's
// lines; CheckBlock feeds the running checks (TimeChecker, the saturation and gap
// trackers) column by column in file order, and names a refused timestamp's line and
// column by walking its block's lines again (the slow path).

#include "io/trial_csv.h"

#include <glog/logging.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>

#include "io/line_source.h"
#include "io/trial_block.h"
#include "io/trial_checks.h"

namespace shct {
namespace internal {
namespace {

bool IsBlank(std::string_view line) {
  for (char c : line)
    if (c != ' ' && c != '\t') return false;
  return true;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The text of a field for a message: up to the next ',' and at most 32 characters.
std::string Quote(const char* field, const char* end) {
  const char* stop = static_cast<const char*>(std::memchr(field, ',', end - field));
  if (stop == nullptr) stop = end;
  std::string s = Printable(std::string_view(field, std::min<size_t>(stop - field, 32)));
  if (static_cast<size_t>(stop - field) > 32) s += "...";
  return s;
}

constexpr double kExactPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                    1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                    1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// A plain decimal — an optional '-', digits, optionally '.' and digits, 19 digits at
// most, no exponent: the form trial files hold ("2.512345") — read without
// std::from_chars, to the same double: its digits as an integer m with k fraction
// digits; m ≤ 2⁵³ and 10^k (k ≤ 22) are exact doubles, so m / 10^k is one correctly
// rounded division of exact operands, the correctly rounded value from_chars returns
// (Clinger's fast path). Anything else (an exponent, more digits, ".5", "5.", nan, inf,
// no digit) returns false and is left to std::from_chars, errors included. *stop: the
// first character after the number, where from_chars would stop.
inline bool ParsePlainDecimal(const char* p,
                              const char* end,
                              double* v,
                              const char** stop) {
  const bool negative = p != end && *p == '-';
  if (negative) ++p;
  uint64_t m = 0;
  const char* const first = p;
  while (p != end && static_cast<unsigned>(*p - '0') < 10) m = 10 * m + (*p++ - '0');
  const long whole = p - first;
  if (whole == 0) return false;
  long fraction = 0;
  if (p != end && *p == '.') {
    const char* const f = ++p;
    while (p != end && static_cast<unsigned>(*p - '0') < 10) m = 10 * m + (*p++ - '0');
    fraction = p - f;
    if (fraction == 0) return false;
  }
  // 19 digits cannot overflow m (< 10¹⁹ < 2⁶⁴); more may have: from_chars decides.
  if (whole + fraction > 19 || m > (uint64_t{1} << 53) || fraction > 22) return false;
  if (p != end && (*p == 'e' || *p == 'E')) return false;
  const double x = static_cast<double>(m) / kExactPow10[fraction];
  *v = negative ? -x : x;
  *stop = p;
  return true;
}

}  // namespace

class TrialCsvParser {
 public:
  TrialCsvParser(std::string name,
                 const TrialReadOptions& options,
                 std::unique_ptr<LineSource> source)
      : name_(std::move(name)),
        options_(options),
        source_(std::move(source)),
        time_(options.max_time_jitter) {}

  Status ReadHeader();
  // Appends up to max_frames rows to `columns` (one vector per kept column); returns
  // the number appended, 0 once the end is reached (the final checks then run).
  StatusOr<size_t> ParseRows(size_t max_frames,
                             std::vector<std::vector<double>>* columns);
  // Everything: header, rows, final checks. size_hint (bytes) sizes the columns.
  StatusOr<Trial> ReadAll(size_t size_hint, Warnings* warnings);

  ~TrialCsvParser() {
    if (block_file_ != nullptr) std::fclose(block_file_);
  }
  TrialCsvParser(const TrialCsvParser&) = delete;
  TrialCsvParser& operator=(const TrialCsvParser&) = delete;

  // The rest of the file in blocks (io/trial_block.h), after ReadHeader and some rows:
  // the line source hands over what it holds and the file.
  // header_bytes: the bytes before the first row (for the bytes per row).
  void StartBlocks(size_t block_bytes, size_t header_bytes);
  // TrialBlockReader's calls (the head block is the stream's): Read (the reader's
  // state only), Decode (const), Check and FinishBlocks (the checks' state).
  StatusOr<bool> ReadBlock(TrialBlock* block);
  size_t DecodeBlock(TrialBlock* block, std::vector<std::vector<double>>* columns) const;
  Status CheckBlock(const TrialBlock& block, const Trial& chunk);
  Status FinishBlocks();

  const ColumnPlan& plan() const { return plan_; }
  // Bytes of the file read and parsed or checked so far.
  size_t consumed() const { return source_->consumed() + checked_bytes_; }
  const std::string& name() const { return name_; }
  const TimeChecker& time() const { return time_; }
  bool finished() const { return finished_; }
  void TakeWarnings(Warnings* warnings) {
    if (!ignored_reported_) {
      if (options_.warn_ignored_columns) AppendIgnoredWarning(name_, plan_, warnings);
      ignored_reported_ = true;
    }
    trackers_->TakeWarnings(name_, plan_, options_, warnings);
    if (finished_ && status_.ok() && !timing_reported_) {
      AppendTimingWarning(name_, time_.Timing(), warnings);
      timing_reported_ = true;
    }
  }

 private:
  struct Field {
    int kept = -1;    // index among kept columns, -1 = skipped
    int rail = -1;    // saturation tracker
    int marker = -1;  // gap tracker
    bool may_gap = false;
    bool is_time = false;
  };

  // A bad row's finding: where in the line (1-based column) and what was expected.
  struct RowError {
    int col = 0;
    std::string what;
  };
  bool ParseRow(std::string_view line, std::vector<std::vector<double>>* columns);
  // The fields of one row appended to `columns`, with the checks of a single row (a
  // number, the field count, finite values). kTrack: also the running checks of the
  // row-by-row reader (the rails at frame `frame`, the row's marker gaps in row_gap,
  // `t` and where its field starts); without, const (Decode, on any thread): only
  // row_gap[r] set where rail tracker r would see a sample at a rail (saturation's
  // thresholds, not its state). False and *error on a bad row (the columns may then
  // hold part of it).
  template <bool kTrack>
  bool ParseFields(std::string_view line,
                   std::vector<std::vector<double>>* columns,
                   SaturationTracker* saturation,
                   char* row_gap,
                   size_t frame,
                   double* t,
                   const char** t_at,
                   RowError* error) const;
  Status Finish();
  std::string Where(int line, int col) const { return FormatLocation(name_, line, col); }
  bool Fail(int line, int col, const std::string& what) {
    status_ = InputError(name_, line, col, what);
    return false;
  }
  // Slow paths of ParseFields.
  __attribute__((noinline)) bool BadField(std::string_view line,
                                          const char* field,
                                          size_t f,
                                          const char* why,
                                          RowError* error) const;
  __attribute__((noinline)) bool TooFew(std::string_view line,
                                        size_t found,
                                        RowError* error) const;
  __attribute__((noinline)) bool TooMany(std::string_view line,
                                         const char* comma,
                                         RowError* error) const;
  __attribute__((noinline)) bool NotFinite(std::string_view line,
                                           const char* field,
                                           size_t f,
                                           bool empty,
                                           RowError* error) const;
  __attribute__((noinline)) bool TimeFailed(const TimeIssue& issue, int line, int col);

  std::string name_;
  TrialReadOptions options_;
  std::unique_ptr<LineSource> source_;
  ColumnPlan plan_;
  std::vector<Field> fields_;
  std::unique_ptr<Trackers> trackers_;
  std::vector<char> row_gap_;  // per marker: a coordinate is missing in this row
  TimeChecker time_;
  std::vector<std::pair<int, int>> head_where_;  // line, col of `t` until nominal known
  int line_ = 0;  // lines handed out so far = number of the current line
  double last_t_ = 0.0;
  bool finished_ = false;
  bool ignored_reported_ = false;
  bool timing_reported_ = false;  // the jitter warning, once at the end
  Status status_;
  // The blocks (StartBlocks): the reader's file, its line cut off at the end of the
  // last read, the checks' marker columns (per marker, its kept coordinates).
  size_t time_field_ = 0;  // source field of `t`
  FILE* block_file_ = nullptr;
  bool block_eof_ = false, blocks_done_ = false;
  size_t block_bytes_ = kTrialBlockBytes;
  double block_row_bytes_ = 1.0;  // the head's bytes per row
  std::vector<char> carry_;       // bytes known, not handed out: [carry_pos_, size)
  size_t carry_pos_ = 0;
  std::vector<std::vector<int>> marker_columns_;
  size_t checked_bytes_ = 0;
};

Status TrialCsvParser::ReadHeader() {
  SHCT_RETURN_IF_ERROR(ValidateTrialReadOptions(options_));
  std::string_view line;
  for (;;) {
    if (!source_->Next(&line)) {
      if (!source_->error().empty()) return InputError(name_, source_->error());
      return InputError(name_, line_ + 1, 1,
                        "expected a header row of column names, found the end of the "
                        "file");
    }
    ++line_;
    if (line_ == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    const std::string_view trimmed = Trim(line);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    break;
  }
  std::vector<std::string> names, where;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    const size_t stop = comma == std::string_view::npos ? line.size() : comma;
    std::string_view name = Trim(line.substr(start, stop - start));
    if (name.size() >= 2 && name.front() == '"' && name.back() == '"')
      name = name.substr(1, name.size() - 2);
    names.emplace_back(name);
    where.push_back(Where(line_, static_cast<int>(start) + 1));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  SHCT_RETURN_IF_ERROR(PlanColumns(names, options_, where, Where(line_, 1), &plan_));
  fields_.resize(names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    Field& f = fields_[i];
    f.kept = plan_.kept_of_source[i];
    if (f.kept < 0) continue;
    f.rail = plan_.rail[f.kept];
    f.marker = plan_.marker[f.kept];
    f.may_gap = plan_.may_gap[f.kept] != 0;
    f.is_time = f.kept == plan_.time;
    if (f.is_time) time_field_ = i;
  }
  trackers_ = std::make_unique<Trackers>(plan_, options_);
  row_gap_.assign(plan_.marker_names.size(), 0);
  return Status::Ok();
}

bool TrialCsvParser::BadField(std::string_view line,
                              const char* field,
                              size_t f,
                              const char* why,
                              RowError* error) const {
  const int kept = fields_[f].kept;
  error->col = static_cast<int>(field - line.data()) + 1;
  error->what = std::string(why) + " in column '" + Printable(plan_.names[kept]) +
                "' (field " + std::to_string(f + 1) + "), found '" +
                Quote(field, line.data() + line.size()) + "'";
  return false;
}

bool TrialCsvParser::TooFew(std::string_view line, size_t found, RowError* error) const {
  error->col = static_cast<int>(line.size()) + 1;
  error->what = "expected " + std::to_string(fields_.size()) +
                " fields as in the header, found " + std::to_string(found);
  return false;
}

bool TrialCsvParser::TooMany(std::string_view line,
                             const char* comma,
                             RowError* error) const {
  const size_t found = 1 + std::count(line.begin(), line.end(), ',');
  error->col = static_cast<int>(comma - line.data()) + 1;
  error->what = "expected " + std::to_string(fields_.size()) +
                " fields as in the header, found " + std::to_string(found);
  return false;
}

bool TrialCsvParser::NotFinite(std::string_view line,
                               const char* field,
                               size_t f,
                               bool empty,
                               RowError* error) const {
  const Field& spec = fields_[f];
  const std::string col = Printable(plan_.names[spec.kept]);
  error->col = static_cast<int>(field - line.data()) + 1;
  const std::string where_from =
      " in column '" + col + "' (field " + std::to_string(f + 1) + ")";
  if (spec.may_gap) {  // a marker coordinate: only ±inf gets here
    error->what = "expected a finite number or a gap (empty or NaN)" + where_from +
                  ", found '" + Quote(field, line.data() + line.size()) + "'";
    return false;
  }
  error->what = "expected a finite number" + where_from + ", found " +
                (empty ? std::string("an empty field")
                       : "'" + Quote(field, line.data() + line.size()) + "'") +
                " (only marker coordinates may have gaps)";
  return false;
}

bool TrialCsvParser::TimeFailed(const TimeIssue& issue, int line, int col) {
  if (issue.frame < head_where_.size()) {  // a head frame (possibly checked late)
    line = head_where_[issue.frame].first;
    col = head_where_[issue.frame].second;
  }
  return Fail(line, col, issue.what);
}

template <bool kTrack>
bool TrialCsvParser::ParseFields(std::string_view line,
                                 std::vector<std::vector<double>>* columns,
                                 SaturationTracker* saturation,
                                 char* row_gap,
                                 size_t frame,
                                 double* t,
                                 const char** t_at,
                                 RowError* error) const {
  const char* p = line.data();
  const char* const end = p + line.size();
  const size_t nf = fields_.size();
  for (size_t f = 0; f < nf; ++f) {
    const Field& spec = fields_[f];
    const char* const field = p;
    if (spec.kept < 0) {
      const void* comma = std::memchr(p, ',', end - p);
      p = comma != nullptr ? static_cast<const char*>(comma) : end;
    } else {
      while (p != end && (*p == ' ' || *p == '\t')) ++p;
      const char* num = p;
      if (num != end && *num == '+' && num + 1 != end && num[1] != '-') ++num;
      double v;
      const char* stop;
      if (__builtin_expect(ParsePlainDecimal(num, end, &v, &stop), 1)) {
        p = stop;
        while (p != end && (*p == ' ' || *p == '\t')) ++p;
      } else {
        const std::from_chars_result r = std::from_chars(num, end, v);
        if (__builtin_expect(r.ec != std::errc(), 0)) {
          if (r.ec == std::errc::result_out_of_range)
            return BadField(line, field, f,
                            "expected a number within the range of double", error);
          if (p != end && *p != ',')
            return BadField(line, field, f, "expected a number", error);
          if (!spec.may_gap) return NotFinite(line, field, f, /*empty=*/true, error);
          v = std::numeric_limits<double>::quiet_NaN();
        } else {
          p = r.ptr;
          while (p != end && (*p == ' ' || *p == '\t')) ++p;
        }
      }
      if (__builtin_expect(!std::isfinite(v), 0)) {
        if (!spec.may_gap || !std::isnan(v))
          return NotFinite(line, field, f, false, error);
        if constexpr (kTrack) row_gap[spec.marker] = 1;
      }
      if constexpr (kTrack) {
        if (spec.rail >= 0) saturation[spec.rail].Add(frame, v);
        if (spec.is_time) {
          *t = v;
          *t_at = field;
        }
      } else {
        // Decode: only whether the block has a sample at a rail (row_gap: the flags).
        if (spec.rail >= 0) row_gap[spec.rail] |= saturation[spec.rail].AtRail(v);
      }
      (*columns)[spec.kept].push_back(v);
    }
    if (f + 1 < nf) {
      if (__builtin_expect(p == end, 0)) return TooFew(line, f + 1, error);
      if (__builtin_expect(*p != ',', 0)) {
        return spec.kept < 0 ? TooFew(line, f + 1, error)  // unreachable: memchr stops
                             : BadField(line, field, f, "expected a number", error);
      }
      ++p;
    } else if (__builtin_expect(p != end, 0)) {
      if (*p == ',') return TooMany(line, p, error);
      return BadField(line, field, f, "expected a number", error);
    }
  }
  return true;
}

bool TrialCsvParser::ParseRow(std::string_view line,
                              std::vector<std::vector<double>>* columns) {
  const size_t frame = time_.frames();
  double t = 0.0;
  const char* t_at = line.data();
  RowError error;
  if (__builtin_expect(!ParseFields<true>(line, columns, trackers_->saturation.data(),
                                          row_gap_.data(), frame, &t, &t_at, &error),
                       0))
    return Fail(line_, error.col, error.what);
  const int t_col = static_cast<int>(t_at - line.data()) + 1;
  if (!time_.has_nominal()) head_where_.emplace_back(line_, t_col);
  TimeIssue issue;
  if (__builtin_expect(!time_.Add(t, &issue), 0)) return TimeFailed(issue, line_, t_col);
  if (time_.has_nominal() && !head_where_.empty()) {
    head_where_.clear();
    head_where_.shrink_to_fit();
  }
  last_t_ = t;
  if (!row_gap_.empty()) {
    std::vector<GapTracker>& gaps = trackers_->gaps;
    for (size_t g = 0; g < row_gap_.size(); ++g) {
      gaps[g].Add(frame, t, row_gap_[g] != 0);
      row_gap_[g] = 0;
    }
  }
  return true;
}

Status TrialCsvParser::Finish() {
  finished_ = true;
  if (!source_->error().empty()) return status_ = InputError(name_, source_->error());
  if (time_.frames() < 2) {
    return status_ = InputError(
               name_, line_ + 1, 1,
               "expected at least 2 frames (rows after the header) to derive the "
               "sample rate from t, found " +
                   std::to_string(time_.frames()));
  }
  TimeIssue issue;
  if (!time_.Finish(&issue)) {
    TimeFailed(issue, 0, 0);
    return status_;
  }
  trackers_->Finish(time_.frames(), last_t_);
  return Status::Ok();
}

StatusOr<size_t> TrialCsvParser::ParseRows(size_t max_frames,
                                           std::vector<std::vector<double>>* columns) {
  if (!status_.ok()) return status_;
  if (finished_) return size_t{0};
  size_t n = 0;
  std::string_view line;
  while (n < max_frames) {
    if (!source_->Next(&line)) {
      SHCT_RETURN_IF_ERROR(Finish());
      break;
    }
    ++line_;
    if (line.empty() || ((line.front() == ' ' || line.front() == '\t') && IsBlank(line)))
      continue;
    if (!ParseRow(line, columns)) {
      finished_ = true;
      return status_;
    }
    ++n;
  }
  return n;
}

StatusOr<Trial> TrialCsvParser::ReadAll(size_t size_hint, Warnings* warnings) {
  SHCT_RETURN_IF_ERROR(ReadHeader());
  const size_t header_bytes = source_->consumed();
  Trial trial;
  trial.path = name_;
  trial.names = plan_.names;
  trial.columns.resize(plan_.names.size());
  // A first stretch of rows tells the bytes per row, hence how many rows to reserve.
  StatusOr<size_t> n = ParseRows(TimeChecker::kHeadIntervals + 1, &trial.columns);
  if (!n.ok()) return n.status();
  if (*n > 0 && size_hint > source_->consumed()) {
    const double bytes_per_row =
        static_cast<double>(source_->consumed() - header_bytes) / static_cast<double>(*n);
    const size_t rows = static_cast<size_t>(
        static_cast<double>(size_hint - header_bytes) / bytes_per_row * 1.02 + 16.0);
    for (std::vector<double>& c : trial.columns) {
      c.reserve(rows);
      AdviseHugePages(c);
    }
  }
  n = ParseRows(std::numeric_limits<size_t>::max(), &trial.columns);
  if (!n.ok()) return n.status();
  for (std::vector<double>& c : trial.columns)
    if (c.capacity() > c.size() + c.size() / 4) c.shrink_to_fit();
  trial.timing = time_.Timing();
  trial.sample_rate_hz = trial.timing.nominal_rate_hz;
  TakeWarnings(warnings);
  return trial;
}

// ---- Blocks (io/trial_block.h) ----

void TrialCsvParser::StartBlocks(size_t block_bytes, size_t header_bytes) {
  block_bytes_ = std::max<size_t>(block_bytes, 1);
  if (time_.frames() > 0 && source_->consumed() > header_bytes) {
    block_row_bytes_ = static_cast<double>(source_->consumed() - header_bytes) /
                       static_cast<double>(time_.frames());
  }
  carry_.clear();
  carry_pos_ = 0;
  block_file_ = source_->Detach(&carry_, &block_eof_);
  marker_columns_.assign(plan_.marker_names.size(), {});
  for (size_t k = 0; k < plan_.marker.size(); ++k)
    if (plan_.marker[k] >= 0)
      marker_columns_[plan_.marker[k]].push_back(static_cast<int>(k));
}

StatusOr<bool> TrialCsvParser::ReadBlock(TrialBlock* block) {
  block->head = false;
  block->read_error.clear();
  block->size = 0;
  if (blocks_done_) return false;
  // block_bytes_ from the bytes known and not handed out (carry_: what the line source
  // held, then the line cut off at the end of the previous block), then from the file;
  // cut after the last line end (twice as many bytes while there is none).
  size_t size = 0, cut = 0, target = block_bytes_;
  for (;;) {
    block->Grow(target, size);
    char* const b = block->bytes.get();
    const size_t take = std::min(carry_.size() - carry_pos_, target - size);
    std::memcpy(b + size, carry_.data() + carry_pos_, take);
    carry_pos_ += take;
    size += take;
    if (size < target && !block_eof_) {
      const size_t want = target - size;
      const size_t got = std::fread(b + size, 1, want, block_file_);
      size += got;
      if (got < want) {
        block_eof_ = true;
        if (std::ferror(block_file_))
          block->read_error = std::string("read failed (") + std::strerror(errno) + ")";
      }
    }
    const void* nl = size > 0 ? ::memrchr(b, '\n', size) : nullptr;
    if (nl != nullptr) {
      cut = static_cast<size_t>(static_cast<const char*>(nl) - b) + 1;
      break;
    }
    if (block_eof_ && carry_pos_ == carry_.size()) {  // the last line, without its end
      cut = size;
      break;
    }
    target *= 2;  // a line longer than the block
  }
  // The bytes after the cut go back in front of those not handed out yet.
  carry_.erase(carry_.begin(), carry_.begin() + static_cast<std::ptrdiff_t>(carry_pos_));
  carry_.insert(carry_.begin(), block->bytes.get() + cut, block->bytes.get() + size);
  carry_pos_ = 0;
  block->size = cut;
  if (block_eof_ && carry_.empty()) blocks_done_ = true;
  return cut > 0 || !block->read_error.empty();
}

size_t TrialCsvParser::DecodeBlock(TrialBlock* block,
                                   std::vector<std::vector<double>>* columns) const {
  block->frames = block->lines = 0;
  block->bad = false;
  const char* p = block->bytes.get();
  const char* const end = p + block->size;
  // Room for the block's rows at the head's bytes per row (+10 %): no column grows
  // while it is filled, and a slot's columns keep their capacity from block to block.
  const size_t rows =
      static_cast<size_t>(static_cast<double>(block->size) / block_row_bytes_ * 1.1) + 16;
  for (std::vector<double>& c : *columns) c.reserve(rows);
  RowError error;
  // The trackers' thresholds only (read, never changed, by Decode; Check changes
  // their state on another thread: AtRail reads the thresholds alone).
  SaturationTracker* const rails = trackers_->saturation.data();
  block->rail_hit.assign(trackers_->saturation.size(), 0);
  size_t line = 0, frames = 0;
  while (p != end) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
    const char* const next = nl != nullptr ? nl + 1 : end;
    size_t n = (nl != nullptr ? nl : end) - p;
    if (n > 0 && p[n - 1] == '\r') --n;
    const std::string_view row(p, n);
    p = next;
    if (!row.empty() && !((row.front() == ' ' || row.front() == '\t') && IsBlank(row))) {
      if (__builtin_expect(
              !ParseFields<false>(row, columns, rails, block->rail_hit.data(), 0, nullptr,
                                  nullptr, &error),
              0)) {
        block->bad = true;
        block->bad_line = line;
        block->bad_col = error.col;
        block->bad_what = std::move(error.what);
        // The bad row's fields already appended are dropped: every column holds the
        // good rows only.
        for (std::vector<double>& c : *columns) c.resize(frames);
        ++line;
        break;
      }
      ++frames;
    }
    ++line;
  }
  block->frames = frames;
  block->lines = line;
  return frames;
}

Status TrialCsvParser::CheckBlock(const TrialBlock& block, const Trial& chunk) {
  if (!status_.ok()) return status_;
  if (block.head) return Status::Ok();  // parsed and checked by the stream's Open
  const size_t n = block.frames;
  const size_t base = time_.frames();
  const double* const t = chunk.columns[plan_.time].data();
  // t on its grid, frame by frame; the rails and gaps up to the first frame refused.
  size_t good = n;
  TimeIssue issue;
  for (size_t f = 0; f < n; ++f) {
    if (__builtin_expect(!time_.Add(t[f], &issue), 0)) {
      good = f;
      break;
    }
  }
  // A column with no sample at a rail in the block (Decode's flags) and no run open
  // changes no tracker: not read again here (on another thread than Decode's).
  for (size_t k = 0; k < plan_.rail.size(); ++k) {
    if (plan_.rail[k] < 0) continue;
    SaturationTracker& rail = trackers_->saturation[plan_.rail[k]];
    if (block.rail_hit[plan_.rail[k]] || rail.open())
      rail.AddColumn(base, chunk.columns[k].data(), good);
  }
  for (size_t m = 0; m < marker_columns_.size(); ++m) {
    GapTracker& gaps = trackers_->gaps[m];
    const std::vector<int>& coords = marker_columns_[m];
    for (size_t f = 0; f < good; ++f) {
      bool gap = false;
      for (int k : coords) gap |= std::isnan(chunk.columns[k][f]);
      gaps.Add(base + f, t[f], gap);
    }
  }
  if (good > 0) last_t_ = t[good - 1];
  if (good < n) {
    // Where the refused frame's row and its t field are (the slow path: the block's
    // lines walked again).
    const char* p = block.bytes.get();
    const char* const end = p + block.size;
    size_t line = 0, frame = 0;
    for (;; ++line) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', end - p));
      const char* const next = nl != nullptr ? nl + 1 : end;
      size_t len = (nl != nullptr ? nl : end) - p;
      if (len > 0 && p[len - 1] == '\r') --len;
      const std::string_view row(p, len);
      if (!row.empty() &&
          !((row.front() == ' ' || row.front() == '\t') && IsBlank(row))) {
        if (frame == good) break;
        ++frame;
      }
      p = next;
    }
    const char* field = p;
    for (size_t i = 0; i < time_field_; ++i)
      field = static_cast<const char*>(std::memchr(field, ',', end - field)) + 1;
    finished_ = true;
    TimeFailed(issue, line_ + static_cast<int>(line) + 1,
               static_cast<int>(field - p) + 1);
    return status_;
  }
  if (block.bad) {
    finished_ = true;
    Fail(line_ + static_cast<int>(block.bad_line) + 1, block.bad_col, block.bad_what);
    return status_;
  }
  line_ += static_cast<int>(block.lines);
  checked_bytes_ += block.size;
  if (!block.read_error.empty()) {
    finished_ = true;
    return status_ = InputError(name_, block.read_error);
  }
  return Status::Ok();
}

Status TrialCsvParser::FinishBlocks() {
  if (!status_.ok()) return status_;
  if (finished_) return Status::Ok();
  finished_ = true;
  // The head has at least 2 frames (else the stream's Open finished), so time_ has
  // its nominal: only the runs still open remain.
  trackers_->Finish(time_.frames(), last_t_);
  return Status::Ok();
}

}  // namespace internal

namespace {

// Opens `path` for the parser; the error names the file.
StatusOr<FILE*> OpenForReading(const std::string& path, size_t* size) {
  FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return SystemFileError(path, "cannot open");
  struct stat st;
  *size = (::fstat(::fileno(file), &st) == 0 && S_ISREG(st.st_mode))
              ? static_cast<size_t>(st.st_size)
              : 0;
  return file;
}

}  // namespace

StatusOr<Trial> ReadTrialCsv(const std::string& path,
                             const TrialReadOptions& options,
                             Warnings* warnings) {
  size_t size = 0;
  StatusOr<FILE*> file = OpenForReading(path, &size);
  if (!file.ok()) return file.status();
  auto source = std::make_unique<internal::LineSource>(*file);
  if (options.progress != nullptr) {
    options.progress->Start("reading " + ProgressFileLabel(path), size, "bytes");
    source->set_progress(options.progress);
  }
  internal::TrialCsvParser parser(path, options, std::move(source));
  StatusOr<Trial> trial = parser.ReadAll(size, warnings);
  // The source has counted every byte read (to the end on success).
  if (options.progress != nullptr) {
    if (trial.ok()) {
      options.progress->Finish();
    } else {
      options.progress->Abandon();
    }
  }
  return trial;
}

StatusOr<Trial> ParseTrialCsv(std::string_view text,
                              const std::string& name,
                              const TrialReadOptions& options,
                              Warnings* warnings) {
  internal::TrialCsvParser parser(name, options,
                                  std::make_unique<internal::LineSource>(text));
  return parser.ReadAll(text.size(), warnings);
}

// ---------------------------------------------------------------------------------
// TrialCsvStream

// The stream as a TrialBlockReader: its head first, then the parser's blocks.
class TrialCsvStream::BlockReader : public TrialBlockReader {
 public:
  explicit BlockReader(TrialCsvStream* s) : s_(s) {}
  StatusOr<bool> Read(TrialBlock* block) override {
    if (!head_read_) {
      head_read_ = true;
      block->head = true;
      block->size = 0;
      block->read_error.clear();
      block->ready = std::move(s_->pending_.columns);
      s_->pending_.columns.clear();
      return true;
    }
    return s_->parser_->ReadBlock(block);
  }
  size_t Decode(TrialBlock* block, Trial* chunk) const override {
    const Trial& head = s_->pending_;  // its path, names, rate, timing: set by Open
    chunk->path = head.path;
    chunk->names = head.names;
    chunk->sample_rate_hz = head.sample_rate_hz;
    chunk->timing = head.timing;
    if (block->head) {
      chunk->columns.swap(block->ready);
      block->frames = chunk->frames();
      block->lines = 0;
      block->bad = false;
      return block->frames;
    }
    chunk->columns.resize(head.names.size());
    for (std::vector<double>& c : chunk->columns) c.clear();
    return s_->parser_->DecodeBlock(block, &chunk->columns);
  }
  Status Check(const TrialBlock& block, const Trial& chunk) override {
    return s_->parser_->CheckBlock(block, chunk);
  }
  Status Finish() override { return s_->parser_->FinishBlocks(); }

 private:
  TrialCsvStream* s_;
  bool head_read_ = false;
};

TrialCsvStream::TrialCsvStream() = default;
TrialCsvStream::~TrialCsvStream() = default;

StatusOr<std::unique_ptr<TrialCsvStream>> TrialCsvStream::Open(
    const std::string& path, const TrialReadOptions& options) {
  size_t size = 0;
  StatusOr<FILE*> file = OpenForReading(path, &size);
  if (!file.ok()) return file.status();
  std::unique_ptr<TrialCsvStream> stream(new TrialCsvStream());
  stream->parser_ = std::make_unique<internal::TrialCsvParser>(
      path, options, std::make_unique<internal::LineSource>(*file));
  SHCT_RETURN_IF_ERROR(stream->parser_->ReadHeader());
  stream->file_bytes_ = size;
  stream->header_bytes_ = stream->parser_->consumed();
  Trial& pending = stream->pending_;
  pending.path = path;
  pending.names = stream->parser_->plan().names;
  pending.columns.resize(pending.names.size());
  // Enough frames to fix the nominal interval (or the whole of a short trial).
  StatusOr<size_t> n = stream->parser_->ParseRows(
      internal::TimeChecker::kHeadIntervals + 1, &pending.columns);
  if (!n.ok()) return n.status();
  // Either the head is complete or the end of file was reached (and checked).
  CHECK(stream->parser_->time().has_nominal());
  pending.sample_rate_hz = stream->sample_rate_hz();
  pending.timing = stream->timing();
  return stream;
}

const std::vector<std::string>& TrialCsvStream::names() const {
  return parser_->plan().names;
}

double TrialCsvStream::sample_rate_hz() const {
  return 1.0 / parser_->time().nominal_dt();
}

TrialTiming TrialCsvStream::timing() const { return parser_->time().Timing(); }

StatusOr<size_t> TrialCsvStream::Next(size_t max_frames, Trial* chunk) {
  CHECK_GT(max_frames, 0u);
  chunk->path = parser_->name();
  chunk->names = names();
  chunk->sample_rate_hz = sample_rate_hz();
  chunk->timing = timing();
  chunk->columns.resize(chunk->names.size());
  const size_t reserve = std::min<size_t>(max_frames, size_t{1} << 16);
  for (std::vector<double>& c : chunk->columns) {
    c.clear();
    c.reserve(reserve);
  }
  size_t n = 0;
  const size_t available = pending_.frames() - pending_pos_;
  if (available > 0) {
    n = std::min(available, max_frames);
    for (size_t k = 0; k < chunk->columns.size(); ++k) {
      const std::vector<double>& from = pending_.columns[k];
      chunk->columns[k].assign(from.begin() + pending_pos_,
                               from.begin() + pending_pos_ + n);
    }
    pending_pos_ += n;
    if (pending_pos_ == pending_.frames()) {
      pending_.columns.clear();
      pending_.columns.shrink_to_fit();
      pending_pos_ = 0;
    }
  }
  if (n < max_frames) {
    StatusOr<size_t> more = parser_->ParseRows(max_frames - n, &chunk->columns);
    if (!more.ok()) return more.status();
    n += *more;
  }
  return n;
}

size_t TrialCsvStream::EstimatedFrames() const {
  const size_t frames = parser_->time().frames();
  if (parser_->finished()) return frames;
  const size_t consumed = parser_->consumed();
  if (file_bytes_ == 0 || frames == 0 || consumed <= header_bytes_) return 0;
  const double rows_bytes = static_cast<double>(consumed - header_bytes_);
  const double all_bytes =
      static_cast<double>(std::max(file_bytes_, consumed) - header_bytes_);
  return static_cast<size_t>(static_cast<double>(frames) * all_bytes / rows_bytes + 0.5);
}

TrialBlockReader* TrialCsvStream::Blocks(size_t block_bytes) {
  CHECK(blocks_ == nullptr && pending_pos_ == 0 && pending_.frames() > 0)
      << "TrialCsvStream::Blocks: once, before any Next";
  parser_->StartBlocks(block_bytes, header_bytes_);
  blocks_ = std::make_unique<BlockReader>(this);
  return blocks_.get();
}

Warnings TrialCsvStream::TakeWarnings() {
  Warnings w;
  parser_->TakeWarnings(&w);
  return w;
}

}  // namespace shct
