#pragma once
// Trial files in CSV (SPEC §5.1): reading (whole, from memory, or streamed chunk by
// chunk) and writing. This is the one CSV parser of the project; the kinematics CSV of
// SPEC §5.5 (io/kinematics_csv.h) is read through it too.
//
// Format accepted:
//   - optional lines starting with `#` (comments) and blank lines before the header;
//     a UTF-8 byte-order mark at the very start is skipped;
//   - one header row of comma-separated column names (surrounding spaces and double
//     quotes are stripped from names);
//   - one row per frame with exactly as many fields as the header; blank lines between
//     rows are skipped; spaces or tabs around a number are allowed;
//   - LF or CRLF line endings; the last row may lack its line ending;
//   - numbers as std::from_chars reads them (decimal or exponent notation, an optional
//     leading '+', `nan`/`NaN`); an empty field or NaN is a gap, allowed only in marker
//     columns (see io/trial_reader.h for all checks).
// Only the kept columns (TrialReadOptions::wanted_columns) are parsed; the fields of
// skipped columns are counted but not read.
//
// Error locations are "file:line:col"; line is the 1-based line of the file (comments
// included), col the 1-based character (byte) column where the offending field starts
// — for a row with too few fields, the end of the row; for one with too many, the first
// extra ','. "Frame" numbers in messages are 0-based indices into Trial::columns.
//
// Example usage (streaming a trial of any length in chunks of 64k frames):
//   StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(path, {});
//   if (!stream.ok()) return stream.status();
//   Trial chunk;
//   for (;;) {
//     StatusOr<size_t> n = (*stream)->Next(65536, &chunk);
//     if (!n.ok()) return n.status();
//     if (*n == 0) break;
//     Process(chunk);                        // chunk.columns[k][0 .. *n)
//   }
//   for (const Warning& w : (*stream)->TakeWarnings()) LOG(WARNING) << w.message;

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "io/trial_block.h"
#include "io/trial_reader.h"

namespace shct {

// The whole file into a Trial. `warnings` may be null. Reads the file in large blocks
// (never the whole text at once) and reserves the columns from the file size.
StatusOr<Trial> ReadTrialCsv(const std::string& path,
                             const TrialReadOptions& options,
                             Warnings* warnings);

// Same parser on text in memory; `name` is used in messages (for tests and the fuzzer).
StatusOr<Trial> ParseTrialCsv(std::string_view text,
                              const std::string& name,
                              const TrialReadOptions& options,
                              Warnings* warnings);

namespace internal {
class TrialCsvParser;
}  // namespace internal

// Streaming: memory independent of file length (a read buffer of a few MB, the caller's
// chunk, and the first 65 frames kept to establish the sampling grid; the grid is then
// a running fit, O(1)). The same checks as ReadTrialCsv, frame by frame.
class TrialCsvStream {
 public:
  // Opens the file, reads the header and the first frames (to know the sample rate).
  static StatusOr<std::unique_ptr<TrialCsvStream>> Open(const std::string& path,
                                                        const TrialReadOptions& options);
  ~TrialCsvStream();
  TrialCsvStream(const TrialCsvStream&) = delete;
  TrialCsvStream& operator=(const TrialCsvStream&) = delete;

  const std::vector<std::string>& names() const;  // kept columns, file order
  // 1 / nominal interval of the frames read so far (from the first 65 after Open; the
  // trial's, as ReadTrialCsv gives it, once Next() returned 0).
  double sample_rate_hz() const;
  // The timing summary of the frames read so far (final once Next() returned 0).
  TrialTiming timing() const;
  // Reads up to max_frames (> 0) frames into `chunk` (names/columns replaced, their
  // capacity reused; chunk->sample_rate_hz and chunk->timing as the stream's before
  // the chunk is read); returns the number
  // read, 0 at end of file. Errors as ReadTrialCsv (line numbers are file lines); after
  // an error the stream is finished and returns the same error again.
  StatusOr<size_t> Next(size_t max_frames, Trial* chunk);
  // Saturation / gaps found so far (runs still open are reported once they end, or at
  // end of file), plus the ignored-columns warning on the first call and the timing
  // (jitter) warning once the end of file has been read.
  Warnings TakeWarnings();
  // The frame count of the whole file estimated from the bytes read so far (the rows
  // still to come as long, on average, as those read): exact once Next() returned 0
  // (with blocks: once Finish succeeded); 0 when unknown (not a regular file, or no row
  // read yet). For progress displays. With blocks: the bytes of the blocks checked.
  size_t EstimatedFrames() const;
  // The rest of the trial read in blocks (io/trial_block.h: parsed on any thread, the
  // same trial, warnings and first error as Next), instead of Next: call it before any
  // Next (CHECKed), once; the reader lives as long as the stream. block_bytes: the size
  // of a read (a block is its whole lines; the first block, the head Open parsed).
  TrialBlockReader* Blocks(size_t block_bytes = kTrialBlockBytes);

 private:
  class BlockReader;
  TrialCsvStream();
  std::unique_ptr<internal::TrialCsvParser> parser_;
  std::unique_ptr<BlockReader> blocks_;
  Trial pending_;  // frames read by Open() and not yet handed out
  size_t pending_pos_ = 0;
  size_t file_bytes_ = 0, header_bytes_ = 0;
};

// Writes `trial` as CSV per SPEC §5.1: the comments (each line prefixed "# "), the
// header, one row per frame, numbers in shortest round-trip form (std::to_chars), NaN
// marker gaps as empty fields; atomically (nothing is written on failure). Refuses (and
// writes nothing) a non-finite value outside marker columns, which no reader accepts.
Status WriteTrialCsv(const std::string& path,
                     const Trial& trial,
                     const std::vector<std::string>& comments = {});

}  // namespace shct
