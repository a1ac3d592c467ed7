#pragma once
// One trial-source interface (SPEC §5.1) behind which the CSV, MATLAB .mat and C3D
// readers sit: callers open a trial by path and never look at its extension.
//
// The format is chosen from the file's content where it has a signature — C3D (key
// 0x50 in the header's second byte, processor type 84–86 in the parameter section's
// fourth) and MAT (v5/v7 and v7.3 files open with the text "MATLAB") — else from the
// extension (.csv, .mat, .c3d, any case). A file with neither is refused naming what
// was expected.
//
// Streaming stays streaming: CSV and C3D sources read chunk by chunk in bounded
// memory, and so does a .mat source whose kept columns are uncompressed v5 doubles
// (io/trial_mat.h MatTrialStream: each chunk's slab of each column read from the file);
// any other .mat source holds the file (libmatio reads whole variables) and hands it
// out in chunks. A CSV source can also hand out its rows as blocks of text to parse on
// several threads (blocks(), io/trial_block.h; io/trial_pipeline.h uses it).
//
// Example usage:
//   StatusOr<std::unique_ptr<TrialSource>> source = OpenTrialSource(path, options);
//   if (!source.ok()) return source.status();
//   Trial chunk;
//   for (;;) {
//     StatusOr<size_t> n = (*source)->Next(65536, &chunk);
//     if (!n.ok()) return n.status();
//     if (*n == 0) break;
//     Process(chunk);                        // chunk.columns[k][0 .. *n)
//   }
//   for (const Warning& w : (*source)->TakeWarnings()) LOG(WARNING) << w.message;

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "io/trial_block.h"
#include "io/trial_reader.h"

namespace shct {

enum class TrialFormat { kCsv, kMat, kC3d };
const char* TrialFormatName(TrialFormat format);  // "CSV", "MAT", "C3D"

// By content, else extension (above). Errors: the file cannot be opened, or has
// neither a signature nor a known extension.
StatusOr<TrialFormat> DetectTrialFormat(const std::string& path);

class TrialSource {
 public:
  virtual ~TrialSource() = default;
  virtual TrialFormat format() const = 0;
  virtual const std::vector<std::string>& names() const = 0;  // kept columns
  virtual double sample_rate_hz() const = 0;
  // Up to max_frames (> 0) frames into `chunk` (names/columns replaced, capacity
  // reused); 0 at the end. Errors as the format's reader; after an error the source
  // returns it again.
  virtual StatusOr<size_t> Next(size_t max_frames, Trial* chunk) = 0;
  // The reader's warnings found so far.
  virtual Warnings TakeWarnings() = 0;
  // Frames of the whole trial (CSV: estimated from the bytes read; exact at the end).
  virtual size_t EstimatedFrames() const = 0;
  // The rest of the trial as blocks parsed on any thread (io/trial_block.h), instead of
  // Next: CSV only (null for the others: .mat and C3D frames are binary, read in
  // place).
  // At most once, before any Next; the reader lives as long as the source.
  virtual TrialBlockReader* blocks() { return nullptr; }
};

// Opens `path` with the reader of its format. options.progress: a .mat source read
// whole reports its reading (as ReadTrialMat); CSV, C3D and streamed .mat sources do
// not (their callers count).
StatusOr<std::unique_ptr<TrialSource>> OpenTrialSource(const std::string& path,
                                                       const TrialReadOptions& options);

// A trial already in memory (read and checked by a reader), handed out in chunks of
// all its columns; not owned: `trial` must outlive the source. Format CSV, no warnings.
std::unique_ptr<TrialSource> TrialSourceOf(const Trial& trial);

}  // namespace shct
