#pragma once
// A trial in memory (SPEC §5.1): named columns of doubles, one value per frame.
// Column names follow the contract: `t` (s), `acc_N` (V), `gyro_N` (V), `enc_N` (deg),
// `<MARKER>_x|_y|_z` (mm, NaN = marker gap). Storage is column-major: columns[k][frame].

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

namespace shct {

enum class ColumnClass { kTime, kAccelerometer, kGyroscope, kEncoder, kMarker, kOther };

// By name alone: "t", "acc_<digits>", "gyro_<digits>", "enc_<digits>", "<M>_x|_y|_z".
ColumnClass ClassifyColumn(const std::string& name);
// Only marker coordinates may hold gaps (empty field or NaN); every other column must
// be finite.
inline bool ColumnMayHaveGaps(ColumnClass c) { return c == ColumnClass::kMarker; }

// How `t` was sampled (SPEC §5.1, "uniform sampling"). The samples were taken uniformly
// and possibly stamped unevenly by a host: t_k = t0 + k·T + e_k, with a bounded
// stamping jitter e_k. The readers fit the grid t0 + k·T by least squares of t on the
// frame index k and read the trial at the nominal rate 1/T; `t` itself is kept as
// recorded. All zero for a trial that was not read from a file.
struct TrialTiming {
  double nominal_rate_hz = 0.0;     // 1 / nominal_interval_s
  double nominal_interval_s = 0.0;  // T, the slope of the fit of t on k (all frames)
  double jitter_rms_s = 0.0;        // rms of the residuals e_k of that fit
  // The largest |deviation| of a timestamp from the grid predicted by the frames
  // before it: the quantity TrialReadOptions::max_time_jitter bounds (io/trial_reader.h).
  double jitter_max_s = 0.0;
  double interval_min_s = 0.0, interval_max_s = 0.0;  // of t_k − t_{k−1}
};

// Default of TrialReadOptions::max_time_jitter and of `--max_time_jitter`: the largest
// deviation of a timestamp from the uniform grid, as a fraction of the interval T.
// Physics: at half an interval a sample's index becomes ambiguous (it is as close to
// the neighbouring grid point), and one lost sample moves every later timestamp by a
// full interval. A quarter of an interval keeps a factor 2 from both ambiguity and
// loss while accepting real host stamping: the Xsens recording of tests/data/xsens/
// (100 Hz, intervals 9.0–10.4 ms) deviates by at most 5.4 % of an interval.
inline constexpr double kDefaultMaxTimeJitter = 0.25;

struct Trial {
  std::string path;                          // file it was read from (for messages)
  std::vector<std::string> names;            // column names kept, in file order
  std::vector<std::vector<double>> columns;  // columns[k][frame], same order as names
  double sample_rate_hz = 0.0;               // = timing.nominal_rate_hz (Hz)
  TrialTiming timing;                        // derived from `t` by the reader

  size_t frames() const { return columns.empty() ? 0 : columns.front().size(); }
  int ColumnIndex(const std::string& name) const;  // -1 when absent
  bool Has(const std::string& name) const { return ColumnIndex(name) >= 0; }
  // The column `name`; CHECK-fails if absent (check Has() or validate first).
  const std::vector<double>& Column(const std::string& name) const;
  std::vector<double>& MutableColumn(const std::string& name);
  // Adds (or replaces) a column; its length must match frames() unless the trial is
  // empty.
  void SetColumn(const std::string& name, std::vector<double> values);

  // Markers: `<name>_x`, `<name>_y`, `<name>_z` all present.
  bool HasMarker(const std::string& name) const;
  // Marker position in {0} (mm) at `frame`; NaN components when occluded.
  Eigen::Vector3d Marker(const std::string& name, size_t frame) const;
  // Marker names present (from the `_x|_y|_z` triples), in file order.
  std::vector<std::string> MarkerNames() const;
};

}  // namespace shct
