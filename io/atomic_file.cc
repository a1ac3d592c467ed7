#include "io/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <streambuf>

namespace shct {
namespace {

std::atomic<int> g_tmp_counter{0};

// ---- The signal handler's table of live temporaries (async-signal-safe: the handler
// reads only lock-free atomics and fixed char arrays, and calls only unlink, signal
// and raise).
// 64 outputs open at once is far beyond what any command holds (save-cluster: 2 + a
// backup each); an output that finds no free slot is still cleaned by the next run.
constexpr int kMaxLiveTemporaries = 64;
enum SlotState : int { kFree = 0, kFilling = 1, kLive = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};
Slot g_slots[kMaxLiveTemporaries];
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs it");

constexpr int kCleanupSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void RemoveTemporariesAndDie(int sig) {
  for (Slot& s : g_slots) {
    if (s.state.load(std::memory_order_acquire) == kLive) ::unlink(s.path);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);  // blocked while the handler runs: delivered (fatal) on return
}

void InstallSignalHandlersOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : kCleanupSignals) {
      struct sigaction old {};
      if (::sigaction(sig, nullptr, &old) != 0) continue;
      // Only over the default disposition: an ignored SIGHUP (nohup) or a handler the
      // embedding program installed stays as it is.
      if ((old.sa_flags & SA_SIGINFO) != 0 || old.sa_handler != SIG_DFL) continue;
      struct sigaction sa {};
      sa.sa_handler = RemoveTemporariesAndDie;
      sigemptyset(&sa.sa_mask);
      for (int other : kCleanupSignals) sigaddset(&sa.sa_mask, other);
      sa.sa_flags = 0;
      ::sigaction(sig, &sa, nullptr);
    }
  });
}

// A slot holding `path`, or -1 if the path is too long or the table is full.
int RegisterTemporary(const std::string& path) {
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kMaxLiveTemporaries; ++i) {
    int expected = kFree;
    if (g_slots[i].state.compare_exchange_strong(expected, kFilling)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(kLive, std::memory_order_release);
      return i;
    }
  }
  return -1;
}

void UnregisterTemporary(int* slot) {
  if (*slot >= 0) g_slots[*slot].state.store(kFree, std::memory_order_release);
  *slot = -1;
}

// Holds SIGINT/SIGTERM/SIGHUP off in this thread for its lifetime (a pending one is
// delivered, and kills, when it ends).
class HoldCleanupSignals {
 public:
  HoldCleanupSignals() {
    sigset_t set;
    sigemptyset(&set);
    for (int sig : kCleanupSignals) sigaddset(&set, sig);
    held_ = ::pthread_sigmask(SIG_BLOCK, &set, &old_) == 0;
  }
  ~HoldCleanupSignals() {
    if (held_) ::pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }

 private:
  sigset_t old_;
  bool held_ = false;
};

std::string Errno(int e) { return std::strerror(e); }

struct SplitPath {
  std::string dir;   // "" for the current folder
  std::string name;  // last component
};

SplitPath Split(const std::string& path) {
  const size_t slash = path.rfind('/');
  if (slash == std::string::npos) return {"", path};
  return {slash == 0 ? "/" : path.substr(0, slash), path.substr(slash + 1)};
}

std::string Join(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return dir == "/" ? "/" + name : dir + "/" + name;
}

// "<digits>.<digits>" (pid, counter) → pid; 0 if the text is not of that form.
long ParsePidCounter(const std::string& s) {
  const size_t dot = s.find('.');
  if (dot == 0 || dot == std::string::npos || dot + 1 == s.size()) return 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i != dot && (s[i] < '0' || s[i] > '9')) return 0;
  }
  if (dot > 9) return 0;  // not a pid
  return std::strtol(s.substr(0, dot).c_str(), nullptr, 10);
}

// Removes the temporaries of `name` in `dir` left by processes that no longer exist.
void RemoveStaleTemporaries(const std::string& dir, const std::string& name) {
  DIR* d = ::opendir(dir.empty() ? "." : dir.c_str());
  if (d == nullptr) return;  // Open reports the folder's problem itself
  const std::string current = "." + name + ".shct-tmp.";
  const std::string legacy = name + ".tmp.";  // SHCT before issue 9
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(d)) {
    const std::string entry = e->d_name;
    std::string rest;
    if (entry.compare(0, current.size(), current) == 0) {
      rest = entry.substr(current.size());
    } else if (entry.compare(0, legacy.size(), legacy) == 0) {
      rest = entry.substr(legacy.size());
    } else {
      continue;
    }
    const long pid = ParsePidCounter(rest);
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) stale.push_back(entry);
  }
  ::closedir(d);
  for (const std::string& s : stale) ::unlink(Join(dir, s).c_str());
}

std::string NewTemporaryName(const std::string& path) {
  const SplitPath p = Split(path);
  return Join(p.dir, "." + p.name + ".shct-tmp." + std::to_string(::getpid()) + "." +
                         std::to_string(g_tmp_counter.fetch_add(1)));
}

// fsync of a folder (after a rename in it). EINVAL: the filesystem cannot sync folders.
Status SyncFolder(const std::string& target) {
  const std::string dir = Split(target).dir;
  const int fd =
      ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    return Status::FileError(target +
                             ": written, but its folder cannot be opened to sync it (" +
                             Errno(errno) + ")");
  }
  const int rc = ::fsync(fd);
  const int e = errno;
  ::close(fd);
  if (rc != 0 && e != EINVAL) {
    return Status::FileError(target + ": written, but syncing its folder failed (" +
                             Errno(e) + ")");
  }
  return Status::Ok();
}

}  // namespace

// A streambuf over a POSIX file descriptor: every write(2) checked, EINTR and short
// writes retried; the first errno is kept and later output dropped.
class AtomicOutputFile::Buffer : public std::streambuf {
 public:
  explicit Buffer(int fd) : fd_(fd), buf_(kBytes) {
    setp(buf_.data(), buf_.data() + kBytes);
  }
  int error() const { return error_; }
  // Writes what is buffered; false on error.
  bool Drain() {
    const bool ok = WriteAll(pbase(), static_cast<size_t>(pptr() - pbase()));
    setp(buf_.data(), buf_.data() + kBytes);
    return ok;
  }

 protected:
  int_type overflow(int_type c) override {
    if (!Drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (n >= static_cast<std::streamsize>(kBytes)) {  // large blocks bypass the buffer
      if (!Drain() || !WriteAll(s, static_cast<size_t>(n))) return 0;
      return n;
    }
    return std::streambuf::xsputn(s, n);
  }
  int sync() override { return Drain() ? 0 : -1; }

 private:
  // 64 KiB: a few system calls per MB, small next to the callers' own 1 MB buffers.
  static constexpr size_t kBytes = size_t{1} << 16;
  bool WriteAll(const char* p, size_t n) {
    if (error_ != 0) return false;
    while (n > 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        return false;
      }
      p += w;
      n -= static_cast<size_t>(w);
    }
    return true;
  }
  int fd_;
  std::vector<char> buf_;
  int error_ = 0;
};

AtomicOutputFile::AtomicOutputFile() = default;

AtomicOutputFile::~AtomicOutputFile() { Abandon(); }

std::ostream& AtomicOutputFile::stream() {
  if (out_ == nullptr) {  // before Open, or after it failed: a stream that fails
    // One per thread: setstate writes the stream's state, and outputs are opened from
    // the impact batch's workers too (issue 23's audit: a static shared by all threads
    // was a data race).
    thread_local std::ofstream closed;
    closed.setstate(std::ios::badbit);
    return closed;
  }
  return *out_;
}

Status AtomicOutputFile::Open(const std::string& path) {
  Abandon();
  path_ = path;
  finished_ = false;
  const SplitPath p = Split(path);
  if (p.name.empty() || p.name == "." || p.name == "..") {
    return Status::Error(path + ": expected a file name, found a folder");
  }
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    // A rename would replace the folder's entry, /dev/null or a FIFO itself.
    return Status::Error(path + (S_ISDIR(st.st_mode)
                                     ? ": is a folder, expected a file to write"
                                     : ": is not a regular file (a device, FIFO or "
                                       "socket), expected a file to write"));
  }
  InstallSignalHandlersOnce();
  RemoveStaleTemporaries(p.dir, p.name);
  tmp_path_ = NewTemporaryName(path);
  // Registered before it exists: a signal between the two unlinks nothing real.
  slot_ = RegisterTemporary(tmp_path_);
  fd_ = ::open(tmp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    const int e = errno;
    UnregisterTemporary(&slot_);
    return Status::FileError(path + ": cannot create output file (" + Errno(e) + ")", e,
                             path);
  }
  buffer_ = std::make_unique<Buffer>(fd_);
  out_ = std::make_unique<std::ostream>(buffer_.get());
  open_ = true;
  return Status::Ok();
}

Status AtomicOutputFile::Finish() {
  if (!open_) return Status::Error(path_ + ": output file was not opened");
  if (finished_) return Status::Ok();
  int error = buffer_->Drain() ? 0 : buffer_->error();
  if (error == 0 && ::fsync(fd_) != 0) error = errno;
  if (error == 0) {
    // A library that wrote by name (matio) may have recreated the file: sync that one.
    struct stat mine {};
    struct stat named {};
    if (::fstat(fd_, &mine) == 0 && ::stat(tmp_path_.c_str(), &named) == 0 &&
        (mine.st_dev != named.st_dev || mine.st_ino != named.st_ino)) {
      const int other = ::open(tmp_path_.c_str(), O_RDONLY | O_CLOEXEC);
      if (other < 0 || ::fsync(other) != 0) error = errno;
      if (other >= 0) ::close(other);
    }
  }
  const int rc = ::close(fd_);
  fd_ = -1;
  if (error == 0 && rc != 0) error = errno;
  if (error != 0) {
    Abandon();
    return Status::FileError(path_ + ": write failed (" + Errno(error) +
                             "); not written");
  }
  finished_ = true;
  return Status::Ok();
}

Status AtomicOutputFile::Commit() {
  SHCT_RETURN_IF_ERROR(Finish());
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    const std::string why = Errno(errno);
    Abandon();
    return Status::FileError(path_ + ": cannot rename temporary file into place (" + why +
                             ")");
  }
  UnregisterTemporary(&slot_);
  open_ = false;
  out_.reset();
  buffer_.reset();
  return SyncFolder(path_);
}

void AtomicOutputFile::Abandon() {
  if (!open_) return;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  out_.reset();
  buffer_.reset();
  ::unlink(tmp_path_.c_str());
  UnregisterTemporary(&slot_);
  open_ = false;
  finished_ = false;
}

Status CommitTogether(const std::vector<AtomicOutputFile*>& files) {
  for (AtomicOutputFile* f : files) {
    const Status s = f->Finish();
    if (!s.ok()) {
      for (AtomicOutputFile* g : files) g->Abandon();
      return s;
    }
  }
  // Renames only from here: no signal between the first and the last.
  HoldCleanupSignals hold;
  struct Backup {
    std::string path;  // a hard link to the target's previous content, "" if none
    int slot = -1;
    bool existed = false;
  };
  std::vector<Backup> backups(files.size());
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string& target = files[i]->path_;
    struct stat st {};
    backups[i].existed = ::lstat(target.c_str(), &st) == 0;
    if (!backups[i].existed) continue;
    backups[i].path = NewTemporaryName(target);
    backups[i].slot = RegisterTemporary(backups[i].path);
    if (::link(target.c_str(), backups[i].path.c_str()) != 0) {
      // No hard links here (some network/FAT filesystems): no way back for this one.
      UnregisterTemporary(&backups[i].slot);
      backups[i].path.clear();
    }
  }
  const auto drop_backups = [&] {
    for (Backup& b : backups) {
      if (!b.path.empty()) ::unlink(b.path.c_str());
      UnregisterTemporary(&b.slot);
    }
  };
  for (size_t i = 0; i < files.size(); ++i) {
    AtomicOutputFile& f = *files[i];
    if (std::rename(f.tmp_path_.c_str(), f.path_.c_str()) == 0) continue;
    const std::string why = Errno(errno);
    for (size_t k = 0; k < i; ++k) {  // undo the renames done
      const std::string& target = files[k]->path_;
      if (!backups[k].path.empty()) {
        std::rename(backups[k].path.c_str(), target.c_str());
        backups[k].path.clear();
      } else if (!backups[k].existed) {
        ::unlink(target.c_str());
      }
      files[k]->open_ = false;  // its temporary is gone (renamed)
      UnregisterTemporary(&files[k]->slot_);
    }
    for (AtomicOutputFile* g : files) g->Abandon();
    drop_backups();
    return Status::FileError(f.path_ + ": cannot rename temporary file into place (" +
                             why + "); none of " + std::to_string(files.size()) +
                             " outputs written");
  }
  drop_backups();
  for (AtomicOutputFile* f : files) {
    UnregisterTemporary(&f->slot_);
    f->open_ = false;
    f->out_.reset();
    f->buffer_.reset();
  }
  std::vector<std::string> synced;  // each folder once
  for (AtomicOutputFile* f : files) {
    const std::string dir = Split(f->path_).dir;
    if (std::find(synced.begin(), synced.end(), dir) != synced.end()) continue;
    synced.push_back(dir);
    SHCT_RETURN_IF_ERROR(SyncFolder(f->path_));
  }
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicOutputFile out;
  SHCT_RETURN_IF_ERROR(out.Open(path));
  out.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  return out.Commit();
}

StatusOr<std::string> ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::in | std::ios::binary);
  if (!in) return SystemFileError(path, "cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::FileError(path + ": read failed");
  return ss.str();
}

}  // namespace shct
