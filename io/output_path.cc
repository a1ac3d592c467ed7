// Checks of outputs before the work; see io/output_path.h.
#include "io/output_path.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace shct {
namespace {

namespace fs = std::filesystem;

std::string Flag(const std::string& flag, const std::string& path) {
  return "--" + flag + "=" + path + ": ";
}

// "" for a writable folder, else what is wrong with `dir` (shown as `shown`).
std::string FolderProblem(const std::string& dir, const std::string& shown) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    return errno == ENOENT || errno == ENOTDIR
               ? "folder " + shown + " does not exist"
               : "folder " + shown + ": " + std::strerror(errno);
  }
  if (!S_ISDIR(st.st_mode)) return shown + " is not a folder";
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    return "folder " + shown + " is not writable";
  return "";
}

}  // namespace

Status CheckOutputFile(const std::string& flag, const std::string& path) {
  if (path.empty()) return Status::Error("--" + flag + ": empty path");
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (path.back() == '/' || (exists && S_ISDIR(st.st_mode))) {
    return Status::FileError(Flag(flag, path) + "is a folder, expected a file");
  }
  if (exists && !S_ISREG(st.st_mode)) {  // the rename would replace /dev/null itself
    return Status::Error(Flag(flag, path) +
                         "is not a regular file (a device, FIFO or socket), expected a "
                         "file");
  }
  const size_t slash = path.rfind('/');
  const std::string dir =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const std::string problem = FolderProblem(dir, dir);
  if (!problem.empty()) return Status::FileError(Flag(flag, path) + problem);
  return Status::Ok();
}

Status CheckOutputFolder(const std::string& flag, const std::string& path) {
  if (path.empty()) return Status::Error("--" + flag + ": empty path");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) {
      return Status::FileError(Flag(flag, path) + "is a file, expected a folder");
    }
    const std::string problem = FolderProblem(path, path);
    if (!problem.empty()) return Status::FileError(Flag(flag, path) + problem);
    return Status::Ok();
  }
  // Missing: it will be created under its nearest existing ancestor (shown as given).
  std::error_code ec;
  fs::path ancestor = fs::path(path).parent_path();
  while (!ancestor.empty() && !fs::exists(ancestor, ec))
    ancestor = ancestor.parent_path();
  const std::string shown = ancestor.empty() ? "." : ancestor.string();
  const std::string problem = FolderProblem(shown, shown);
  if (!problem.empty()) {
    return Status::Error(Flag(flag, path) + "cannot be created: " + problem);
  }
  return Status::Ok();
}

bool SameFile(const std::string& a, const std::string& b) {
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0) {
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  }
  std::error_code ea, eb;
  const fs::path na = fs::weakly_canonical(fs::absolute(a, ea), ea);
  const fs::path nb = fs::weakly_canonical(fs::absolute(b, eb), eb);
  if (!ea && !eb) return na == nb;
  const fs::path la = fs::absolute(a, ea).lexically_normal();
  const fs::path lb = fs::absolute(b, eb).lexically_normal();
  return !ea && !eb && la == lb;
}

Status CheckOutputIsNotAnInput(const std::string& flag,
                               const std::string& path,
                               const std::vector<NamedInput>& inputs) {
  for (const NamedInput& in : inputs) {
    if (in.path.empty() || !SameFile(path, in.path)) continue;
    return Status::Error(Flag(flag, path) + "is also the input " + in.what +
                         "; refusing to overwrite an input");
  }
  return Status::Ok();
}

}  // namespace shct
