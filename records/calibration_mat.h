#pragma once
// Helmet calibration as a MATLAB v5 .mat file (SPEC §4 "Cluster A/G", §5.4): the structs
// of the original scripts, so their users load it unchanged (`load helmet.mat`, then
// A.S, A.Svers, A.Smod, A.pacc1, G.S, ...).
//
//   A  1×1 struct, N accelerometers, rows in the calibration's channel order:
//        S       N×3  rows Sᵢ nᵢᵀ        V/(mm/s²)
//        Svers   N×3  rows nᵢ (unit)      —
//        Smod    N×1  Sᵢ                  V/(mm/s²)
//        pacc1   N×3  rows rᵢ in {H}      mm
//        O       N×1  Oᵢ                  V
//        channel N×1  cell of char        'acc_1', ...   (SHCT extension)
//   G  1×1 struct, N_g gyroscopes: S, Svers, Smod (V/(rad/s)), O, channel likewise.
//   gravity_mm_s2  1×1 double, g₀ (mm/s²)                 (SHCT extension)
// A calibration without gyros (or accelerometers) gets 0×3 / 0×1 fields. Not exported
// (JSON only): std, session_offsets, covariance, provenance.
//
// Reading (ReadCalibrationMat) accepts the files written here and the original
// scripts' files: `channel` absent → acc_1..acc_N, gyro_1..gyro_N in row order; `O`
// absent → 0 (kinematics re-measure offsets anyway); `gravity_mm_s2` absent → 9810.
// Svers and Smod are used when present (S, if present too, must agree with Smod·Svers to
// 1e-6 relative), else they come from S (Smod = |row|, Svers = row/Smod). Shapes are
// strict (N×3 means N rows of 3), then the checks of the JSON reader apply (channel
// names, no duplicates, S > 0, unit axes within kCalibrationAxisTolerance, normalised).
// Errors name the file and the variable: "helmet.mat: A.pacc1: expected a 20×3 double
// matrix, found 3×20".

#include <string>

#include "core/calibration.h"
#include "core/status.h"
#include "io/atomic_file.h"

namespace shct {

// Writes atomically and durably (io/atomic_file.h: temporary beside `path`, fsynced,
// renamed when complete); refuses (writing nothing) a calibration that would not read
// back. Every matio call is checked (Mat_VarCreate, Mat_VarWrite, Mat_Close), and the
// temporary is then measured (io/mat_check.h) and read back: a short write (full disk,
// EFBIG) is an error "<path>: writing the .mat file failed (...); not written".
Status WriteCalibrationMat(const std::string& path, const Calibration& c);

// The same into `out` (already Open): writes, checks, Finishes (fsync, close) the
// temporary but does not rename it, for CommitTogether (save-cluster's JSON and .mat
// together or not at all). On error `out` is abandoned.
Status PrepareCalibrationMat(AtomicOutputFile* out, const Calibration& c);

StatusOr<Calibration> ReadCalibrationMat(const std::string& path);

}  // namespace shct
