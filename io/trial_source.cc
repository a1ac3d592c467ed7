// The trial-source interface; see io/trial_source.h.
#include "io/trial_source.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "io/c3d_reader.h"
#include "io/trial_csv.h"
#include "io/trial_mat.h"

namespace shct {
namespace {

std::string Extension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  std::string ext;
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash)) {
    ext = path.substr(dot);
    for (char& c : ext)
      c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return ext;
}

// A streaming reader (TrialCsvStream, C3dTrialStream: the same interface) as a source.
template <typename Stream, TrialFormat kFormat>
class StreamSource : public TrialSource {
 public:
  explicit StreamSource(std::unique_ptr<Stream> s) : s_(std::move(s)) {}
  TrialFormat format() const override { return kFormat; }
  const std::vector<std::string>& names() const override { return s_->names(); }
  double sample_rate_hz() const override { return s_->sample_rate_hz(); }
  StatusOr<size_t> Next(size_t n, Trial* chunk) override { return s_->Next(n, chunk); }
  Warnings TakeWarnings() override { return s_->TakeWarnings(); }
  size_t EstimatedFrames() const override { return s_->EstimatedFrames(); }

 protected:
  Stream* stream() { return s_.get(); }

 private:
  std::unique_ptr<Stream> s_;
};
// CSV: the stream's blocks too.
class CsvSource : public StreamSource<TrialCsvStream, TrialFormat::kCsv> {
 public:
  using StreamSource::StreamSource;
  TrialBlockReader* blocks() override { return stream()->Blocks(); }
};
using C3dSource = StreamSource<C3dTrialStream, TrialFormat::kC3d>;
using MatSource = StreamSource<MatTrialStream, TrialFormat::kMat>;

// Frames [*pos, *pos + n) of `trial` (all its columns) into `chunk`; *pos advanced.
size_t CopyFrames(const Trial& trial, size_t n, size_t* pos, Trial* chunk) {
  const size_t begin = *pos, end = std::min(trial.frames(), *pos + n);
  chunk->path = trial.path;
  chunk->names = trial.names;
  chunk->sample_rate_hz = trial.sample_rate_hz;
  chunk->columns.resize(trial.columns.size());
  for (size_t c = 0; c < trial.columns.size(); ++c)
    chunk->columns[c].assign(trial.columns[c].begin() + begin,
                             trial.columns[c].begin() + end);
  *pos = end;
  return end - begin;
}

// The whole trial, handed out in chunks.
class InMemorySource : public TrialSource {
 public:
  InMemorySource(TrialFormat format, Trial trial, Warnings warnings)
      : format_(format), trial_(std::move(trial)), warnings_(std::move(warnings)) {}
  TrialFormat format() const override { return format_; }
  const std::vector<std::string>& names() const override { return trial_.names; }
  double sample_rate_hz() const override { return trial_.sample_rate_hz; }
  StatusOr<size_t> Next(size_t n, Trial* chunk) override {
    return CopyFrames(trial_, n, &pos_, chunk);
  }
  Warnings TakeWarnings() override { return std::move(warnings_); }
  size_t EstimatedFrames() const override { return trial_.frames(); }

 private:
  TrialFormat format_;
  Trial trial_;
  Warnings warnings_;
  size_t pos_ = 0;
};

// A trial in memory, not owned, handed out in chunks.
class TrialViewSource : public TrialSource {
 public:
  explicit TrialViewSource(const Trial& trial) : trial_(trial) {}
  TrialFormat format() const override { return TrialFormat::kCsv; }
  const std::vector<std::string>& names() const override { return trial_.names; }
  double sample_rate_hz() const override { return trial_.sample_rate_hz; }
  StatusOr<size_t> Next(size_t n, Trial* chunk) override {
    return CopyFrames(trial_, n, &pos_, chunk);
  }
  Warnings TakeWarnings() override { return {}; }
  size_t EstimatedFrames() const override { return trial_.frames(); }

 private:
  const Trial& trial_;
  size_t pos_ = 0;
};

}  // namespace

std::unique_ptr<TrialSource> TrialSourceOf(const Trial& trial) {
  return std::make_unique<TrialViewSource>(trial);
}

const char* TrialFormatName(TrialFormat format) {
  switch (format) {
    case TrialFormat::kCsv:
      return "CSV";
    case TrialFormat::kMat:
      return "MAT";
    case TrialFormat::kC3d:
      return "C3D";
  }
  return "?";
}

StatusOr<TrialFormat> DetectTrialFormat(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return SystemFileError(path, "cannot open");
  uint8_t head[c3d::kBlockBytes];
  const size_t n = std::fread(head, 1, sizeof head, f);
  bool c3d = false;
  if (n == sizeof head && head[1] == c3d::kKey && head[0] >= 2) {
    // The parameter section's header (4 bytes) at block head[0].
    const size_t section = C3dParameterOffset(head);  // ≥ 512
    std::vector<uint8_t> bytes(section + 4, 0);
    std::memcpy(bytes.data(), head, sizeof head);
    if (std::fseek(f, static_cast<long>(section), SEEK_SET) == 0 &&
        std::fread(bytes.data() + section, 1, 4, f) == 4) {
      c3d = HasC3dSignature(bytes.data(), bytes.size());
    }
  }
  std::fclose(f);
  if (c3d) return TrialFormat::kC3d;
  // MAT v5/v7: a 116-byte text header "MATLAB 5.0 MAT-file, ..."; v7.3 (HDF5): the
  // same text in its 512-byte user block.
  if (n >= 6 && std::memcmp(head, "MATLAB", 6) == 0) return TrialFormat::kMat;
  const std::string ext = Extension(path);
  if (ext == ".csv") return TrialFormat::kCsv;
  if (ext == ".mat") return TrialFormat::kMat;
  if (ext == ".c3d") return TrialFormat::kC3d;  // refused by the reader, saying why
  return InputError(path,
                    "expected a trial file: CSV (.csv), MATLAB (.mat) or C3D (.c3d, or "
                    "any file with the C3D signature)");
}

StatusOr<std::unique_ptr<TrialSource>> OpenTrialSource(const std::string& path,
                                                       const TrialReadOptions& options) {
  StatusOr<TrialFormat> format = DetectTrialFormat(path);
  if (!format.ok()) return format.status();
  switch (*format) {
    case TrialFormat::kCsv: {
      StatusOr<std::unique_ptr<TrialCsvStream>> s = TrialCsvStream::Open(path, options);
      if (!s.ok()) return s.status();
      return std::unique_ptr<TrialSource>(new CsvSource(std::move(*s)));
    }
    case TrialFormat::kC3d: {
      StatusOr<std::unique_ptr<C3dTrialStream>> s = C3dTrialStream::Open(path, options);
      if (!s.ok()) return s.status();
      return std::unique_ptr<TrialSource>(new C3dSource(std::move(*s)));
    }
    case TrialFormat::kMat: {
      // Streamed when its columns are uncompressed v5 doubles, else held whole
      // (io/trial_mat.h).
      StatusOr<std::unique_ptr<MatTrialStream>> s = MatTrialStream::Open(path, options);
      if (!s.ok()) return s.status();
      if (*s != nullptr)
        return std::unique_ptr<TrialSource>(new MatSource(std::move(*s)));
      Warnings warnings;
      StatusOr<Trial> t = ReadTrialMat(path, options, &warnings);
      if (!t.ok()) return t.status();
      return std::unique_ptr<TrialSource>(
          new InMemorySource(TrialFormat::kMat, std::move(*t), std::move(warnings)));
    }
  }
  return InputError(path, "unknown trial format");
}

}  // namespace shct
