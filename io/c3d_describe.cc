// DescribeC3d, FormatC3dDescription: what `shct inspect` shows of a C3D file; see
// io/c3d_reader.h.
#include <cstdio>

#include "core/format.h"
#include "io/c3d_parser.h"

namespace shct {
namespace {

std::string Num(double v) { return internal::FormatG(v, 6); }

}  // namespace

StatusOr<C3dDescription> DescribeC3d(const std::string& path) {
  StatusOr<std::unique_ptr<internal::ByteSource>> file = internal::OpenC3dFile(path);
  if (!file.ok()) return file.status();
  internal::C3dParser parser;
  parser.count_gaps = true;
  // Only `t` is kept: the point validity is counted on every frame (count_gaps), and
  // no analog channel is decoded (so a force-plate unit is never refused here).
  TrialReadOptions options;
  options.wanted_columns = {"t"};
  options.warn_ignored_columns = false;
  SHCT_RETURN_IF_ERROR(parser.Open(std::move(*file), path, options));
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
