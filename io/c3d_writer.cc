// C3D trial writer; see io/c3d_writer.h.
#include "io/c3d_writer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <utility>

#include "core/format.h"
#include "io/atomic_file.h"

namespace shct {
namespace {

using c3d::kBlockBytes;
using c3d::Processor;

// At most 255 elements per parameter (dimensions are bytes).
constexpr size_t kMaxPerParameter = 255;
// Integer storage spans ±kIntSpan counts for the largest |coordinate| (a little under
// 32767 so that a value rounded up still fits).
constexpr double kIntSpan = 32000.0;
// Float storage: POINT:SCALE only scales the residual word; 0.1 mm per count.
constexpr float kFloatPointScale = -0.1f;

std::string Num(double v) { return internal::FormatG(v, 6); }

class ParameterWriter {
 public:
  explicit ParameterWriter(Processor p) : proc_(p) {}

  void Group(int id, const std::string& name) {
    Name(name, -id);
    Offset(2 + 1);  // the offset field, then an empty description
    bytes_.push_back(0);
  }
  void Int16s(int group,
              const std::string& name,
              const std::vector<int>& dims,
              const std::vector<int>& values) {
    Record(group, name, 2, dims, [&](std::vector<uint8_t>* out) {
      for (int v : values) {
        uint8_t b[2];
        c3d::PutInt16(static_cast<int16_t>(v), proc_, b);
        out->insert(out->end(), b, b + 2);
      }
      return true;
    });
  }
  bool Floats(int group,
              const std::string& name,
              const std::vector<int>& dims,
              const std::vector<float>& values) {
    bool ok = true;
    Record(group, name, 4, dims, [&](std::vector<uint8_t>* out) {
      for (float v : values) {
        uint8_t b[4] = {0, 0, 0, 0};
        ok = ok && c3d::PutFloat(v, proc_, b);
        out->insert(out->end(), b, b + 4);
      }
      return true;
    });
    return ok;
  }
  void Chars(int group,
             const std::string& name,
             const std::vector<std::string>& strings,
             bool matrix) {
    size_t w = 1;
    for (const std::string& s : strings) w = std::max(w, s.size());
    std::vector<int> dims;
    if (matrix) {
      dims = {static_cast<int>(w), static_cast<int>(strings.size())};
    } else {
      w = strings.empty() ? 0 : strings[0].size();
      dims = {static_cast<int>(w)};
    }
    Record(group, name, -1, dims, [&](std::vector<uint8_t>* out) {
      for (const std::string& s : strings) {
        std::string padded = s;
        padded.resize(w, ' ');
        out->insert(out->end(), padded.begin(), padded.end());
        if (!matrix) break;
      }
      return true;
    });
  }
  // LABELS, LABELS2, …: at most 255 per parameter.
  void CharsContinued(int group,
                      const std::string& name,
                      const std::vector<std::string>& strings) {
    for (size_t k = 0, part = 1; k < strings.size() || part == 1;
         k += kMaxPerParameter, ++part) {
      const size_t end = std::min(strings.size(), k + kMaxPerParameter);
      Chars(group, part == 1 ? name : name + std::to_string(part),
            std::vector<std::string>(strings.begin() + k, strings.begin() + end), true);
      if (end == strings.size()) break;
    }
  }
  bool FloatsContinued(int group,
                       const std::string& name,
                       const std::vector<float>& values) {
    bool ok = true;
    for (size_t k = 0, part = 1; k < values.size() || part == 1;
         k += kMaxPerParameter, ++part) {
      const size_t end = std::min(values.size(), k + kMaxPerParameter);
      ok = Floats(group, part == 1 ? name : name + std::to_string(part),
                  {static_cast<int>(end - k)},
                  std::vector<float>(values.begin() + k, values.begin() + end)) &&
           ok;
      if (end == values.size()) break;
    }
    return ok;
  }
  void Int16sContinued(int group, const std::string& name, const std::vector<int>& v) {
    for (size_t k = 0, part = 1; k < v.size() || part == 1;
         k += kMaxPerParameter, ++part) {
      const size_t end = std::min(v.size(), k + kMaxPerParameter);
      Int16s(group, part == 1 ? name : name + std::to_string(part),
             {static_cast<int>(end - k)},
             std::vector<int>(v.begin() + k, v.begin() + end));
      if (end == v.size()) break;
    }
  }

  // The section: 4-byte header, records, a zero terminator, padded to whole blocks.
  std::vector<uint8_t> Section() const {
    std::vector<uint8_t> s = {
        1, c3d::kKey, 0,
        static_cast<uint8_t>(c3d::kProcessorBase + static_cast<int>(proc_))};
    s.insert(s.end(), bytes_.begin(), bytes_.end());
    s.push_back(0);
    s.push_back(0);
    const size_t blocks = (s.size() + kBlockBytes - 1) / kBlockBytes;
    s.resize(blocks * kBlockBytes, 0);
    s[2] = static_cast<uint8_t>(blocks);
    return s;
  }

 private:
  void Name(const std::string& name, int id) {
    bytes_.push_back(static_cast<uint8_t>(static_cast<int8_t>(name.size())));
    bytes_.push_back(static_cast<uint8_t>(static_cast<int8_t>(id)));
    bytes_.insert(bytes_.end(), name.begin(), name.end());
  }
  void Offset(size_t next) {
    uint8_t b[2];
    c3d::PutInt16(static_cast<int16_t>(next), proc_, b);
    bytes_.insert(bytes_.end(), b, b + 2);
  }
  template <typename Fill>
  void Record(int group,
              const std::string& name,
              int type,
              const std::vector<int>& dims,
              Fill fill) {
    std::vector<uint8_t> body;
    body.push_back(static_cast<uint8_t>(static_cast<int8_t>(type)));
    body.push_back(static_cast<uint8_t>(dims.size()));
    for (int d : dims) body.push_back(static_cast<uint8_t>(d));
    fill(&body);
    body.push_back(0);  // no description
    Name(name, group);
    Offset(2 + body.size());
    bytes_.insert(bytes_.end(), body.begin(), body.end());
  }

  Processor proc_;
  std::vector<uint8_t> bytes_;
};

// What goes where: the trial's markers as points (x, y, z columns), every other column
// but t as an analog channel, k analog samples per point frame.
struct C3dLayout {
  std::vector<std::string> markers;
  std::vector<std::array<int, 3>> point_cols;
  std::vector<int> analog_cols;
  std::vector<std::string> analog_labels;
  size_t np = 0, na = 0;
  size_t kk = 1;  // analog samples per point frame (1 without analog channels)
  size_t rows = 0, frames = 0;
  double point_rate = 0.0;
};

StatusOr<C3dLayout> PlanC3dLayout(const Trial& trial,
                                  const C3dWriteOptions& o,
                                  const std::function<Status(const std::string&)>& fail) {
  const size_t k = o.analog_per_frame;
  if (k == 0) return fail("analog_per_frame must be ≥ 1");
  if (!(o.analog_scale_v > 0.0)) return fail("analog_scale_v must be > 0");
  const int ti = trial.ColumnIndex("t");
  if (ti < 0) return fail("no column 't'");
  if (!(trial.sample_rate_hz > 0.0)) return fail("the trial has no sample rate");
  C3dLayout l;
  l.markers = trial.MarkerNames();
  std::vector<char> is_point(trial.names.size(), 0);
  for (const std::string& m : l.markers) {
    std::array<int, 3> c = {trial.ColumnIndex(m + "_x"), trial.ColumnIndex(m + "_y"),
                            trial.ColumnIndex(m + "_z")};
    for (int i : c) is_point[i] = 1;
    l.point_cols.push_back(c);
    if (m.size() > 255) return fail("marker label longer than 255 characters");
  }
  for (size_t c = 0; c < trial.names.size(); ++c) {
    if (static_cast<int>(c) == ti || is_point[c]) continue;
    if (trial.names[c].size() > 255)
      return fail("column label longer than 255 characters");
    l.analog_cols.push_back(static_cast<int>(c));
    l.analog_labels.push_back(trial.names[c]);
  }
  l.np = l.markers.size();
  l.na = l.analog_cols.size();
  l.kk = l.na > 0 ? k : 1;
  if (l.np > 65535 || l.na * l.kk > 65535)
    return fail("too many points or analog channels");
  l.rows = trial.frames();
  if (l.rows % l.kk != 0) {
    return fail(std::to_string(l.rows) +
                " frames are not a whole number of point frames of " +
                std::to_string(l.kk) + " analog samples");
  }
  l.frames = l.rows / l.kk;
  if (l.frames < 1) return fail("no frames");
  l.point_rate = trial.sample_rate_hz / static_cast<double>(l.kk);
  return l;
}

// The point scale as stored (a float): integer storage's from the data unless given.
float StoredPointScale(const Trial& trial, const C3dLayout& l, const C3dWriteOptions& o) {
  double scale_mm = o.point_scale_mm;
  if (!o.float_storage && !(scale_mm > 0.0)) {
    double max_abs = 0.0;
    for (const auto& c : l.point_cols)
      for (int i : c)
        for (size_t f = 0; f < l.rows; f += l.kk) {
          const double v = trial.columns[i][f];
          if (std::isfinite(v)) max_abs = std::max(max_abs, std::fabs(v));
        }
    scale_mm = max_abs > 0.0 ? max_abs / kIntSpan : 1.0;
  }
  // The scale is stored as a float: quantise with the stored value.
  return o.float_storage ? kFloatPointScale : static_cast<float>(scale_mm);
}

// The parameter section with POINT:DATA_START = `data_block`; false when a scale or a
// rate cannot be stored as the processor's float.
std::pair<bool, std::vector<uint8_t>> ParameterSection(const C3dLayout& l,
                                                       const C3dWriteOptions& o,
                                                       double sample_rate_hz,
                                                       float point_scale,
                                                       float analog_scale,
                                                       size_t data_block) {
  const size_t np = l.np, na = l.na, frames = l.frames;
  bool floats_ok = true;
  ParameterWriter pw(o.processor);
  pw.Group(1, "POINT");
  pw.Group(2, "ANALOG");
  pw.Group(3, "TRIAL");
  pw.Group(4, "MANUFACTURER");
  pw.Int16s(1, "USED", {}, {static_cast<int>(np)});
  floats_ok = pw.Floats(1, "SCALE", {}, {point_scale});
  floats_ok = pw.Floats(1, "RATE", {}, {static_cast<float>(l.point_rate)}) && floats_ok;
  pw.Int16s(1, "FRAMES", {}, {static_cast<int>(std::min<size_t>(frames, 65535))});
  pw.Int16s(1, "DATA_START", {}, {static_cast<int>(data_block)});
  pw.Chars(1, "UNITS", {"mm"}, false);
  pw.CharsContinued(1, "LABELS", l.markers);
  pw.Int16s(2, "USED", {}, {static_cast<int>(na)});
  floats_ok = pw.Floats(2, "RATE", {}, {static_cast<float>(sample_rate_hz)}) && floats_ok;
  floats_ok = pw.Floats(2, "GEN_SCALE", {}, {1.0f}) && floats_ok;
  if (na > 0) {
    pw.CharsContinued(2, "LABELS", l.analog_labels);
    pw.CharsContinued(2, "UNITS", std::vector<std::string>(na, "V"));
    floats_ok =
        pw.FloatsContinued(
            2, "SCALE", std::vector<float>(na, o.float_storage ? 1.0f : analog_scale)) &&
        floats_ok;
    pw.Int16sContinued(2, "OFFSET", std::vector<int>(na, o.float_storage ? 0 : -32768));
    pw.Chars(2, "FORMAT", {"SIGNED"}, false);
  }
  pw.Int16s(3, "ACTUAL_START_FIELD", {2}, {1, 0});
  pw.Int16s(3, "ACTUAL_END_FIELD", {2},
            {static_cast<int>(static_cast<int16_t>(frames & 0xffff)),
             static_cast<int>(static_cast<int16_t>((frames >> 16) & 0xffff))});
  pw.Chars(4, "COMPANY", {o.manufacturer}, false);
  pw.Chars(4, "SOFTWARE", {"shct"}, false);
  return std::make_pair(floats_ok, pw.Section());
}

// The data section appended to `out`: per point frame the points (x, y, z, residual
// word; an invalid point is zeros with a negative residual) then kk analog samples.
Status AppendFrames(const Trial& trial,
                    const C3dLayout& l,
                    const C3dWriteOptions& o,
                    float point_scale,
                    float analog_scale,
                    const std::function<Status(const std::string&)>& fail,
                    std::string* out) {
  const Processor proc = o.processor;
  const size_t np = l.np, na = l.na, kk = l.kk;
  const size_t word = o.float_storage ? 4 : 2;
  const size_t frame_bytes = (4 * np + na * kk) * word;
  const size_t data_start = out->size();
  out->resize(data_start + l.frames * frame_bytes, '\0');
  const auto put = [&](uint8_t* p, double v) {
    if (o.float_storage) return c3d::PutFloat(static_cast<float>(v), proc, p);
    c3d::PutInt16(static_cast<int16_t>(v), proc, p);
    return true;
  };
  for (size_t f = 0; f < l.frames; ++f) {
    uint8_t* p = reinterpret_cast<uint8_t*>(out->data()) + data_start + f * frame_bytes;
    const size_t row = f * kk;
    for (size_t i = 0; i < np; ++i) {
      double xyz[3];
      bool valid = true;
      for (int c = 0; c < 3; ++c) {
        xyz[c] = trial.columns[l.point_cols[i][c]][row];
        valid = valid && std::isfinite(xyz[c]);
      }
      uint8_t* q = p + 4 * i * word;
      for (int c = 0; c < 3; ++c) {
        double v = valid ? xyz[c] : 0.0;
        if (!o.float_storage) {
          v = std::round(v / point_scale);
          if (!(std::fabs(v) <= 32767.0)) {
            return fail("marker " + l.markers[i] + " frame " + std::to_string(row) +
                        ": " + Num(xyz[c]) + " mm is beyond the 16-bit range at " +
                        Num(point_scale) + " mm per count");
          }
        }
        if (!put(q + c * word, v)) {
          return fail("marker " + l.markers[i] + " frame " + std::to_string(row) + ": " +
                      Num(v) + " cannot be stored as a DEC float");
        }
      }
      put(q + 3 * word, valid ? 0.0 : -1.0);  // residual word: negative = invalid
    }
    uint8_t* a = p + 4 * np * word;
    for (size_t s = 0; s < kk && na > 0; ++s) {
      for (size_t c = 0; c < na; ++c) {
        const double v = trial.columns[l.analog_cols[c]][row + s];
        const std::string& label = l.analog_labels[c];
        if (!std::isfinite(v)) {
          return fail("column '" + label + "' frame " + std::to_string(row + s) +
                      ": expected a finite value, found " + Num(v));
        }
        double stored = v;
        if (!o.float_storage) {
          stored = std::round(v / analog_scale) - 32768.0;
          if (!(stored >= -32768.0 && stored <= 32767.0)) {
            return fail("column '" + label + "' frame " + std::to_string(row + s) + ": " +
                        Num(v) + " V is outside the 16-bit range [0, " +
                        Num(65536.0 * analog_scale) + ") V");
          }
        }
        if (!put(a + (s * na + c) * word, stored)) {
          return fail("column '" + label + "' frame " + std::to_string(row + s) + ": " +
                      Num(v) + " cannot be stored as a DEC float");
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<std::string> EncodeTrialC3d(const Trial& trial,
                                     const C3dWriteOptions& o,
                                     const std::string& name) {
  const std::function<Status(const std::string&)> fail =
      [&name](const std::string& what) {
        return Status::Error(name + ": not written as C3D: " + what);
      };
  StatusOr<C3dLayout> layout = PlanC3dLayout(trial, o, fail);
  if (!layout.ok()) return layout.status();
  const C3dLayout& l = *layout;
  const Processor proc = o.processor;
  const float point_scale = StoredPointScale(trial, l, o);
  const float analog_scale = static_cast<float>(o.analog_scale_v);

  // Parameters. POINT:DATA_START depends on the section's size, which does not
  // depend on its value: build once to learn the size, then with the value.
  const auto build = [&](size_t data_block) {
    return ParameterSection(l, o, trial.sample_rate_hz, point_scale, analog_scale,
                            data_block);
  };
  const size_t data_block = 2 + build(0).second.size() / kBlockBytes;  // 1-based
  const auto [floats_ok, section] = build(data_block);
  if (!floats_ok) {
    return fail(std::string("a scale or rate cannot be stored as a ") +
                c3d::ProcessorName(proc) + " float");
  }

  const size_t np = l.np, na = l.na, kk = l.kk, frames = l.frames;
  std::string out(kBlockBytes, '\0');
  uint8_t* h = reinterpret_cast<uint8_t*>(out.data());
  h[0] = 2;
  h[1] = c3d::kKey;
  c3d::PutUint16(static_cast<uint16_t>(np), proc, h + 2);
  c3d::PutUint16(static_cast<uint16_t>(na * kk), proc, h + 4);
  c3d::PutUint16(1, proc, h + 6);
  c3d::PutUint16(static_cast<uint16_t>(std::min<size_t>(frames, 65535)), proc, h + 8);
  c3d::PutFloat(point_scale, proc, h + 12);
  c3d::PutUint16(static_cast<uint16_t>(data_block), proc, h + 16);
  c3d::PutUint16(static_cast<uint16_t>(na > 0 ? kk : 0), proc, h + 18);
  c3d::PutFloat(static_cast<float>(l.point_rate), proc, h + 20);
  out.append(reinterpret_cast<const char*>(section.data()), section.size());
  SHCT_RETURN_IF_ERROR(AppendFrames(trial, l, o, point_scale, analog_scale, fail, &out));
  return out;
}

Status WriteTrialC3d(const std::string& path,
                     const Trial& trial,
                     const C3dWriteOptions& options) {
  StatusOr<std::string> bytes = EncodeTrialC3d(trial, options, path);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomically(path, *bytes);
}

}  // namespace shct
