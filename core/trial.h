#pragma once
// A trial in memory (SPEC §5.1): named columns of doubles, one value per frame.
// Column names follow the contract: `t` (s), `acc_N` (V), `gyro_N` (V), `enc_N` (deg),
// `<MARKER>_x|_y|_z` (mm, NaN = marker gap). Storage is column-major: columns[k][frame].

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace shct {

enum class ColumnClass { kTime, kAccelerometer, kGyroscope, kEncoder, kMarker, kOther };

// By name alone: "t", "acc_<digits>", "gyro_<digits>", "enc_<digits>", "<M>_x|_y|_z".
ColumnClass ClassifyColumn(const std::string& name);
// Only marker coordinates may hold gaps (empty field or NaN); every other column must
// be finite.
inline bool ColumnMayHaveGaps(ColumnClass c) { return c == ColumnClass::kMarker; }

struct Trial {
  std::string path;                           // file it was read from (for messages)
  std::vector<std::string> names;             // column names kept, in file order
  std::vector<std::vector<double>> columns;   // columns[k][frame], same order as names
  double sample_rate_hz = 0.0;                // derived from `t` (uniform sampling)

  size_t frames() const { return columns.empty() ? 0 : columns.front().size(); }
  int ColumnIndex(const std::string& name) const;  // -1 when absent
  bool Has(const std::string& name) const { return ColumnIndex(name) >= 0; }
  // The column `name`; CHECK-fails if absent (check Has() or validate first).
  const std::vector<double>& Column(const std::string& name) const;
  std::vector<double>& MutableColumn(const std::string& name);
  // Adds (or replaces) a column; its length must match frames() unless the trial is empty.
  void SetColumn(const std::string& name, std::vector<double> values);

  // Markers: `<name>_x`, `<name>_y`, `<name>_z` all present.
  bool HasMarker(const std::string& name) const;
  // Marker position in {0} (mm) at `frame`; NaN components when occluded.
  Eigen::Vector3d Marker(const std::string& name, size_t frame) const;
  // Marker names present (from the `_x|_y|_z` triples), in file order.
  std::vector<std::string> MarkerNames() const;
};

}  // namespace shct
