#pragma once
// A trial read on several threads (issue 19 "Speed"): the text of a streamed trial cut,
// in file order, into blocks of whole rows, each block parsed on any thread, and the
// checks that run across rows checked block by block in file order. What
// io/trial_pipeline.h runs when a TrialSource offers it (TrialSource::blocks(): CSV).
//
// Three calls per block:
//   Read    one thread at a time, in file order: a large read of the file cut after its
//           last line end (no row is looked at; a line longer than the read grows it);
//   Decode  any thread, blocks in any order, concurrently: the rows parsed into the
//           chunk's columns, with every check of a single field or row (a number, the
//           field count, finite values; io/trial_csv.h) — up to the first bad row,
//           which is kept, not reported;
//   Check   one thread at a time, in Read's order: the checks across rows (t strictly
//           increasing on its uniform grid, the samples at a rail, the marker gaps:
//           io/trial_checks.h) over the decoded rows, then the block's bad row if any.
// So the trial read this way is the one read row by row (TrialCsvStream::Next): the same
// columns, the same warnings, and the same first error at the same file:line:col — a
// bad row in a later block, decoded first, is reported only once every block before it
// has been checked and found good, and a timestamp off its grid before a bad row of
// the same block is reported first, as the row-by-row reader would.
//
// The first block read holds the frames the stream parsed when it was opened (its
// head, already checked); after the last block, Finish closes the checks (the runs
// still open at the end) and the source's warnings and timing are final.
//
// Example usage (one thread; io/trial_pipeline.h spreads Decode over threads):
//   TrialBlockReader* blocks = source->blocks();
//   TrialBlock block;
//   Trial chunk;
//   for (;;) {
//     StatusOr<bool> more = blocks->Read(&block);
//     if (!more.ok()) return more.status();
//     if (!*more) break;
//     const size_t frames = blocks->Decode(&block, &chunk);
//     SHCT_RETURN_IF_ERROR(blocks->Check(&block, chunk));
//     Process(chunk, frames);                // chunk.columns[k][0 .. frames)
//   }
//   SHCT_RETURN_IF_ERROR(blocks->Finish());

#include <cstddef>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial.h"

namespace shct {

// The bytes of a read of this size (the default; a line longer than it grows the block).
constexpr size_t kTrialBlockBytes = size_t{1} << 20;

// One block and what decoding it found; reused from block to block (capacity kept).
struct TrialBlock {
  // Set by Read.
  std::unique_ptr<char[]> bytes;  // [0, size): whole lines (the file's last may lack
  size_t size = 0;                // its end); `capacity` bytes allocated, not zeroed
  size_t capacity = 0;
  bool head = false;                       // the stream's head: `ready` holds its frames
  std::vector<std::vector<double>> ready;  // the head's columns (head only)
  std::string read_error;                  // the file could not be read after `size`
  // Set by Decode.
  size_t frames = 0;           // rows decoded (up to the first bad one)
  size_t lines = 0;            // lines of the block (blank ones included)
  std::vector<char> rail_hit;  // per rail-checked column: a sample at a rail
  bool bad = false;     // a bad row: the error below, at line `bad_line` of the block
  size_t bad_line = 0;  // 0-based
  int bad_col = 0;      // 1-based
  std::string bad_what;

  // At least n bytes allocated, [0, keep) kept.
  void Grow(size_t n, size_t keep) {
    if (n <= capacity) return;
    std::unique_ptr<char[]> more(new char[n]);
    if (keep > 0) std::memcpy(more.get(), bytes.get(), keep);
    bytes = std::move(more);
    capacity = n;
  }
};

class TrialBlockReader {
 public:
  virtual ~TrialBlockReader() = default;
  // The next block, false at the end of the file. One caller at a time.
  virtual StatusOr<bool> Read(TrialBlock* block) = 0;
  // Parses `block` into `chunk` (names, columns replaced, their capacity reused;
  // sample_rate_hz and timing those of the stream's head); returns the rows decoded
  // (block->frames). Thread-safe, const on the reader's state.
  virtual size_t Decode(TrialBlock* block, Trial* chunk) const = 0;
  // The checks across rows over the block's decoded rows (chunk: Decode's), then its
  // bad row: the first error of the file so far, as the row-by-row reader words and
  // locates it. One caller at a time, blocks in Read's order; after an error the
  // reader is finished.
  virtual Status Check(const TrialBlock& block, const Trial& chunk) = 0;
  // After the last block was checked: the runs still open at the end are closed.
  virtual Status Finish() = 0;
};

}  // namespace shct
