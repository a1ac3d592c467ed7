#pragma once
// Lines of text in memory (no copy) or of a file read in 1 MiB blocks (a line longer
// than the block grows the buffer), handed out without their terminator: what the
// trial CSV parser (io/trial_csv.cc) reads. Internal to io/; defined in the header so
// that Next stays inlined into the parser's row loop.

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/progress.h"

namespace shct {
namespace internal {

// Lines of text in memory or of a file, without their terminator ("\n" or "\r\n").
class LineSource {
 public:
  static constexpr size_t kBlockBytes = size_t{1} << 20;  // a file read

  explicit LineSource(std::string_view text)
      : pos_(text.data()), end_(text.data() + text.size()) {}
  explicit LineSource(FILE* file) : file_(file), buffer_(kBlockBytes) {
    pos_ = end_ = buffer_.data();
  }
  ~LineSource() {
    if (file_ != nullptr) std::fclose(file_);
  }
  LineSource(const LineSource&) = delete;
  LineSource& operator=(const LineSource&) = delete;

  // False at the end of the text, or on a read error (then error() is set).
  bool Next(std::string_view* line) {
    for (;;) {
      const char* nl = static_cast<const char*>(std::memchr(pos_, '\n', end_ - pos_));
      if (nl != nullptr) {
        Emit(nl, nl + 1, line);
        return true;
      }
      if (file_ != nullptr && !file_done_) {
        if (!Refill()) return false;
        continue;
      }
      if (pos_ == end_) return false;
      Emit(end_, end_, line);
      return true;
    }
  }
  const std::string& error() const { return error_; }
  // Bytes handed out so far (terminators included).
  size_t consumed() const { return consumed_; }
  // Reports the bytes read from the file after each block (null = silent).
  void set_progress(ProgressMeter* progress) { progress_ = progress; }
  // Hands the rest over (the trial's blocks, io/trial_block.h): the bytes read and not
  // yet handed out are appended to *rest; returns the file, positioned after them, now
  // the caller's to read and close (null for text in memory: *rest is then the rest of
  // the text), and *at_end = whether the file's end has been read. The source is then
  // empty (Next returns false).
  FILE* Detach(std::vector<char>* rest, bool* at_end) {
    rest->insert(rest->end(), pos_, end_);
    pos_ = end_;
    *at_end = file_ == nullptr || file_done_;
    FILE* file = file_;
    file_ = nullptr;
    return file;
  }

 private:
  void Emit(const char* stop, const char* next, std::string_view* line) {
    size_t n = stop - pos_;
    if (n > 0 && pos_[n - 1] == '\r') --n;
    *line = std::string_view(pos_, n);
    consumed_ += next - pos_;
    pos_ = next;
  }
  bool Refill() {
    const size_t keep = end_ - pos_;
    if (keep > 0 && pos_ != buffer_.data()) std::memmove(buffer_.data(), pos_, keep);
    if (keep == buffer_.size()) buffer_.resize(buffer_.size() * 2);  // a long line
    const size_t got = std::fread(buffer_.data() + keep, 1, buffer_.size() - keep, file_);
    pos_ = buffer_.data();
    end_ = pos_ + keep + got;
    read_ += got;
    if (progress_ != nullptr) progress_->Update(read_);
    if (Cancelled(progress_)) {  // core/progress.h: stop at this block
      error_ = kCancelledMessage;
      return false;
    }
    if (got == 0) {
      file_done_ = true;
      if (std::ferror(file_)) {
        error_ = std::string("read failed (") + std::strerror(errno) + ")";
        return false;
      }
    }
    return true;
  }

  FILE* file_ = nullptr;
  bool file_done_ = false;
  std::vector<char> buffer_;
  const char* pos_ = nullptr;
  const char* end_ = nullptr;
  size_t consumed_ = 0;
  size_t read_ = 0;  // bytes read from the file
  ProgressMeter* progress_ = nullptr;
  std::string error_;
};

}  // namespace internal
}  // namespace shct
