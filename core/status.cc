#include "core/status.h"

#include <cerrno>
#include <cstring>

namespace shct {

std::string FormatLocation(const std::string& file, int line, int col) {
  std::string s = file;
  if (line > 0) {
    s += ":" + std::to_string(line);
    if (col > 0) s += ":" + std::to_string(col);
  }
  return s;
}

Status InputError(const std::string& file, int line, int col, const std::string& what) {
  return Status::Error(FormatLocation(file, line, col) + ": " + what);
}

Status InputError(const std::string& file, const std::string& what) {
  return Status::Error(file + ": " + what);
}

Status SystemFileError(const std::string& path, const std::string& what) {
  const int e = errno;
  return Status::FileError(path + ": " + what + " (" + std::strerror(e) + ")", e, path);
}

}  // namespace shct
