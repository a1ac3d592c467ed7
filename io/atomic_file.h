#pragma once
// Atomic outputs (SPEC §5): every output is written to a temporary file beside the
// target and renamed over it only when complete, so a failure never leaves a
// half-written file behind.
//
// Example usage:
//   AtomicOutputFile out;
//   SHCT_RETURN_IF_ERROR(out.Open("K.csv"));
//   out.stream() << "t,wdot_x,...\n";
//   SHCT_RETURN_IF_ERROR(out.Commit());   // rename; without it the temp is removed

#include <fstream>
#include <string>

#include "core/status.h"

namespace shct {

class AtomicOutputFile {
 public:
  AtomicOutputFile() = default;
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;
  ~AtomicOutputFile();  // removes the temporary file unless committed

  // Creates `<path>.tmp.<pid>.<n>` in the target's folder (same filesystem, so the
  // rename is atomic). Fails if the folder does not exist or is not writable.
  Status Open(const std::string& path);
  std::ostream& stream() { return out_; }
  const std::string& path() const { return path_; }
  // Flushes, checks the stream, renames onto the target.
  Status Commit();
  // Drops the temporary file (also done by the destructor).
  void Abandon();

 private:
  std::string path_, tmp_path_;
  std::ofstream out_;
  bool open_ = false;
};

// Whole-file convenience wrapper around AtomicOutputFile.
Status WriteFileAtomically(const std::string& path, const std::string& contents);

// Whole file into memory; a clear error naming the file if it cannot be read.
StatusOr<std::string> ReadWholeFile(const std::string& path);

}  // namespace shct
