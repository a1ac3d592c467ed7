// C3D trial reader (SPEC §5.1); see io/c3d_reader.h.
#include "io/c3d_reader.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "core/format.h"
#include "io/c3d_parser.h"
#include "io/trial_checks.h"

namespace shct {
namespace {

using c3d::kBlockBytes;
using c3d::Parameter;
using c3d::Processor;
using internal::ByteSource;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Bytes read from the data section at a time: large enough to amortise the reads, small
// enough to keep streaming memory bounded (~1 MB).
constexpr size_t kReadBufferBytes = size_t{1} << 20;

std::string Num(double v) { return internal::FormatG(v, 6); }

class FileSource : public ByteSource {
 public:
  ~FileSource() override {
    if (f_ != nullptr) std::fclose(f_);
  }
  Status Open(const std::string& path) {
    f_ = std::fopen(path.c_str(), "rb");
    if (f_ == nullptr) return SystemFileError(path, "cannot open");
    if (std::fseek(f_, 0, SEEK_END) != 0)
      return Status::Error(path + ": cannot seek (not a regular file?)");
    const long end = std::ftell(f_);
    if (end < 0) return Status::Error(path + ": cannot tell its size");
    size_ = static_cast<size_t>(end);
    pos_ = size_;
    return Status::Ok();
  }
  size_t size() const override { return size_; }
  size_t Read(size_t offset, size_t n, uint8_t* out) override {
    if (offset >= size_) return 0;
    if (offset != pos_) {
      if (std::fseek(f_, static_cast<long>(offset), SEEK_SET) != 0) return 0;
    }
    const size_t got = std::fread(out, 1, std::min(n, size_ - offset), f_);
    pos_ = offset + got;
    return got;
  }

 private:
  std::FILE* f_ = nullptr;
  size_t size_ = 0, pos_ = 0;
};

class MemorySource : public ByteSource {
 public:
  explicit MemorySource(std::string_view bytes) : bytes_(bytes) {}
  size_t size() const override { return bytes_.size(); }
  size_t Read(size_t offset, size_t n, uint8_t* out) override {
    if (offset >= bytes_.size()) return 0;
    const size_t got = std::min(n, bytes_.size() - offset);
    std::memcpy(out, bytes_.data() + offset, got);
    return got;
  }

 private:
  std::string_view bytes_;
};

// Makes every column hold exactly `rows` values in memory that is already mapped.
// Called when a chunk's columns must grow (the whole-file read: one fresh column per
// channel), never on a reused chunk. The old values are dropped first (they are all
// replaced), so growing copies nothing.
//
// Why: fresh memory costs a page fault per 4 KiB on first touch, and that, not
// decoding, dominates a whole-file read. On the trial of benchmarks/c3d_reader_
// benchmark.cc (60,000 rows × 60 columns = 29 MB, ~7,000 pages), in the project's VM:
// decoding takes ~10 ms (the streamed read, chunk reused), touching 29 MB of new pages
// ~80 ms (each 4 KiB page ~11 µs: the guest's fault, then the hypervisor's first
// mapping of it); the whole-file read took ~110 ms, ~30 ms with these hints. They
// change neither the memory used nor a value:
//   - the columns, allocated one after the other, are normally contiguous (the
//     allocator maps each large block next to the last); when their span is their own
//     bytes (plus at most a block header per column), the 2 MiB-aligned part of it is
//     marked MADV_HUGEPAGE and collapsed into huge pages (MADV_COLLAPSE, Linux ≥ 6.1):
//     one mapping per 2 MiB (measured: 29 MB touched in ~10 ms instead of ~80 ms);
//   - every remaining page is faulted in one system call per column
//     (MADV_POPULATE_WRITE, Linux ≥ 5.14) rather than one trap each (~45 ms instead of
//     ~80 ms where huge pages are refused).
// Where the kernel refuses a hint (older kernel, THP off) nothing changes but speed.
void FreshColumns(size_t rows, std::vector<std::vector<double>>* columns) {
#ifndef MADV_POPULATE_WRITE
  constexpr int MADV_POPULATE_WRITE = 23;  // <linux/mman.h>, Linux 5.14
#endif
#ifndef MADV_COLLAPSE
  constexpr int MADV_COLLAPSE = 25;  // <linux/mman.h>, Linux 6.1
#endif
  static const uintptr_t kPage = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  for (std::vector<double>& c : *columns) {
    c.clear();
    c.shrink_to_fit();
  }
  const uintptr_t bytes = rows * sizeof(double);
  uintptr_t lo = std::numeric_limits<uintptr_t>::max(), hi = 0;
  for (std::vector<double>& c : *columns) {
    c.reserve(rows);
    lo = std::min(lo, reinterpret_cast<uintptr_t>(c.data()));
    hi = std::max(hi, reinterpret_cast<uintptr_t>(c.data()) + bytes);
  }
  // Contiguous: the span holds nothing but the columns and one page of allocator
  // header per column (glibc: 16 bytes before each block, blocks page-rounded), so the
  // hints touch no one else's memory beyond a few pages.
  const uintptr_t n = columns->size();
  if (n > 0 && hi - lo <= n * (bytes + kPage)) {
    const uintptr_t first = (lo + kHuge - 1) & ~(kHuge - 1), last = hi & ~(kHuge - 1);
    if (last > first) {
      void* start = reinterpret_cast<void*>(first);
      if (::madvise(start, last - first, MADV_HUGEPAGE) == 0)
        ::madvise(start, last - first, MADV_COLLAPSE);
    }
  }
  for (std::vector<double>& c : *columns) {
    // Whole pages inside the buffer only: the allocator's own bytes are left alone.
    const uintptr_t begin = reinterpret_cast<uintptr_t>(c.data());
    const uintptr_t first = (begin + kPage - 1) & ~(kPage - 1);
    const uintptr_t last = (begin + bytes) & ~(kPage - 1);
    if (last > first)
      ::madvise(reinterpret_cast<void*>(first), last - first, MADV_POPULATE_WRITE);
    c.resize(rows);
  }
}

}  // namespace

namespace internal {

Status C3dParser::BuildPlan() {
  std::vector<std::string> names = {"t"}, where = {file_ + ": time"};
  for (size_t k = 0; k < info.points; ++k) {
    for (const char* c : {"_x", "_y", "_z"}) {
      names.push_back(info.point_labels[k] + c);
      where.push_back(file_ + ": parameter POINT:LABELS element " +
                      std::to_string(k + 1));
    }
  }
  for (size_t k = 0; k < info.analog_channels; ++k) {
    names.push_back(info.analog_labels[k]);
    where.push_back(file_ + ": parameter ANALOG:LABELS element " + std::to_string(k + 1));
  }
  // A file column named `t` would clash with the time axis the reader makes.
  for (size_t i = 1; i < names.size(); ++i) {
    if (names[i] == "t") {
      return Status::Error(where[i] +
                           ": a channel labelled 't' clashes with the time column");
    }
  }
  SHCT_RETURN_IF_ERROR(PlanColumns(names, options_, where, file_, &plan));
  point_kept_.assign(3 * info.points, -1);
  analog_kept_.assign(info.analog_channels, -1);
  for (size_t k = 0; k < info.points; ++k) {
    bool any = false;
    for (int c = 0; c < 3; ++c) {
      point_kept_[3 * k + c] = plan.kept_of_source[1 + 3 * k + c];
      any = any || point_kept_[3 * k + c] >= 0;
    }
    if (any) {
      kept_points_.push_back(k);
      if (point_to_mm_[k] == 0.0) {
        return Status::Error(file_ + ": parameter POINT:UNITS element " +
                             std::to_string(k + 1) + ": point '" + info.point_labels[k] +
                             "' is in '" + info.point_units[k] +
                             "', expected mm, cm or m");
      }
    }
  }
  for (size_t k = 0; k < info.analog_channels; ++k) {
    const int kept = plan.kept_of_source[1 + 3 * info.points + k];
    analog_kept_[k] = kept;
    if (kept < 0) continue;
    kept_analog_.push_back(k);
    const ColumnClass c = plan.classes[kept];
    if ((c == ColumnClass::kAccelerometer || c == ColumnClass::kGyroscope) &&
        !info.analog_is_voltage[k]) {
      return Status::Error(file_ + ": parameter ANALOG:UNITS element " +
                           std::to_string(k + 1) + ": channel '" + info.analog_labels[k] +
                           "' read as " + plan.names[kept] + " is in '" +
                           info.analog_units[k] +
                           "', expected V, mV or uV (a sensor channel)");
    }
  }
  trackers_ = std::make_unique<Trackers>(plan, options_);
  return Status::Ok();
}

Status C3dParser::Open(std::unique_ptr<ByteSource> source,
                       const std::string& name,
                       const TrialReadOptions& options) {
  source_ = std::move(source);
  file_ = name;
  options_ = options;
  info.path = name;
  SHCT_RETURN_IF_ERROR(ValidateTrialReadOptions(options));
  SHCT_RETURN_IF_ERROR(ParseHeader());
  SHCT_RETURN_IF_ERROR(BuildPlan());
  if (count_gaps) invalid_frames.assign(info.points, 0);
  const size_t k = info.analog_per_frame;
  for (size_t s = 0; s < k; ++s)
    weight_.push_back(static_cast<double>(s) / static_cast<double>(k));
  return Status::Ok();
}

Status C3dParser::DecodeFrame(size_t frame, bool count, double* points, double* analog) {
  if (frame < buffer_first_ || frame >= buffer_first_ + buffer_frames_) {
    const size_t per = std::max<size_t>(1, kReadBufferBytes / info.frame_bytes);
    const size_t n = std::min(per, info.point_frames - frame);
    buffer_.resize(n * info.frame_bytes);
    const size_t offset = info.data_offset + frame * info.frame_bytes;
    if (source_->Read(offset, buffer_.size(), buffer_.data()) != buffer_.size()) {
      return Status::Error(file_ + ": byte " + std::to_string(offset) +
                           ": cannot read the data section (file changed or unreadable)");
    }
    buffer_first_ = frame;
    buffer_frames_ = n;
  }
  const uint8_t* p = buffer_.data() + (frame - buffer_first_) * info.frame_bytes;
  const Processor proc = info.processor;
  const bool fl = info.float_storage;
  const size_t word = fl ? 4 : 2;
  if (count_gaps && count) {
    for (size_t k = 0; k < info.points; ++k) {
      const uint8_t* q = p + 4 * k * word;
      const bool valid =
          fl ? c3d::GetFloat(q + 12, proc) >= 0.0f : c3d::GetInt16(q + 6, proc) >= 0;
      if (!valid) ++invalid_frames[k];
    }
  }
  std::fill(points, points + 3 * kept_points_.size(), kNaN);
  for (size_t i = 0; i < kept_points_.size(); ++i) {
    const size_t k = kept_points_[i];
    const uint8_t* q = p + 4 * k * word;
    double xyz[3];
    bool valid;
    if (fl) {
      const float r = c3d::GetFloat(q + 12, proc);
      valid = r >= 0.0f;  // negative residual word: invalid; NaN counts as invalid too
      for (int c = 0; c < 3; ++c)
        xyz[c] = c3d::GetFloat(q + 4 * c, proc) * point_to_mm_[k];
    } else {
      valid = c3d::GetInt16(q + 6, proc) >= 0;
      const double s = int_point_scale_ * point_to_mm_[k];
      for (int c = 0; c < 3; ++c) xyz[c] = c3d::GetInt16(q + 2 * c, proc) * s;
    }
    if (valid) {
      for (int c = 0; c < 3; ++c)
        if (!std::isfinite(xyz[c])) valid = false;
    }
    if (!valid) continue;
    for (int c = 0; c < 3; ++c) points[3 * i + c] = xyz[c];
  }
  const size_t na = info.analog_channels, ka = kept_analog_.size();
  const uint8_t* a = p + 4 * info.points * word;
  for (size_t s = 0; s < info.analog_per_frame && ka > 0; ++s) {
    for (size_t i = 0; i < ka; ++i) {
      const size_t k = kept_analog_[i];
      const uint8_t* q = a + (s * na + k) * word;
      double raw;
      if (fl) {
        raw = c3d::GetFloat(q, proc);
      } else if (analog_unsigned_) {
        raw = c3d::GetUint16(q, proc);
      } else {
        raw = c3d::GetInt16(q, proc);
      }
      const double v = (raw - info.analog_offset[k]) * info.analog_gain[k];
      if (!std::isfinite(v)) {
        return Status::Error(
            file_ + ": byte " +
            std::to_string(info.data_offset + frame * info.frame_bytes + (q - p)) +
            ": analog channel '" + info.analog_labels[k] + "' frame " +
            std::to_string(frame) + ": expected a finite sample, found " + Num(v));
      }
      analog[s * ka + i] = v;
    }
  }
  return Status::Ok();
}

StatusOr<size_t> C3dParser::Next(size_t max_rows, Trial* chunk) {
  if (!failed_.ok()) return failed_;
  const size_t ncols = plan.names.size();
  chunk->names = plan.names;
  chunk->columns.resize(ncols);
  chunk->sample_rate_hz = info.rate_hz();
  chunk->path = file_;
  const size_t k = info.analog_per_frame;
  const size_t total = info.rows();
  const size_t n = done_ ? 0 : std::min(max_rows, total - next_row_);
  bool grow = false;
  for (const auto& c : chunk->columns) grow = grow || c.capacity() < n;
  if (grow) {
    FreshColumns(n, &chunk->columns);
  } else {
    for (auto& c : chunk->columns) c.resize(n);
  }
  if (n == 0) {
    done_ = true;
    return size_t{0};
  }
  const double rate = info.rate_hz();
  const size_t kp = kept_points_.size(), ka = kept_analog_.size();
  std::vector<double*> point_out(3 * kp, nullptr), analog_out(ka, nullptr);
  for (size_t i = 0; i < kp; ++i)
    for (int c = 0; c < 3; ++c) {
      const int col = point_kept_[3 * kept_points_[i] + c];
      if (col >= 0) point_out[3 * i + c] = chunk->columns[col].data();
    }
  for (size_t i = 0; i < ka; ++i)
    analog_out[i] = chunk->columns[analog_kept_[kept_analog_[i]]].data();
  double* time = chunk->columns[plan.time].data();
  const size_t first = next_row_;  // row of chunk index 0

  // Frames are decoded in batches, then written column by column: each column gets
  // long sequential runs (writing row by row across ~100 columns is several times
  // slower, every store landing on another cache line and page).
  // Batches of at most 512 frames and ~1 MB of file bytes (their decoded values are
  // 2–4× that), so memory stays bounded however wide a frame is.
  const size_t kBatchFrames =
      std::clamp<size_t>(kReadBufferBytes / info.frame_bytes, 1, 512);
  const size_t end_row = next_row_ + n;
  for (size_t row = next_row_; row < end_row;) {
    const size_t f0 = row / k;
    const size_t f1 = std::min((end_row - 1) / k + 1, f0 + kBatchFrames);  // [f0, f1)
    const size_t m = f1 - f0;
    const bool look_ahead = f1 < info.point_frames && k > 1;
    batch_points_.resize((m + 1) * 3 * kp);
    batch_analog_.resize(m * k * ka);
    for (size_t f = f0; f < f1; ++f) {
      // A frame whose first row was emitted by an earlier chunk is decoded again but
      // counted once: where its first row is emitted.
      Status s = DecodeFrame(f, f * k >= row, batch_points_.data() + (f - f0) * 3 * kp,
                             batch_analog_.data() + (f - f0) * k * ka);
      if (!s.ok()) return Fail(s);
    }
    if (look_ahead) {
      scratch_analog_.resize(k * ka);  // the look-ahead's analog: not used
      Status s = DecodeFrame(f1, false, batch_points_.data() + m * 3 * kp,
                             scratch_analog_.data());
      if (!s.ok()) return Fail(s);
    } else {
      std::fill(batch_points_.begin() + m * 3 * kp, batch_points_.end(), kNaN);
    }
    const size_t stop = std::min(end_row, f1 * k);  // rows [row, stop) in this batch
    for (size_t r = row; r < stop; ++r) time[r - first] = static_cast<double>(r) / rate;
    // Markers: frame by frame, its k rows from the two frames' values (one division
    // per frame, not per row); the weights s/k are computed once.
    for (size_t j = 0; j < 3 * kp; ++j) {
      if (point_out[j] == nullptr) continue;
      double* out = point_out[j] - first;
      const double* pj = batch_points_.data() + j;
      for (size_t r = row; r < stop;) {
        const size_t f = r / k, s_end = std::min(k, stop - f * k);
        const double p0 = pj[(f - f0) * 3 * kp];
        size_t s = r - f * k;
        if (s == 0) out[f * k + s++] = p0;  // the point frame: the file's value exactly
        if (s < s_end) {
          // NaN at either end stays NaN: gaps are never bridged; after the last point
          // frame the next one is NaN.
          const double p1 = pj[(f - f0 + 1) * 3 * kp];
          for (; s < s_end; ++s)
            out[f * k + s] = (1.0 - weight_[s]) * p0 + weight_[s] * p1;
        }
        r = f * k + s_end;
      }
    }
    // Analog: row r of the batch is sample (r − f0·k) of its decoded values.
    for (size_t i = 0; i < ka; ++i) {
      double* out = analog_out[i] - first;
      const double* in = batch_analog_.data() + i;
      for (size_t r = row; r < stop; ++r) out[r] = in[(r - f0 * k) * ka];
    }
    row = stop;
  }
  next_row_ = end_row;
  if (next_row_ == total) done_ = true;
  // Warnings' trackers: saturation column by column, gaps marker by marker.
  for (size_t c = 0; c < ncols; ++c) {
    if (plan.rail[c] < 0) continue;
    SaturationTracker& sat = trackers_->saturation[plan.rail[c]];
    const double* v = chunk->columns[c].data();
    for (size_t r = 0; r < n; ++r) sat.Add(rows_out_ + r, v[r]);
  }
  if (!plan.marker_names.empty()) {
    std::vector<std::vector<const double*>> of_marker(plan.marker_names.size());
    for (size_t c = 0; c < ncols; ++c)
      if (plan.marker[c] >= 0)
        of_marker[plan.marker[c]].push_back(chunk->columns[c].data());
    for (size_t g = 0; g < of_marker.size(); ++g) {
      GapTracker& gaps = trackers_->gaps[g];
      for (size_t r = 0; r < n; ++r) {
        bool gap = false;
        for (const double* v : of_marker[g]) gap = gap || std::isnan(v[r]);
        gaps.Add(rows_out_ + r, time[r], gap);
      }
    }
  }
  rows_out_ += n;
  t_last_ = time[n - 1];
  if (done_) trackers_->Finish(rows_out_, t_last_);
  return n;
}

Warnings C3dParser::TakeWarnings() {
  Warnings out = std::move(warnings_);
  warnings_.clear();
  if (!warned_ignored_) {
    if (options_.warn_ignored_columns) AppendIgnoredWarning(file_, plan, &out);
    warned_ignored_ = true;
  }
  if (trackers_ != nullptr) trackers_->TakeWarnings(file_, plan, options_, &out);
  return out;
}

StatusOr<std::unique_ptr<ByteSource>> OpenC3dFile(const std::string& path) {
  auto file = std::make_unique<FileSource>();
  SHCT_RETURN_IF_ERROR(file->Open(path));
  return std::unique_ptr<ByteSource>(std::move(file));
}

}  // namespace internal

C3dTrialStream::C3dTrialStream() : parser_(std::make_unique<internal::C3dParser>()) {}
C3dTrialStream::~C3dTrialStream() = default;

StatusOr<std::unique_ptr<C3dTrialStream>> C3dTrialStream::Open(
    const std::string& path, const TrialReadOptions& options) {
  auto file = std::make_unique<FileSource>();
  SHCT_RETURN_IF_ERROR(file->Open(path));
  std::unique_ptr<C3dTrialStream> s(new C3dTrialStream());
  SHCT_RETURN_IF_ERROR(s->parser_->Open(std::move(file), path, options));
  return s;
}

StatusOr<std::unique_ptr<C3dTrialStream>> C3dTrialStream::OpenBytes(
    std::string_view bytes, const std::string& name, const TrialReadOptions& options) {
  std::unique_ptr<C3dTrialStream> s(new C3dTrialStream());
  SHCT_RETURN_IF_ERROR(
      s->parser_->Open(std::make_unique<MemorySource>(bytes), name, options));
  return s;
}

const C3dInfo& C3dTrialStream::info() const { return parser_->info; }
const std::vector<std::string>& C3dTrialStream::names() const {
  return parser_->plan.names;
}
double C3dTrialStream::sample_rate_hz() const { return parser_->info.rate_hz(); }
StatusOr<size_t> C3dTrialStream::Next(size_t max_frames, Trial* chunk) {
  return parser_->Next(max_frames, chunk);
}
Warnings C3dTrialStream::TakeWarnings() { return parser_->TakeWarnings(); }
size_t C3dTrialStream::EstimatedFrames() const { return parser_->info.rows(); }

namespace {

StatusOr<Trial> ReadAll(C3dTrialStream* stream, Warnings* warnings) {
  Trial trial;
  StatusOr<size_t> n = stream->Next(stream->EstimatedFrames(), &trial);
  if (!n.ok()) return n.status();
  Trial rest;
  for (;;) {  // normally empty: the first call read every row
    StatusOr<size_t> m = stream->Next(stream->EstimatedFrames(), &rest);
    if (!m.ok()) return m.status();
    if (*m == 0) break;
    for (size_t c = 0; c < trial.columns.size(); ++c)
      trial.columns[c].insert(trial.columns[c].end(), rest.columns[c].begin(),
                              rest.columns[c].end());
  }
  Warnings w = stream->TakeWarnings();
  if (warnings != nullptr) warnings->insert(warnings->end(), w.begin(), w.end());
  return trial;
}

}  // namespace

StatusOr<Trial> ReadTrialC3d(const std::string& path,
                             const TrialReadOptions& options,
                             Warnings* warnings) {
  if (options.progress != nullptr) {
    options.progress->Start("reading " + ProgressFileLabel(path), 0, "frames");
  }
  StatusOr<std::unique_ptr<C3dTrialStream>> stream = C3dTrialStream::Open(path, options);
  StatusOr<Trial> trial =
      stream.ok() ? ReadAll(stream->get(), warnings) : StatusOr<Trial>(stream.status());
  if (options.progress != nullptr) {
    if (trial.ok()) {
      options.progress->SetTotal(trial->frames());
      options.progress->Update(trial->frames());
      options.progress->Finish();
    } else {
      options.progress->Abandon();
    }
  }
  return trial;
}

StatusOr<Trial> ParseTrialC3d(std::string_view bytes,
                              const std::string& name,
                              const TrialReadOptions& options,
                              Warnings* warnings) {
  StatusOr<std::unique_ptr<C3dTrialStream>> stream =
      C3dTrialStream::OpenBytes(bytes, name, options);
  if (!stream.ok()) return stream.status();
  return ReadAll(stream->get(), warnings);
}

}  // namespace shct
