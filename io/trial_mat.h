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
// Streamed (MatTrialStream, issue 19 "Speed"): a v5 file whose kept columns are all
// uncompressed doubles (what Octave's and MATLAB's `save -v6`, and seed_octave_benchmark,
// write) is read chunk by chunk, each column's slab of the chunk read straight from the
// file into the chunk (no parse, memory bounded by the chunk), and checked chunk by
// chunk as the CSV stream is (io/trial_csv.h TrialCsvStream): the same checks, the same
// trial, the same warnings as ReadTrialMat. One difference: where a file holds several
// faults, the one reported is the first in frame order (a frame's values before its t,
// the columns in the file's order), as the CSV reader would, where ReadTrialMat checks
// every value of every column before the time axis. Any other .mat file (v7
// compressed: matio re-inflates a variable from its start for each slab; v7.3; other
// numeric classes) is not streamed: OpenTrialSource then holds it whole (ReadTrialMat).
//
// Example usage:
//   Warnings warnings;
//   StatusOr<Trial> trial = ReadTrialMat("so_motion.mat", TrialReadOptions(), &warnings);
//
//   StatusOr<std::unique_ptr<MatTrialStream>> s = MatTrialStream::Open(path, options);
//   if (!s.ok()) return s.status();
//   if (*s == nullptr) { ... not streamable: ReadTrialMat ... }
//   Trial chunk;
//   while (true) {
//     StatusOr<size_t> n = (*s)->Next(8192, &chunk);
//     if (!n.ok()) return n.status();
//     if (*n == 0) break;
//     Process(chunk);                        // chunk.columns[k][0 .. *n)
//   }

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "io/trial_reader.h"

namespace shct {

// `warnings` may be null.
StatusOr<Trial> ReadTrialMat(const std::string& path,
                             const TrialReadOptions& options,
                             Warnings* warnings);

// A .mat trial read chunk by chunk (above); the interface of TrialCsvStream.
class MatTrialStream {
 public:
  // Opens the file, lists its variables, checks the kept columns' lengths and reads
  // and checks the first frames (to know the sample rate), with ReadTrialMat's errors.
  // Null (and no error) when the file is not one this stream reads (above).
  static StatusOr<std::unique_ptr<MatTrialStream>> Open(const std::string& path,
                                                        const TrialReadOptions& options);
  ~MatTrialStream();
  MatTrialStream(const MatTrialStream&) = delete;
  MatTrialStream& operator=(const MatTrialStream&) = delete;

  const std::vector<std::string>& names() const;  // kept columns, file order
  // 1 / nominal interval of the frames read so far (from the first 65 after Open, as
  // TrialCsvStream; the trial's, as ReadTrialMat gives it, once Next() returned 0).
  double sample_rate_hz() const;
  // The timing summary of the frames read so far (final once Next() returned 0).
  TrialTiming timing() const;
  // Up to max_frames (> 0) frames into `chunk` (names/columns replaced, capacity
  // reused; chunk->sample_rate_hz and timing as the stream's before the chunk); 0 at the
  // end. Errors as ReadTrialMat's ("<file>: variable 'acc_3' element 17 (frame 16)");
  // after an error the stream returns it again.
  StatusOr<size_t> Next(size_t max_frames, Trial* chunk);
  // The warnings so far: the skipped variables' from Open; the ignored columns', the
  // saturation, gap and timing warnings once Next() returned 0 (ReadTrialMat's, in its
  // order).
  Warnings TakeWarnings();
  // The frames of the trial (exact: the file says).
  size_t EstimatedFrames() const;

 private:
  struct State;
  explicit MatTrialStream(std::unique_ptr<State> state);
  std::unique_ptr<State> s_;
};

}  // namespace shct
