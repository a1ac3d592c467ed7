// Trial CSV writer (SPEC §5.1); see io/trial_csv.h.
#include <glog/logging.h>

#include <charconv>
#include <cmath>

#include "core/format.h"
#include "io/atomic_file.h"
#include "io/trial_checks.h"
#include "io/trial_csv.h"

namespace shct {

Status WriteTrialCsv(const std::string& path,
                     const Trial& trial,
                     const std::vector<std::string>& comments) {
  CHECK_EQ(trial.names.size(), trial.columns.size()) << path;
  const size_t frames = trial.frames();
  std::vector<char> may_gap(trial.names.size());
  for (size_t k = 0; k < trial.names.size(); ++k) {
    CHECK_EQ(trial.columns[k].size(), frames) << path << " column " << trial.names[k];
    const std::string& name = trial.names[k];
    if (name.empty() || name.find_first_of(",\r\n\"") != std::string::npos ||
        name.front() == '#') {
      return Status::Error(path + ": column name '" + name +
                           "' cannot be written in a CSV header");
    }
    may_gap[k] = ColumnMayHaveGaps(ClassifyColumn(name)) ? 1 : 0;
    for (size_t i = 0; i < frames; ++i) {
      const double v = trial.columns[k][i];
      if (!std::isfinite(v) && !(may_gap[k] && std::isnan(v))) {
        return Status::Error(path + ": not written: column '" + name + "' frame " +
                             std::to_string(i) + " holds " + internal::FormatNumber(v) +
                             " (only marker coordinates may have gaps)");
      }
    }
  }
  AtomicOutputFile out;
  SHCT_RETURN_IF_ERROR(out.Open(path));
  std::string buf;
  for (const std::string& comment : comments) {
    size_t start = 0;
    for (;;) {
      const size_t nl = comment.find('\n', start);
      buf += "# ";
      buf.append(comment, start,
                 nl == std::string::npos ? std::string::npos : nl - start);
      buf += '\n';
      if (nl == std::string::npos) break;
      start = nl + 1;
    }
  }
  for (size_t k = 0; k < trial.names.size(); ++k) {
    if (k > 0) buf += ',';
    buf += trial.names[k];
  }
  buf += '\n';
  constexpr size_t kFlushBytes = size_t{1} << 20;
  buf.reserve(kFlushBytes + 4096);
  char number[32];
  for (size_t i = 0; i < frames; ++i) {
    for (size_t k = 0; k < trial.columns.size(); ++k) {
      if (k > 0) buf += ',';
      const double v = trial.columns[k][i];
      if (std::isnan(v)) continue;  // a marker gap: empty field
      const std::to_chars_result r = std::to_chars(number, number + sizeof(number), v);
      buf.append(number, r.ptr);
    }
    buf += '\n';
    if (buf.size() >= kFlushBytes) {
      out.stream().write(buf.data(), static_cast<std::streamsize>(buf.size()));
      buf.clear();
    }
  }
  out.stream().write(buf.data(), static_cast<std::streamsize>(buf.size()));
  return out.Commit();
}

}  // namespace shct
