#pragma once
// The C3D parser behind io/c3d_reader.h, internal to io/: the bytes of a file or of
// memory (ByteSource), the header and parameter section read into C3dInfo
// (io/c3d_header.cc), then the data section decoded frame by frame into trial chunks
// (io/c3d_reader.cc).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "io/c3d_reader.h"
#include "io/trial_checks.h"

namespace shct {
namespace internal {

// Where bytes come from: a file (read on demand) or memory.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual size_t size() const = 0;
  // Copies up to n bytes at `offset` into out; returns the number copied.
  virtual size_t Read(size_t offset, size_t n, uint8_t* out) = 0;
};

// The bytes of the file at `path`, read on demand (io/c3d_reader.cc FileSource);
// errors name the file.
StatusOr<std::unique_ptr<ByteSource>> OpenC3dFile(const std::string& path);

class C3dParser {
 public:
  Status Open(std::unique_ptr<ByteSource> source,
              const std::string& name,
              const TrialReadOptions& options);
  StatusOr<size_t> Next(size_t max_rows, Trial* chunk);
  Warnings TakeWarnings();

  C3dInfo info;
  ColumnPlan plan;

  // Frames' invalid counts per point (for DescribeC3d), when count_gaps is set.
  bool count_gaps = false;
  std::vector<size_t> invalid_frames;

 private:
  // The header and the parameter section into `info` (io/c3d_header.cc), in steps:
  // the parameters, then the storage, scale, rates and analog layout, then the data
  // section and its frames, then the labels, units and analog scaling.
  struct HeaderWords;  // the header's fields the steps share
  Status ParseHeader();
  Status ReadParameters(uint8_t* header, size_t* section);
  Status ReadStorageAndRates(HeaderWords words);
  Status ReadFrames(HeaderWords words, size_t section);
  Status ReadLabelsAndScales();
  // The first number of parameter group:name, else `fallback`; "file: parameter g:n".
  double Number(const char* group, const char* name, double fallback) const;
  std::string Where(const char* group, const char* name) const;
  Status BuildPlan();
  // Decodes point frame `frame` into points[3 × kept points] (NaN when invalid) and
  // analog[analog_per_frame × kept channels]; `count`: add its invalid points to
  // invalid_frames (count_gaps; once per frame).
  Status DecodeFrame(size_t frame, bool count, double* points, double* analog);
  Status Fail(const Status& s) {
    failed_ = s;
    return s;
  }
  std::vector<double> Continued(const std::string& group,
                                const std::string& name,
                                size_t n,
                                double fill) const;
  std::vector<std::string> ContinuedStrings(const std::string& group,
                                            const std::string& name,
                                            size_t n) const;

  std::unique_ptr<ByteSource> source_;
  std::string file_;
  TrialReadOptions options_;
  bool analog_unsigned_ = false;
  double int_point_scale_ = 1.0;     // mm per count is this × unit factor
  std::vector<double> point_to_mm_;  // per point
  // Kept columns: per point coordinate / analog channel, its kept index or −1.
  std::vector<int> point_kept_;      // 3 per point
  std::vector<int> analog_kept_;     // per channel
  std::vector<size_t> kept_points_;  // points with at least one kept coordinate
  std::vector<size_t> kept_analog_;  // channels kept
  std::vector<uint8_t> buffer_;
  size_t buffer_first_ = 0, buffer_frames_ = 0;  // frames held in buffer_
  size_t next_row_ = 0;                          // first row of the next chunk
  bool done_ = false;
  // A batch of decoded frames: points of frames f … f + m (one look-ahead), analog of
  // f … f + m − 1.
  std::vector<double> batch_points_, batch_analog_, scratch_analog_;
  std::vector<double> weight_;  // s / k for s = 0 … k − 1 (marker interpolation)
  std::unique_ptr<Trackers> trackers_;
  size_t rows_out_ = 0;
  double t_last_ = 0.0;
  Warnings warnings_;
  bool warned_ignored_ = false;
  Status failed_;
};

}  // namespace internal
}  // namespace shct
