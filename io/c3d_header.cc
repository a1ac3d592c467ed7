// The header and the parameter section of a C3D file, read into C3dInfo; see
// io/c3d_parser.h and io/c3d_reader.h.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/format.h"
#include "io/c3d_parser.h"

namespace shct {
namespace {

using c3d::kBlockBytes;
using c3d::Parameter;
using c3d::Processor;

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

struct C3dParser::HeaderWords {
  float scale = 0.0f, rate = 0.0f;  // words 7–8, 11–12 (POINT:SCALE, RATE defaults)
  size_t analog_total = 0;          // word 3: analog samples per frame
  size_t first = 0, last = 0;       // words 4, 5: first and last frame
  size_t data_block = 0;            // word 9
  size_t spf = 0;                   // word 10: analog samples per frame and channel
};

double C3dParser::Number(const char* group, const char* name, double fallback) const {
  const Parameter* p = info.Find(group, name);
  return p != nullptr && !p->numbers.empty() ? p->numbers[0] : fallback;
}

std::string C3dParser::Where(const char* group, const char* name) const {
  return file_ + ": parameter " + std::string(group) + ":" + name;
}

Status C3dParser::ParseHeader() {
  uint8_t h[kBlockBytes];
  size_t section = 0;
  SHCT_RETURN_IF_ERROR(ReadParameters(h, &section));
  const Processor proc = info.processor;
  const auto u16 = [&](int word) { return c3d::GetUint16(h + 2 * (word - 1), proc); };
  HeaderWords w;
  w.scale = c3d::GetFloat(h + 12, proc);
  w.rate = c3d::GetFloat(h + 20, proc);
  info.points = u16(2);
  w.analog_total = u16(3);
  w.first = u16(4);
  w.last = u16(5);
  w.data_block = u16(9);
  w.spf = u16(10);
  SHCT_RETURN_IF_ERROR(ReadStorageAndRates(w));
  SHCT_RETURN_IF_ERROR(ReadFrames(w, section));
  return ReadLabelsAndScales();
}

// The header block (`header`, kBlockBytes) and the parameter section (every parameter
// into info, the processor type); `section` receives the section's byte offset.
Status C3dParser::ReadParameters(uint8_t* h, size_t* section_out) {
  const std::string& f = file_;
  const size_t size = source_->size();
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
  *section_out = section;
  return Status::Ok();
}

// Storage and scale, POINT:USED, the rates and the analog layout.
Status C3dParser::ReadStorageAndRates(HeaderWords w) {
  const std::string& f = file_;
  // Storage and scale: the header's sign decides the layout (it is what every reader
  // uses); POINT:SCALE, when present, gives the integer scale.
  info.float_storage = w.scale < 0.0f;
  info.point_scale = Number("POINT", "SCALE", w.scale);
  if (!std::isfinite(info.point_scale)) {
    return Status::Error(Where("POINT", "SCALE") + ": expected a finite scale, found " +
                         Num(info.point_scale));
  }
  int_point_scale_ = std::fabs(info.point_scale);
  if (!info.float_storage && info.points > 0 && !(int_point_scale_ > 0.0)) {
    return Status::Error(f +
                         ": byte 12: integer storage needs a non-zero point scale "
                         "(POINT:SCALE), found 0");
  }
  const double used = Number("POINT", "USED", static_cast<double>(info.points));
  if (static_cast<size_t>(used < 0 ? used + 65536 : used) != info.points) {
    warnings_.push_back({f + ": parameter POINT:USED says " + Num(used) +
                         " points, the header " + std::to_string(info.points) +
                         "; the header's count is read (it is the data's layout)"});
  }

  // Rates.
  info.point_rate_hz = Number("POINT", "RATE", w.rate);
  if (!(info.point_rate_hz > 0.0) || !std::isfinite(info.point_rate_hz)) {
    return Status::Error(Where("POINT", "RATE") +
                         ": expected a positive frame rate (Hz), found " +
                         Num(info.point_rate_hz));
  }
  // Analog layout: analog_total samples per frame = channels × spf.
  const size_t analog_total = w.analog_total;
  size_t spf = w.spf;
  double channels = Number("ANALOG", "USED", -1.0);
  if (channels < 0.0) {
    channels = spf > 0 ? static_cast<double>(analog_total / spf) : 0.0;
  }
  info.analog_channels = static_cast<size_t>(channels);
  if (analog_total == 0) {
    info.analog_channels = 0;
  } else {
    if (info.analog_channels == 0) {
      return Status::Error(Where("ANALOG", "USED") +
                           ": 0 channels, but the header holds " +
                           std::to_string(analog_total) + " analog samples per frame");
    }
    if (spf == 0) spf = analog_total / info.analog_channels;
    if (spf * info.analog_channels != analog_total) {
      return Status::Error(Where("ANALOG", "USED") + ": " +
                           std::to_string(info.analog_channels) +
                           " channels do not divide the header's " +
                           std::to_string(analog_total) + " analog samples per frame");
    }
    const double analog_rate = info.point_rate_hz * static_cast<double>(spf);
    const double declared = Number("ANALOG", "RATE", analog_rate);
    // The rate parameters are 32-bit floats: 1e-5 relative covers their rounding.
    if (!(std::fabs(declared - analog_rate) <= 1e-5 * analog_rate)) {
      return Status::Error(Where("ANALOG", "RATE") + ": " + Num(declared) +
                           " Hz is not " + std::to_string(spf) + " samples per frame × " +
                           Num(info.point_rate_hz) + " Hz");
    }
    info.analog_rate_hz = analog_rate;
  }
  info.analog_per_frame = info.analog_channels > 0 ? spf : 1;
  return Status::Ok();
}

// The data section (its first block, the frame size) and the frames it holds.
Status C3dParser::ReadFrames(HeaderWords w, size_t section) {
  const std::string& f = file_;
  const size_t size = source_->size();
  size_t data_block = w.data_block;
  size_t first = w.first;
  const size_t last = w.last;
  // Data section.
  if (data_block == 0) data_block = static_cast<size_t>(Number("POINT", "DATA_START", 0));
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

  return Status::Ok();
}

// Labels (empty ones named), point units, the analog channels' units, scales and
// offsets, the analog format, the manufacturer.
Status C3dParser::ReadLabelsAndScales() {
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
  const double gen_scale = Number("ANALOG", "GEN_SCALE", 1.0);
  if (!std::isfinite(gen_scale)) {
    return Status::Error(Where("ANALOG", "GEN_SCALE") +
                         ": expected a finite scale, found " + Num(gen_scale));
  }
  for (size_t k = 0; k < na; ++k) {
    std::string unit = k < aunits.size() ? aunits[k] : (aunits.empty() ? "V" : "");
    const double to_v = AnalogUnitToV(unit);
    info.analog_units.push_back(unit);
    info.analog_is_voltage.push_back(to_v > 0.0 ? 1 : 0);
    if (!std::isfinite(scale[k])) {
      return Status::Error(Where("ANALOG", "SCALE") + " element " +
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

}  // namespace internal
}  // namespace shct
