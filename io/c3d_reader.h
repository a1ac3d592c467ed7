#pragma once
// Motion-capture trials in C3D (SPEC §5.1), read directly: header, parameter section
// (every group and parameter, any type and dimension, LABELS2/LABELS3… continuations,
// locked parameters), data in 16-bit integer or 32-bit float storage, processor types
// Intel, DEC (VAX floats converted) and MIPS (big-endian). See io/c3d_format.h for the
// layout.
//
// The table (one Trial per file):
//   - rows at the analog rate when the file has analog channels (the accelerometers'
//     rate: point rate × ANALOG samples per frame), else at the point rate; analog
//     samples are never resampled;
//   - t = row / rate, so t = 0 at the file's first frame (its number, e.g. 705 in a
//     cropped Qualisys file, is in C3dInfo::first_frame, not in t);
//   - markers: point LABEL gives LABEL_x, LABEL_y, LABEL_z in mm (POINT:UNITS m, cm,
//     mm; integer storage scaled by POINT:SCALE). At each point frame the value is the
//     file's exactly; between point frames f and f+1 (the analog samples s = 1 … k−1
//     of frame f) it is the linear interpolation (1 − s/k)·p_f + (s/k)·p_{f+1} — the
//     point rate is far above the bandwidth of head motion, so linear is ample. A point
//     whose residual word is negative is invalid (occluded): a gap (NaN) at its frame,
//     and every interpolated row touching it is a gap too (gaps stay gaps, never
//     bridged). The rows after the last point frame have no next frame: gaps;
//   - analog channels keep their label, in V: (raw − ANALOG:OFFSET)·ANALOG:SCALE·
//     ANALOG:GEN_SCALE (per channel, SCALE2/OFFSET2/UNITS2… continued), then ANALOG:
//     UNITS V, mV or uV → V. A channel in another unit (a force plate's N, N·mm) is
//     carried unchanged (its unit is in C3dInfo) and refused only if it is read as a
//     sensor channel (acc_N / gyro_N, e.g. through a name mapping). Files without
//     ANALOG:UNITS are taken to be in V (the ADC's own unit);
//   - labels verbatim, trailing blanks trimmed (Vicon's subject prefix stays:
//     `boite:gauche_ext_x`); a missing or empty label becomes point_<k> / analog_<k>
//     (1-based). TrialReadOptions::column_labels maps the project's names to them.
// Column order: t, the points (x, y, z each), the analog channels, in file order.
//
// Frames: the header's first and last frame (or TRIAL:ACTUAL_START_FIELD /
// ACTUAL_END_FIELD, 32-bit, for longer trials). A data section holding fewer whole
// frames than declared (a truncated file) is read up to its last whole frame, with a
// warning; fewer than 2 rows is an error.
//
// Errors are one line naming the file and the byte offset or the parameter, e.g.
//   "x.c3d: byte 1: expected the C3D key 0x50, found 0x00"
//   "x.c3d: parameter ANALOG:UNITS element 3: channel 'FP1_FZ' read as acc_3 is in 'N',
//    expected V, mV or uV (a sensor channel)".
// Warnings as the CSV reader's (saturation, long marker gaps, ignored columns), plus a
// truncated data section.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "io/c3d_format.h"
#include "io/trial_reader.h"

namespace shct {

// What a C3D file holds (header + parameters), before its data.
struct C3dInfo {
  std::string path;
  c3d::Processor processor = c3d::Processor::kIntel;
  bool float_storage = false;
  double point_scale = 0.0;  // POINT:SCALE (negative: float storage)
  size_t points = 0;
  size_t analog_channels = 0;
  size_t analog_per_frame = 1;  // analog samples per point frame, per channel (≥ 1)
  size_t first_frame = 1;       // the file's first frame number (1-based, header)
  size_t declared_frames = 0;   // point frames the header/parameters declare
  size_t point_frames = 0;      // point frames in the data section (≤ declared)
  double point_rate_hz = 0.0;
  double analog_rate_hz = 0.0;  // point_rate_hz × analog_per_frame; 0 without analog
  size_t data_offset = 0;       // byte offset of the data section
  size_t frame_bytes = 0;       // bytes per point frame
  std::vector<std::string> point_labels, point_units;    // per point
  std::vector<std::string> analog_labels, analog_units;  // per analog channel
  std::vector<double> analog_gain, analog_offset;  // V = (raw − offset)·gain (gain in V)
  std::vector<char> analog_is_voltage;             // unit converted to V
  std::string manufacturer;  // MANUFACTURER:COMPANY and SOFTWARE, if present
  std::vector<c3d::Parameter> parameters;  // every parameter, file order

  // Rows of the table (point_frames × analog_per_frame) and its rate.
  size_t rows() const { return point_frames * analog_per_frame; }
  double rate_hz() const { return analog_channels > 0 ? analog_rate_hz : point_rate_hz; }
  // The parameter GROUP:NAME (case-insensitive), or null.
  const c3d::Parameter* Find(const std::string& group, const std::string& name) const;
};

// Whether these first bytes of a file (at least 512, and the 4 bytes of the parameter
// section header if `size` reaches them) carry the C3D signature: key 0x50 in the
// header's second byte, a parameter block ≥ 2 in its first, and a processor type
// 84–86 in the parameter section's fourth byte (its second byte, also meant to be
// 0x50, is 0 in Qualisys' and Optotrak's files).
bool HasC3dSignature(const uint8_t* bytes, size_t size);
// The byte offset of the parameter section that the header's first byte points at.
inline size_t C3dParameterOffset(const uint8_t* bytes) {
  return bytes[0] >= 1 ? (static_cast<size_t>(bytes[0]) - 1) * c3d::kBlockBytes : 0;
}

namespace internal {
class C3dParser;
}  // namespace internal

// Streaming, as TrialCsvStream: memory independent of the file's length (one read
// buffer of ~1 MB, the caller's chunk and one point frame of look-ahead).
class C3dTrialStream {
 public:
  static StatusOr<std::unique_ptr<C3dTrialStream>> Open(const std::string& path,
                                                        const TrialReadOptions& options);
  // The same on bytes in memory (tests, the fuzzer); `name` is used in messages.
  static StatusOr<std::unique_ptr<C3dTrialStream>> OpenBytes(
      std::string_view bytes, const std::string& name, const TrialReadOptions& options);
  ~C3dTrialStream();
  C3dTrialStream(const C3dTrialStream&) = delete;
  C3dTrialStream& operator=(const C3dTrialStream&) = delete;

  const C3dInfo& info() const;
  const std::vector<std::string>& names() const;  // kept columns, table order
  double sample_rate_hz() const;
  // As TrialCsvStream::Next: up to max_frames (> 0) rows into `chunk`; 0 at the end.
  StatusOr<size_t> Next(size_t max_frames, Trial* chunk);
  Warnings TakeWarnings();
  size_t EstimatedFrames() const;  // exact: info().rows()

 private:
  C3dTrialStream();
  std::unique_ptr<internal::C3dParser> parser_;
};

// The whole file into a Trial. `warnings` may be null.
StatusOr<Trial> ReadTrialC3d(const std::string& path,
                             const TrialReadOptions& options,
                             Warnings* warnings);
// Same on bytes in memory.
StatusOr<Trial> ParseTrialC3d(std::string_view bytes,
                              const std::string& name,
                              const TrialReadOptions& options,
                              Warnings* warnings);

// `shct inspect --trial=X.c3d`: the file's description.
struct C3dPointSummary {
  std::string label, unit;
  double gap_fraction = 0.0;  // invalid point frames / point frames
};
struct C3dDescription {
  C3dInfo info;
  std::vector<C3dPointSummary> points;
  Warnings warnings;
};
StatusOr<C3dDescription> DescribeC3d(const std::string& path);
// Lines for stdout: vendor, processor and storage, rates, frames, every point with its
// gap fraction (%), every analog channel with its unit.
std::string FormatC3dDescription(const C3dDescription& d);

}  // namespace shct
