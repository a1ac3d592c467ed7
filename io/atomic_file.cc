#include "io/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>

#include <unistd.h>

namespace shct {
namespace {
std::atomic<int> g_tmp_counter{0};
}  // namespace

AtomicOutputFile::~AtomicOutputFile() { Abandon(); }

Status AtomicOutputFile::Open(const std::string& path) {
  Abandon();
  path_ = path;
  tmp_path_ = path + ".tmp." + std::to_string(::getpid()) + "." +
              std::to_string(g_tmp_counter.fetch_add(1));
  out_.open(tmp_path_, std::ios::out | std::ios::trunc | std::ios::binary);
  if (!out_) {
    return Status::Error(path + ": cannot create output file (" +
                         std::strerror(errno) + ")");
  }
  open_ = true;
  return Status::Ok();
}

Status AtomicOutputFile::Commit() {
  if (!open_) return Status::Error(path_ + ": output file was not opened");
  out_.flush();
  const bool good = out_.good();
  out_.close();
  if (!good || out_.fail()) {
    Abandon();
    return Status::Error(path_ + ": write failed (disk full?)");
  }
  if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    Abandon();
    return Status::Error(path_ + ": cannot rename temporary file into place (" + why +
                         ")");
  }
  open_ = false;
  return Status::Ok();
}

void AtomicOutputFile::Abandon() {
  if (!open_) return;
  if (out_.is_open()) out_.close();
  std::remove(tmp_path_.c_str());
  open_ = false;
}

Status WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicOutputFile out;
  SHCT_RETURN_IF_ERROR(out.Open(path));
  out.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  return out.Commit();
}

StatusOr<std::string> ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::in | std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::Error(path + ": read failed");
  return ss.str();
}

}  // namespace shct
