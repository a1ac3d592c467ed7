#pragma once
// Errors for the user, carried as values (STYLE.md: CHECK only for invariants; bad user
// input is a returned error carried to a clear one-line message; no exit outside main).
//
// Example usage:
//   StatusOr<Trial> trial = ReadTrial(path, options, &warnings);
//   if (!trial.ok()) return trial.status();          // propagate
//   const Trial& t = *trial;                          // use
//
// Messages are one line, "file:line:col: what was expected" when they concern input
// (see InputError), so a user can jump to the spot in an editor.
//
// Two kinds of error, for callers that map them apart (the Python module: OSError and
// ValueError): a file the system could not open, read, create or write (FileError: the
// message carries strerror's reason) and everything else, bad input or options (Error).
// The CLI prints both the same way.

#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace shct {

class Status {
 public:
  Status() = default;  // OK
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message)); }
  // The system refused a file (open, read, create, write): see the header comment.
  static Status FileError(std::string message) {
    Status s(std::move(message));
    s.file_error_ = true;
    return s;
  }
  // The same, with what the system said: `error_number` (errno: ENOENT, EACCES, ...)
  // and the file's path, for callers that map them (the Python module raises
  // OSError(errno, message, path), a FileNotFoundError for ENOENT as Python's open()).
  static Status FileError(std::string message, int error_number, std::string path) {
    Status s = FileError(std::move(message));
    s.error_number_ = error_number;
    s.file_ = std::move(path);
    return s;
  }

  bool ok() const { return !message_.has_value(); }
  // The one-line message; empty for OK.
  const std::string& message() const {
    static const std::string kEmpty;
    return message_ ? *message_ : kEmpty;
  }
  bool is_file_error() const { return file_error_; }
  // A FileError's errno and path; 0 and empty when the error did not say them.
  int error_number() const { return error_number_; }
  const std::string& file() const { return file_; }

 private:
  explicit Status(std::string message) : message_(std::move(message)) {}
  std::optional<std::string> message_;
  bool file_error_ = false;
  int error_number_ = 0;
  std::string file_;
};

// A FileError "<path>: <what> (<strerror(errno)>)" carrying errno and `path`: call it
// right after the system call that failed (errno is read first).
Status SystemFileError(const std::string& path, const std::string& what);

// "file:line:col: what". line/col are 1-based; 0 omits them (file-level problems).
std::string FormatLocation(const std::string& file, int line = 0, int col = 0);
Status InputError(const std::string& file, int line, int col, const std::string& what);
Status InputError(const std::string& file, const std::string& what);

template <typename T>
class StatusOr {
 public:
  StatusOr(T value) : v_(std::move(value)) {}         // NOLINT: implicit by design
  StatusOr(Status status) : v_(std::move(status)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(v_); }
  // A reference (not a copy), so that `const std::string& m = x.status().message();`
  // does not dangle.
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  const T& value() const& { return std::get<T>(v_); }
  T& value() & { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  std::variant<T, Status> v_;
};

// A warning for the user (saturated channel, long marker gap, ignored column...): not
// an error, reported and carried on. Same location format as errors.
struct Warning {
  std::string message;
};
using Warnings = std::vector<Warning>;

}  // namespace shct

#define SHCT_RETURN_IF_ERROR(expr)               \
  do {                                           \
    ::shct::Status shct_status_ = (expr);        \
    if (!shct_status_.ok()) return shct_status_; \
  } while (0)
