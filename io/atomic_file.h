#pragma once
// Atomic, durable outputs (SPEC §5): every output is written to a temporary file beside
// the target and renamed over it only when complete, so a failure, a signal or a power
// cut never leaves a half-written (or empty) file under the target's name.
//
// Example usage:
//   AtomicOutputFile out;
//   SHCT_RETURN_IF_ERROR(out.Open("K.csv"));
//   out.stream() << "t,wdot_x,...\n";
//   SHCT_RETURN_IF_ERROR(out.Commit());   // rename; without it the temp is removed
//
// The life of one output:
//   Open     creates the temporary `<dir>/.<name>.shct-tmp.<pid>.<n>` (hidden, in the
//            target's folder so the rename stays on one filesystem and is atomic; <pid>
//            is the writing process, <n> a per-process counter), after removing stale
//            temporaries of the SAME target (below).
//   Finish   flushes, fsyncs and closes the temporary; every write, flush, fsync and
//            close is checked, and any failure (disk full, EFBIG, EIO) is an error
//            "<target>: write failed (<strerror>); not written" that removes the
//            temporary and leaves the target as it was.
//   Commit   Finish, then rename onto the target, then fsync the folder (so the new
//            name survives a power cut too). A folder that cannot be fsynced at all
//            (EINVAL: the filesystem does not support it) is accepted.
//   Abandon  (or the destructor without Commit) removes the temporary.
//
// Stale temporaries: a process killed by SIGKILL (or a power cut) leaves its temporary.
// Open removes every `.<name>.shct-tmp.<pid>.<n>` of the same target whose <pid> is no
// longer alive (kill(pid, 0) fails with ESRCH), and likewise the names
// `<name>.tmp.<pid>.<n>` of earlier SHCT versions. A temporary of a live process (another
// shct writing the same target right now) is never touched. Liveness is local: two
// machines writing one target on a shared folder are not told apart.
//
// Signals: on the first Open, SIGINT, SIGTERM and SIGHUP get a handler (only where the
// disposition is the default one: a SIGHUP ignored under nohup stays ignored). It
// unlinks every live temporary of the process (a fixed table of C strings, so the
// handler stays async-signal-safe), restores the default disposition and re-raises, so
// the process still dies of that signal (exit status as without the handler). SIGKILL
// cannot be caught: the next Open of the same target cleans up (above).

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "core/status.h"

namespace shct {

class AtomicOutputFile {
 public:
  AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;
  ~AtomicOutputFile();  // removes the temporary file unless committed

  // Creates the temporary (see above). Fails, naming `path`, if the folder does not
  // exist or is not writable, or `path` names a folder.
  Status Open(const std::string& path);
  // Buffered writes into the temporary; a failed write is remembered and reported by
  // Finish/Commit (with its errno), and later writes are dropped.
  std::ostream& stream();
  const std::string& path() const { return path_; }
  // The temporary's name, for a library that writes a file by name itself (matio): it
  // may recreate the file there; Finish fsyncs whatever it holds then.
  const std::string& temp_path() const { return tmp_path_; }
  // Flushes, fsyncs, closes the temporary; the target is not touched yet.
  Status Finish();
  // Finish (if not done), rename onto the target, fsync its folder.
  Status Commit();
  // Drops the temporary file (also done by the destructor).
  void Abandon();

 private:
  class Buffer;
  std::string path_, tmp_path_;
  std::unique_ptr<Buffer> buffer_;
  std::unique_ptr<std::ostream> out_;
  int fd_ = -1;
  int slot_ = -1;  // in the signal handler's table, -1 if none
  bool open_ = false, finished_ = false;

  friend Status CommitTogether(const std::vector<AtomicOutputFile*>& files);
};

// All or nothing for several outputs (e.g. save-cluster's JSON and .mat): Finishes every
// file first (a failure abandons them all, no target touched), then renames them one
// after the other with SIGINT/SIGTERM/SIGHUP held off; if a rename fails, the targets
// already renamed are restored (the previous file, kept as a hard link, or removed if
// there was none) and every temporary removed.
Status CommitTogether(const std::vector<AtomicOutputFile*>& files);

// Whole-file convenience wrapper around AtomicOutputFile.
Status WriteFileAtomically(const std::string& path, const std::string& contents);

// Whole file into memory; a clear error naming the file if it cannot be read.
StatusOr<std::string> ReadWholeFile(const std::string& path);

}  // namespace shct
