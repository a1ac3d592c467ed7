#pragma once
// Trial files in MATLAB .mat format (SPEC §5.1): one real numeric vector per column
// name (v5, v7 compressed, and v7.3/HDF5 when libmatio was built with HDF5), read with
// libmatio. The checks are those of the CSV reader (io/trial_reader.h): same columns,
// same gaps, same `t`, same warnings; since a .mat file has no lines, locations are
// "file: variable 'acc_3' element 17 (frame 16)" (element 1-based as in MATLAB, frame
// 0-based as in Trial::columns).
//
// Columns come in the file's order: the order of writing in v5/v7; in v7.3 (HDF5) the
// order of their names.
//
// Which variables are columns: real numeric vectors (double, single or integer, row or
// column) with more than one element. Other variables (structs, strings, matrices,
// scalars such as a sampling-rate `fs`) are skipped with a warning, unless they are
// named in required_columns or wanted_columns, which makes them an error.
//
// Example usage:
//   Warnings warnings;
//   StatusOr<Trial> trial = ReadTrialMat("so_motion.mat", TrialReadOptions(), &warnings);

#include <string>

#include "core/status.h"
#include "core/trial.h"
#include "io/trial_reader.h"

namespace shct {

// `warnings` may be null.
StatusOr<Trial> ReadTrialMat(const std::string& path,
                             const TrialReadOptions& options,
                             Warnings* warnings);

}  // namespace shct
