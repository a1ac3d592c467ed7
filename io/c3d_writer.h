#pragma once
// Writing a trial as C3D (the simulator's `simulate --c3d`, and the tests of the
// reader's processor types and storage formats); the format as io/c3d_format.h.
//
// The trial is a table at the analog rate (Trial::sample_rate_hz), as the reader
// returns one (io/c3d_reader.h):
//   - markers (`<M>_x|_y|_z` triples) become points labelled M, sampled at rows
//     0, k, 2k, … (k = analog_per_frame): the point rate is the table's rate / k; a
//     marker with any NaN coordinate at a point row is written invalid (residual word
//     −1, coordinates 0);
//   - every other column but `t` becomes an analog channel labelled with its name, in
//     V, one sample per row (k per point frame); it must be finite;
//   - the table must hold a whole number of point frames (rows a multiple of k).
// Storage:
//   - float: points and analog samples as 32-bit floats (POINT:SCALE −0.1, the
//     residual word's scale; ANALOG:SCALE 1, OFFSET 0);
//   - integer: points as round(x / s) with s = point_scale_mm (default: the largest
//     |coordinate| / 32000, so ±32000 counts span the data); analog samples as
//     round(v / q) − 32768 with q = analog_scale_v and ANALOG:OFFSET −32768, so counts
//     0 … 65535 span [0, 65536·q) — by default q = 5 V / 2¹⁶, exactly the step of a
//     16-bit ADC over 0–5 V, so such samples are stored exactly. A value outside the
//     16-bit range is refused, naming the column and frame.
// Labels longer than 255 characters are refused; more than 255 points or analog
// channels are written with LABELS2, LABELS3… (and SCALE2/OFFSET2/UNITS2…)
// continuations. More than 65,535 point frames go in TRIAL:ACTUAL_END_FIELD (32-bit).
// Written atomically (nothing on failure).

#include <cstddef>
#include <string>

#include "core/status.h"
#include "core/trial.h"
#include "io/c3d_format.h"

namespace shct {

struct C3dWriteOptions {
  c3d::Processor processor = c3d::Processor::kIntel;
  bool float_storage = true;
  size_t analog_per_frame = 1;  // analog samples per point frame (k ≥ 1)
  double point_scale_mm = 0.0;  // integer storage: mm per count; 0 = from the data
  double analog_scale_v = 5.0 / 65536.0;  // integer storage: V per count (> 0)
  std::string manufacturer = "SHCT";      // MANUFACTURER:COMPANY
};

// The file's bytes (for tests and the fuzzer's seeds).
StatusOr<std::string> EncodeTrialC3d(const Trial& trial,
                                     const C3dWriteOptions& options,
                                     const std::string& name = "trial");
Status WriteTrialC3d(const std::string& path,
                     const Trial& trial,
                     const C3dWriteOptions& options);

}  // namespace shct
