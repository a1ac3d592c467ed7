// C3D trial reader (SPEC §5.1); see io/c3d_reader.h.
#include "io/c3d_reader.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>

#include "core/format.h"
#include "io/trial_checks.h"

namespace shct {
namespace {

using c3d::kBlockBytes;
using c3d::Parameter;
using c3d::Processor;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Bytes read from the data section at a time: large enough to amortise the reads, small
// enough to keep streaming memory bounded (~1 MB).
constexpr size_t kReadBufferBytes = size_t{1} << 20;

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string Trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\0')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\0')) --b;
  return s.substr(a, b - a);
}

std::string Num(double v) { return internal::FormatG(v, 6); }

// Where bytes come from: a file (read on demand) or memory.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual size_t size() const = 0;
  // Copies up to n bytes at `offset` into out; returns the number copied.
  virtual size_t Read(size_t offset, size_t n, uint8_t* out) = 0;
};

class FileSource : public ByteSource {
 public:
  ~FileSource() override {
    if (f_ != nullptr) std::fclose(f_);
  }
  Status Open(const std::string& path) {
    f_ = std::fopen(path.c_str(), "rb");
    if (f_ == nullptr)
      return Status::Error(path + ": cannot open (" + std::strerror(errno) + ")");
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

// mm per unit of POINT:UNITS; 0 if unknown. Empty = mm (the format's default).
double PointUnitToMm(const std::string& unit) {
  const std::string u = Trim(unit);
  if (u.empty() || u == "mm" || u == "MM") return 1.0;
  if (u == "cm" || u == "CM") return 10.0;
  if (u == "m" || u == "M") return 1000.0;
  return 0.0;
}

// V per unit of ANALOG:UNITS; 0 if not a voltage. Case matters (mV ≠ MV).
double AnalogUnitToV(const std::string& unit) {
  const std::string u = Trim(unit);
  if (u == "V" || u == "v" || u == "volt" || u == "Volt" || u == "Volts") return 1.0;
  if (u == "mV") return 1e-3;
  if (u == "uV" || u == "\xc2\xb5V" || u == "\xce\xbcV") return 1e-6;
  return 0.0;
}

}  // namespace

const c3d::Parameter* C3dInfo::Find(const std::string& group,
                                    const std::string& name) const {
  const std::string g = Upper(group), n = Upper(name);
  for (const c3d::Parameter& p : parameters)
    if (Upper(p.group) == g && Upper(p.name) == n) return &p;
  return nullptr;
}

bool HasC3dSignature(const uint8_t* bytes, size_t size) {
  if (size < 2 || bytes[1] != c3d::kKey || bytes[0] < 2) return false;
  const size_t section = C3dParameterOffset(bytes);
  if (size < section + 4) return false;
  return bytes[section + 3] >= 84 && bytes[section + 3] <= 86;
}

namespace internal {

class C3dParser {
 public:
  Status Open(std::unique_ptr<ByteSource> source,
              const std::string& name,
              const TrialReadOptions& options);
  StatusOr<size_t> Next(size_t max_rows, Trial* chunk);
  Warnings TakeWarnings();

  C3dInfo info;
  ColumnPlan plan;

  // Frames' invalid counts per point (for DescribeC3d), when count_gaps is set.
  bool count_gaps = false;
  std::vector<size_t> invalid_frames;

 private:
  Status ParseHeader();
  Status BuildPlan();
  // Decodes point frame `frame` into points[3 × kept points] (NaN when invalid) and
  // analog[analog_per_frame × kept channels]; `count`: add its invalid points to
  // invalid_frames (count_gaps; once per frame).
  Status DecodeFrame(size_t frame, bool count, double* points, double* analog);
  Status Fail(const Status& s) {
    failed_ = s;
    return s;
  }
  std::vector<double> Continued(const std::string& group,
                                const std::string& name,
                                size_t n,
                                double fill) const;
  std::vector<std::string> ContinuedStrings(const std::string& group,
                                            const std::string& name,
                                            size_t n) const;

  std::unique_ptr<ByteSource> source_;
  std::string file_;
  TrialReadOptions options_;
  bool analog_unsigned_ = false;
  double int_point_scale_ = 1.0;     // mm per count is this × unit factor
  std::vector<double> point_to_mm_;  // per point
  // Kept columns: per point coordinate / analog channel, its kept index or −1.
  std::vector<int> point_kept_;      // 3 per point
  std::vector<int> analog_kept_;     // per channel
  std::vector<size_t> kept_points_;  // points with at least one kept coordinate
  std::vector<size_t> kept_analog_;  // channels kept
  std::vector<uint8_t> buffer_;
  size_t buffer_first_ = 0, buffer_frames_ = 0;  // frames held in buffer_
  size_t next_row_ = 0;                          // first row of the next chunk
  bool done_ = false;
  // A batch of decoded frames: points of frames f … f + m (one look-ahead), analog of
  // f … f + m − 1.
  std::vector<double> batch_points_, batch_analog_, scratch_analog_;
  std::vector<double> weight_;  // s / k for s = 0 … k − 1 (marker interpolation)
  std::unique_ptr<Trackers> trackers_;
  size_t rows_out_ = 0;
  double t_last_ = 0.0;
  Warnings warnings_;
  bool warned_ignored_ = false;
  Status failed_;
};

std::vector<double> C3dParser::Continued(const std::string& group,
                                         const std::string& name,
                                         size_t n,
                                         double fill) const {
  std::vector<double> out;
  for (int k = 1; out.size() < n; ++k) {
    const Parameter* p = info.Find(group, k == 1 ? name : name + std::to_string(k));
    if (p == nullptr) break;
    for (double v : p->numbers) {
      if (out.size() == n) break;
      out.push_back(v);
    }
    if (k > 255) break;
  }
  out.resize(n, fill);
  return out;
}

std::vector<std::string> C3dParser::ContinuedStrings(const std::string& group,
                                                     const std::string& name,
                                                     size_t n) const {
  std::vector<std::string> out;
  for (int k = 1; out.size() < n; ++k) {
    const Parameter* p = info.Find(group, k == 1 ? name : name + std::to_string(k));
    if (p == nullptr || p->type != -1) break;
    for (const std::string& s : p->strings) {
      if (out.size() == n) break;
      out.push_back(s);
    }
    if (k > 255) break;
  }
  return out;
}

Status C3dParser::ParseHeader() {
  const std::string& f = file_;
  const size_t size = source_->size();
  uint8_t h[kBlockBytes];
  if (size < kBlockBytes || source_->Read(0, kBlockBytes, h) != kBlockBytes) {
    return Status::Error(f +
                         ": byte 0: expected a C3D header of 512 bytes, the file has " +
                         std::to_string(size));
  }
  if (h[1] != c3d::kKey) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", h[1]);
    return Status::Error(f + ": byte 1: expected the C3D key 0x50, found " + hex);
  }
  if (h[0] < 2) {
    return Status::Error(
        f + ": byte 0: expected the parameter section's block (≥ 2), found " +
        std::to_string(h[0]));
  }
  const size_t section = C3dParameterOffset(h);
  uint8_t sh[4];
  if (source_->Read(section, 4, sh) != 4) {
    return Status::Error(f + ": byte " + std::to_string(section) +
                         ": expected the parameter section, found the end of the file");
  }
  const size_t blocks = std::max<size_t>(sh[2], 1);
  std::vector<uint8_t> params(std::min(blocks * kBlockBytes, size - section));
  source_->Read(section, params.size(), params.data());
  Processor proc;
  std::vector<Parameter> parameters;
  SHCT_RETURN_IF_ERROR(
      c3d::ParseParameters(f, params.data(), params.size(), section, &proc, &parameters));
  info.parameters = std::move(parameters);
  info.processor = proc;

  const auto u16 = [&](int word) { return c3d::GetUint16(h + 2 * (word - 1), proc); };
  const float header_scale = c3d::GetFloat(h + 12, proc);
  const float header_rate = c3d::GetFloat(h + 20, proc);
  info.points = u16(2);
  const size_t analog_total = u16(3);
  size_t first = u16(4), last = u16(5);
  size_t data_block = u16(9);
  size_t spf = u16(10);

  const auto number = [&](const char* g, const char* n, double fallback) {
    const Parameter* p = info.Find(g, n);
    return p != nullptr && !p->numbers.empty() ? p->numbers[0] : fallback;
  };
  const auto where = [&](const char* g, const char* n) {
    return f + ": parameter " + std::string(g) + ":" + n;
  };

  // Storage and scale: the header's sign decides the layout (it is what every reader
  // uses); POINT:SCALE, when present, gives the integer scale.
  info.float_storage = header_scale < 0.0f;
  info.point_scale = number("POINT", "SCALE", header_scale);
  if (!std::isfinite(info.point_scale)) {
    return Status::Error(where("POINT", "SCALE") + ": expected a finite scale, found " +
                         Num(info.point_scale));
  }
  int_point_scale_ = std::fabs(info.point_scale);
  if (!info.float_storage && info.points > 0 && !(int_point_scale_ > 0.0)) {
    return Status::Error(f +
                         ": byte 12: integer storage needs a non-zero point scale "
                         "(POINT:SCALE), found 0");
  }
  const double used = number("POINT", "USED", static_cast<double>(info.points));
  if (static_cast<size_t>(used < 0 ? used + 65536 : used) != info.points) {
    warnings_.push_back({f + ": parameter POINT:USED says " + Num(used) +
                         " points, the header " + std::to_string(info.points) +
                         "; the header's count is read (it is the data's layout)"});
  }

  // Rates.
  info.point_rate_hz = number("POINT", "RATE", header_rate);
  if (!(info.point_rate_hz > 0.0) || !std::isfinite(info.point_rate_hz)) {
    return Status::Error(where("POINT", "RATE") +
                         ": expected a positive frame rate (Hz), found " +
                         Num(info.point_rate_hz));
  }
  // Analog layout: analog_total samples per frame = channels × spf.
  double channels = number("ANALOG", "USED", -1.0);
  if (channels < 0.0) {
    channels = spf > 0 ? static_cast<double>(analog_total / spf) : 0.0;
  }
  info.analog_channels = static_cast<size_t>(channels);
  if (analog_total == 0) {
    info.analog_channels = 0;
  } else {
    if (info.analog_channels == 0) {
      return Status::Error(where("ANALOG", "USED") +
                           ": 0 channels, but the header holds " +
                           std::to_string(analog_total) + " analog samples per frame");
    }
    if (spf == 0) spf = analog_total / info.analog_channels;
    if (spf * info.analog_channels != analog_total) {
      return Status::Error(where("ANALOG", "USED") + ": " +
                           std::to_string(info.analog_channels) +
                           " channels do not divide the header's " +
                           std::to_string(analog_total) + " analog samples per frame");
    }
    const double analog_rate = info.point_rate_hz * static_cast<double>(spf);
    const double declared = number("ANALOG", "RATE", analog_rate);
    // The rate parameters are 32-bit floats: 1e-5 relative covers their rounding.
    if (!(std::fabs(declared - analog_rate) <= 1e-5 * analog_rate)) {
      return Status::Error(where("ANALOG", "RATE") + ": " + Num(declared) +
                           " Hz is not " + std::to_string(spf) + " samples per frame × " +
                           Num(info.point_rate_hz) + " Hz");
    }
    info.analog_rate_hz = analog_rate;
  }
  info.analog_per_frame = info.analog_channels > 0 ? spf : 1;

  // Data section.
  if (data_block == 0) data_block = static_cast<size_t>(number("POINT", "DATA_START", 0));
  if (data_block < 2) {
    return Status::Error(f +
                         ": byte 16: expected the first block of the data section "
                         "(≥ 2), found " +
                         std::to_string(data_block));
  }
  info.data_offset = (data_block - 1) * kBlockBytes;
  if (info.data_offset < section + 4) {
    return Status::Error(f + ": byte 16: the data section (block " +
                         std::to_string(data_block) +
                         ") starts before the parameter section ends");
  }
  const size_t word = info.float_storage ? 4 : 2;
  info.frame_bytes =
      (4 * info.points + info.analog_channels * info.analog_per_frame) * word;
  if (info.frame_bytes == 0) {
    return Status::Error(f + ": byte 2: the file has no points and no analog channels");
  }

  // Frames: the header's (16-bit) unless TRIAL:ACTUAL_*_FIELD (two 16-bit words, low
  // first) say more.
  size_t declared = last >= first ? last - first + 1 : 0;
  const Parameter* ts = info.Find("TRIAL", "ACTUAL_START_FIELD");
  const Parameter* te = info.Find("TRIAL", "ACTUAL_END_FIELD");
  if (ts != nullptr && te != nullptr && ts->numbers.size() >= 2 &&
      te->numbers.size() >= 2) {
    const auto word32 = [](const std::vector<double>& v) {
      const auto w = [](double x) {
        return static_cast<size_t>(x < 0 ? x + 65536 : x) & 0xffff;
      };
      return w(v[0]) | (w(v[1]) << 16);
    };
    const size_t s = word32(ts->numbers), e = word32(te->numbers);
    if (e >= s && e - s + 1 > declared) {
      first = s;
      declared = e - s + 1;
    }
  }
  info.first_frame = first;
  info.declared_frames = declared;
  const size_t available =
      size > info.data_offset ? (size - info.data_offset) / info.frame_bytes : 0;
  info.point_frames = std::min(declared, available);
  if (available < declared) {
    warnings_.push_back({f + ": the header declares " + std::to_string(declared) +
                         " frames, the data section holds " + std::to_string(available) +
                         " whole frames (the file ends at byte " + std::to_string(size) +
                         "); reading " + std::to_string(available)});
  }
  if (info.rows() < 2) {
    return Status::Error(f + ": byte " + std::to_string(info.data_offset) +
                         ": expected at least 2 frames in the data section, found " +
                         std::to_string(info.rows()));
  }

  // Labels, units, analog scaling.
  info.point_labels = ContinuedStrings("POINT", "LABELS", info.points);
  for (size_t k = 0; k < info.points; ++k) {
    if (k >= info.point_labels.size()) info.point_labels.push_back("");
    if (info.point_labels[k].empty())
      info.point_labels[k] = "point_" + std::to_string(k + 1);
  }
  const std::vector<std::string> units = ContinuedStrings("POINT", "UNITS", info.points);
  point_to_mm_.resize(info.points);
  for (size_t k = 0; k < info.points; ++k) {
    info.point_units.push_back(units.empty() ? "mm"
                                             : (k < units.size() ? units[k] : units[0]));
    if (info.point_units[k].empty()) info.point_units[k] = "mm";
    point_to_mm_[k] = PointUnitToMm(info.point_units[k]);
  }
  const size_t na = info.analog_channels;
  info.analog_labels = ContinuedStrings("ANALOG", "LABELS", na);
  for (size_t k = 0; k < na; ++k) {
    if (k >= info.analog_labels.size()) info.analog_labels.push_back("");
    if (info.analog_labels[k].empty())
      info.analog_labels[k] = "analog_" + std::to_string(k + 1);
  }
  std::vector<std::string> aunits = ContinuedStrings("ANALOG", "UNITS", na);
  const std::vector<double> scale = Continued("ANALOG", "SCALE", na, 1.0);
  const std::vector<double> offset = Continued("ANALOG", "OFFSET", na, 0.0);
  const double gen_scale = number("ANALOG", "GEN_SCALE", 1.0);
  if (!std::isfinite(gen_scale)) {
    return Status::Error(where("ANALOG", "GEN_SCALE") +
                         ": expected a finite scale, found " + Num(gen_scale));
  }
  for (size_t k = 0; k < na; ++k) {
    std::string unit = k < aunits.size() ? aunits[k] : (aunits.empty() ? "V" : "");
    const double to_v = AnalogUnitToV(unit);
    info.analog_units.push_back(unit);
    info.analog_is_voltage.push_back(to_v > 0.0 ? 1 : 0);
    if (!std::isfinite(scale[k])) {
      return Status::Error(where("ANALOG", "SCALE") + " element " +
                           std::to_string(k + 1) + ": expected a finite scale, found " +
                           Num(scale[k]));
    }
    info.analog_gain.push_back(scale[k] * gen_scale * (to_v > 0.0 ? to_v : 1.0));
    info.analog_offset.push_back(offset[k]);
  }
  if (const Parameter* fmt = info.Find("ANALOG", "FORMAT")) {
    analog_unsigned_ =
        !fmt->strings.empty() && Upper(Trim(fmt->strings[0])) == "UNSIGNED";
  }
  if (const Parameter* c = info.Find("MANUFACTURER", "COMPANY")) {
    if (!c->strings.empty()) info.manufacturer = c->strings[0];
  }
  if (const Parameter* s = info.Find("MANUFACTURER", "SOFTWARE")) {
    if (!s->strings.empty())
      info.manufacturer += (info.manufacturer.empty() ? "" : " ") + s->strings[0];
  }
  return Status::Ok();
}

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

StatusOr<C3dDescription> DescribeC3d(const std::string& path) {
  auto file = std::make_unique<FileSource>();
  SHCT_RETURN_IF_ERROR(file->Open(path));
  internal::C3dParser parser;
  parser.count_gaps = true;
  // Only `t` is kept: the point validity is counted on every frame (count_gaps), and
  // no analog channel is decoded (so a force-plate unit is never refused here).
  TrialReadOptions options;
  options.wanted_columns = {"t"};
  options.warn_ignored_columns = false;
  SHCT_RETURN_IF_ERROR(parser.Open(std::move(file), path, options));
  Trial chunk;
  for (;;) {
    StatusOr<size_t> n = parser.Next(65536, &chunk);
    if (!n.ok()) return n.status();
    if (*n == 0) break;
  }
  C3dDescription d;
  d.info = parser.info;
  d.warnings = parser.TakeWarnings();
  for (size_t k = 0; k < d.info.points; ++k) {
    C3dPointSummary p;
    p.label = d.info.point_labels[k];
    p.unit = d.info.point_units[k];
    p.gap_fraction = d.info.point_frames > 0
                         ? static_cast<double>(parser.invalid_frames[k]) /
                               static_cast<double>(d.info.point_frames)
                         : 0.0;
    d.points.push_back(p);
  }
  return d;
}

std::string FormatC3dDescription(const C3dDescription& d) {
  const C3dInfo& i = d.info;
  std::string s;
  char buf[512];
  std::snprintf(
      buf, sizeof buf, "  C3D %s%s, processor %s, %s storage (POINT:SCALE %s)\n",
      i.manufacturer.empty() ? "(no MANUFACTURER)" : "from ", i.manufacturer.c_str(),
      c3d::ProcessorName(i.processor),
      i.float_storage ? "32-bit float" : "16-bit integer", Num(i.point_scale).c_str());
  s += buf;
  std::snprintf(buf, sizeof buf,
                "  points %zu at %s Hz, %zu frames (first frame %zu, %zu declared); "
                "analog %zu channels at %s Hz (%zu per frame)\n",
                i.points, Num(i.point_rate_hz).c_str(), i.point_frames, i.first_frame,
                i.declared_frames, i.analog_channels,
                i.analog_channels ? Num(i.analog_rate_hz).c_str() : "-",
                i.analog_channels ? i.analog_per_frame : size_t{0});
  s += buf;
  for (const C3dPointSummary& p : d.points) {
    std::snprintf(buf, sizeof buf, "    point  %-32s %-3s gaps %5.1f %%\n",
                  p.label.c_str(), p.unit.c_str(), 100.0 * p.gap_fraction);
    s += buf;
  }
  for (size_t k = 0; k < i.analog_channels; ++k) {
    std::snprintf(buf, sizeof buf, "    analog %-32s %s%s\n", i.analog_labels[k].c_str(),
                  i.analog_units[k].empty() ? "(no unit)" : i.analog_units[k].c_str(),
                  i.analog_is_voltage[k] ? "" : "  (not a voltage: carried unchanged)");
    s += buf;
  }
  return s;
}

}  // namespace shct
