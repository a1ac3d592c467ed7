// Kinematics CSV (SPEC §5.5); see io/kinematics_csv.h.
#include "io/kinematics_csv.h"

#include <glog/logging.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>

#include "io/trial_checks.h"
#include "io/trial_csv.h"

namespace shct {
namespace {

constexpr size_t kFlushBytes = size_t{1} << 20;
constexpr size_t kChunkFrames = size_t{1} << 16;

// Fraction digits of each column in KinematicsNumberFormat::kFixed: t 0.1 µs, ω̇ 1e-4
// rad/s², a₀ − g 1e-3 mm/s², ω 1e-7 rad/s — each at least 10⁴ below what a helmet
// resolves (the simulated default helmet: ~0.1 rad/s², ~20 mm/s², ~4e-4 rad/s rms).
constexpr int kFixedDecimals[10] = {7, 4, 4, 4, 3, 3, 3, 7, 7, 7};
constexpr double kPow10[10] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};

// Hand-written (no library formats a double to fixed decimals this fast): the value
// rounded to `decimals` fraction digits as a scaled integer, printed with std::to_chars
// on integers, trailing zeros of the fraction dropped. Values too large for the scaled
// integer fall back to the shortest round-trip form.
char* WriteFixed(char* p, char* end, double v, int decimals) {
  const double scaled = v * kPow10[decimals];
  if (!(std::abs(scaled) < 9.0e18)) return std::to_chars(p, end, v).ptr;
  int64_t n = std::llround(scaled);
  if (n < 0) {
    *p++ = '-';
    n = -n;
  }
  const uint64_t unit = static_cast<uint64_t>(kPow10[decimals]);
  const uint64_t whole = static_cast<uint64_t>(n) / unit;
  uint64_t frac = static_cast<uint64_t>(n) % unit;
  p = std::to_chars(p, end, whole).ptr;
  if (frac == 0) return p;
  int digits = decimals;
  while (frac % 10 == 0) {
    frac /= 10;
    --digits;
  }
  *p++ = '.';
  for (int i = digits - 1; i >= 0; --i) {
    p[i] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  return p + digits;
}

}  // namespace

const std::array<const char*, 10> kKinematicsColumns = {
    "t", "wdot_x", "wdot_y", "wdot_z", "a_x", "a_y", "a_z", "w_x", "w_y", "w_z"};

const char* const kSaturatedColumn = "saturated";

const std::array<const char*, 9> kKinematicsSigmaColumns = {
    "sigma_wdot_x", "sigma_wdot_y", "sigma_wdot_z", "sigma_a_x", "sigma_a_y",
    "sigma_a_z",    "sigma_w_x",    "sigma_w_y",    "sigma_w_z"};

const std::array<const char*, 27> kKinematicsSigmaSplitColumns = {
    "sigma_cal_wdot_x", "sigma_cal_wdot_y",   "sigma_cal_wdot_z",   "sigma_cal_a_x",
    "sigma_cal_a_y",    "sigma_cal_a_z",      "sigma_cal_w_x",      "sigma_cal_w_y",
    "sigma_cal_w_z",    "sigma_noise_wdot_x", "sigma_noise_wdot_y", "sigma_noise_wdot_z",
    "sigma_noise_a_x",  "sigma_noise_a_y",    "sigma_noise_a_z",    "sigma_noise_w_x",
    "sigma_noise_w_y",  "sigma_noise_w_z",    "corr_cal_wdot_xy",   "corr_cal_wdot_xz",
    "corr_cal_wdot_yz", "corr_cal_a_xy",      "corr_cal_a_xz",      "corr_cal_a_yz",
    "corr_cal_w_xy",    "corr_cal_w_xz",      "corr_cal_w_yz"};

Status KinematicsCsvWriter::Open(const std::string& path,
                                 KinematicsNumberFormat format,
                                 bool saturated_column,
                                 bool sigma_columns,
                                 bool sigma_split_columns,
                                 const std::vector<std::string>& comments) {
  CHECK(sigma_columns || !sigma_split_columns)
      << "KinematicsCsvWriter: split columns without the σ columns";
  path_ = path;
  format_ = format;
  saturated_column_ = saturated_column;
  sigma_columns_ = sigma_columns;
  sigma_split_columns_ = sigma_split_columns;
  buffer_.clear();
  problem_.clear();
  rows_ = 0;
  open_ = false;
  SHCT_RETURN_IF_ERROR(out_.Open(path));
  open_ = true;
  buffer_.reserve(kFlushBytes + 1024);
  for (std::string line : comments) {
    std::replace(line.begin(), line.end(), '\n', ' ');
    std::replace(line.begin(), line.end(), '\r', ' ');
    buffer_ += "# " + line + "\n";
  }
  for (size_t i = 0; i < kKinematicsColumns.size(); ++i) {
    if (i > 0) buffer_ += ',';
    buffer_ += kKinematicsColumns[i];
  }
  if (saturated_column_) {
    buffer_ += ',';
    buffer_ += kSaturatedColumn;
  }
  if (sigma_columns_) {
    for (const char* name : kKinematicsSigmaColumns) {
      buffer_ += ',';
      buffer_ += name;
    }
  }
  if (sigma_split_columns_) {
    for (const char* name : kKinematicsSigmaSplitColumns) {
      buffer_ += ',';
      buffer_ += name;
    }
  }
  buffer_ += '\n';
  return Status::Ok();
}

void KinematicsCsvWriter::Append(const KinematicsSample& s,
                                 int saturated,
                                 const double* sigma,
                                 const double* split) {
  CHECK(open_) << "KinematicsCsvWriter::Append before a successful Open";
  const double v[10] = {s.t,     s.wdot.x(), s.wdot.y(), s.wdot.z(), s.a.x(),
                        s.a.y(), s.a.z(),    s.w.x(),    s.w.y(),    s.w.z()};
  if (problem_.empty()) {
    for (int i = 0; i < 10; ++i) {
      if (!std::isfinite(v[i])) {
        problem_ = "frame " + std::to_string(rows_) + " has " + kKinematicsColumns[i] +
                   " = " + internal::FormatNumber(v[i]);
        break;
      }
    }
    for (int i = 0; sigma_columns_ && problem_.empty() && i < 9; ++i) {
      CHECK(sigma != nullptr) << "KinematicsCsvWriter: σ columns opened, none given";
      if (!(std::isfinite(sigma[i]) && sigma[i] >= 0.0)) {
        problem_ = "frame " + std::to_string(rows_) + " has " +
                   kKinematicsSigmaColumns[i] + " = " + internal::FormatNumber(sigma[i]);
      }
    }
    for (int i = 0; sigma_split_columns_ && problem_.empty() && i < 27; ++i) {
      CHECK(split != nullptr) << "KinematicsCsvWriter: split columns opened, none given";
      const bool ok = std::isfinite(split[i]) &&
                      (i < 18 ? split[i] >= 0.0 : std::abs(split[i]) <= 1.0);
      if (!ok) {
        problem_ = "frame " + std::to_string(rows_) + " has " +
                   kKinematicsSigmaSplitColumns[i] + " = " +
                   internal::FormatNumber(split[i]);
      }
    }
    if (problem_.empty() && rows_ > 0 && !(s.t > last_t_)) {
      problem_ = "frame " + std::to_string(rows_) +
                 " has t = " + internal::FormatNumber(s.t) + " s, not after " +
                 internal::FormatNumber(last_t_) + " s";
    }
  }
  last_t_ = s.t;
  char row[47 * 32 + 1];
  char* p = row;
  for (int i = 0; i < 10; ++i) {
    if (i > 0) *p++ = ',';
    p = format_ == KinematicsNumberFormat::kFixed
            ? WriteFixed(p, p + 32, v[i], kFixedDecimals[i])
            : std::to_chars(p, p + 32, v[i]).ptr;
  }
  if (saturated_column_) {
    *p++ = ',';
    p = std::to_chars(p, p + 32, saturated).ptr;
  }
  if (sigma_columns_) {
    for (int i = 0; i < 9; ++i) {
      *p++ = ',';
      p = format_ == KinematicsNumberFormat::kFixed
              ? WriteFixed(p, p + 32, sigma[i], kFixedDecimals[i + 1])
              : std::to_chars(p, p + 32, sigma[i]).ptr;
    }
  }
  if (sigma_split_columns_) {
    for (int i = 0; i < 27; ++i) {
      *p++ = ',';
      // σ as their quantity's column; correlations to 1e-6.
      const int decimals = i < 18 ? kFixedDecimals[1 + i % 9] : 6;
      p = format_ == KinematicsNumberFormat::kFixed
              ? WriteFixed(p, p + 32, split[i], decimals)
              : std::to_chars(p, p + 32, split[i]).ptr;
    }
  }
  *p++ = '\n';
  buffer_.append(row, p);
  ++rows_;
  if (buffer_.size() >= kFlushBytes) Flush();
}

void KinematicsCsvWriter::Flush() {
  out_.stream().write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  buffer_.clear();
}

Status KinematicsCsvWriter::Commit() {
  if (!open_) return Status::Error(path_ + ": kinematics output was not opened");
  open_ = false;
  if (!problem_.empty()) {
    out_.Abandon();
    return Status::Error(path_ + ": not written: " + problem_);
  }
  if (rows_ < 2) {
    out_.Abandon();
    return Status::Error(path_ + ": not written: " + std::to_string(rows_) +
                         " frame(s), a kinematics file needs at least 2");
  }
  Flush();
  return out_.Commit();
}

Status WriteKinematicsCsv(const std::string& path,
                          const KinematicsSeries& series,
                          ProgressMeter* progress) {
  KinematicsCsvWriter writer;
  SHCT_RETURN_IF_ERROR(writer.Open(path));
  for (size_t f = 0; f < series.size(); ++f) {
    writer.Append(series[f]);
    if (progress != nullptr && (f & 0xfff) == 0xfff) progress->Update(f + 1);
  }
  if (progress != nullptr) progress->Update(series.size());
  return writer.Commit();
}

StatusOr<std::vector<std::string>> ReadKinematicsCsvComments(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(path + ": cannot open");
  std::vector<std::string> out;
  bool first = true;
  for (std::string line; std::getline(in, line);) {
    if (first && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);  // BOM
    first = false;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;  // blank
    if (line[0] != '#') break;                                         // the header
    size_t from = 1;
    if (from < line.size() && line[from] == ' ') ++from;
    out.push_back(line.substr(from));
  }
  return out;
}

StatusOr<KinematicsSeries> ReadKinematicsCsv(const std::string& path,
                                             double max_time_jitter,
                                             std::vector<int>* saturated,
                                             KinematicsSeries* sigma,
                                             KinematicsSigmaSplit* split) {
  if (saturated != nullptr) saturated->clear();
  if (sigma != nullptr) sigma->clear();
  if (split != nullptr) *split = KinematicsSigmaSplit();
  TrialReadOptions options;
  options.required_columns.assign(kKinematicsColumns.begin(), kKinematicsColumns.end());
  options.wanted_columns = options.required_columns;
  // The optional extra column (header), kept when asked for and present.
  if (saturated != nullptr) options.wanted_columns.push_back(kSaturatedColumn);
  if (sigma != nullptr) {
    options.wanted_columns.insert(options.wanted_columns.end(),
                                  kKinematicsSigmaColumns.begin(),
                                  kKinematicsSigmaColumns.end());
  }
  if (split != nullptr) {
    options.wanted_columns.insert(options.wanted_columns.end(),
                                  kKinematicsSigmaSplitColumns.begin(),
                                  kKinematicsSigmaSplitColumns.end());
  }
  // wdot_x, a_x, ... look like marker coordinates to ClassifyColumn: no gaps here.
  options.finite_columns = options.required_columns;
  options.max_time_jitter = max_time_jitter;
  StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(path, options);
  if (!stream.ok()) return stream.status();
  int index[10];
  for (int i = 0; i < 10; ++i) {
    const auto& names = (*stream)->names();
    index[i] = static_cast<int>(
        std::find(names.begin(), names.end(), kKinematicsColumns[i]) - names.begin());
    CHECK_LT(index[i], static_cast<int>(names.size()));  // required, so present
  }
  int saturated_index = -1;
  if (saturated != nullptr) {
    const auto& names = (*stream)->names();
    const auto it = std::find(names.begin(), names.end(), kSaturatedColumn);
    if (it != names.end()) saturated_index = static_cast<int>(it - names.begin());
  }
  // The σ columns: all nine or none.
  int sigma_index[9];
  bool with_sigma = false;
  if (sigma != nullptr) {
    const auto& names = (*stream)->names();
    std::string present, missing;
    for (int i = 0; i < 9; ++i) {
      const auto it = std::find(names.begin(), names.end(), kKinematicsSigmaColumns[i]);
      sigma_index[i] = static_cast<int>(it - names.begin());
      std::string& list = it != names.end() ? present : missing;
      list += (list.empty() ? "" : ", ") + std::string(kKinematicsSigmaColumns[i]);
    }
    if (!present.empty() && !missing.empty()) {
      return Status::Error(path + ": has " + present + " but not " + missing +
                           " (the per-frame sigma columns come all nine or none)");
    }
    with_sigma = missing.empty();
  }
  // The split columns: all 27 or none.
  int split_index[27];
  bool with_split = false;
  if (split != nullptr) {
    const auto& names = (*stream)->names();
    std::string present, missing;
    for (int i = 0; i < 27; ++i) {
      const auto it =
          std::find(names.begin(), names.end(), kKinematicsSigmaSplitColumns[i]);
      split_index[i] = static_cast<int>(it - names.begin());
      std::string& list = it != names.end() ? present : missing;
      if (list.size() < 200)
        list += (list.empty() ? "" : ", ") + std::string(kKinematicsSigmaSplitColumns[i]);
    }
    if (!present.empty() && !missing.empty()) {
      return Status::Error(path + ": has " + present + " but not " + missing +
                           " (the sigma_cal_*, sigma_noise_*, corr_cal_* columns come "
                           "all 27 or none)");
    }
    with_split = missing.empty();
  }
  KinematicsSeries series;
  Trial chunk;
  for (;;) {
    StatusOr<size_t> n = (*stream)->Next(kChunkFrames, &chunk);
    if (!n.ok()) return n.status();
    if (*n == 0) break;
    const auto col = [&](int i) -> const std::vector<double>& {
      return chunk.columns[index[i]];
    };
    for (size_t f = 0; f < *n; ++f) {
      KinematicsSample s;
      s.t = col(0)[f];
      s.wdot = Eigen::Vector3d(col(1)[f], col(2)[f], col(3)[f]);
      s.a = Eigen::Vector3d(col(4)[f], col(5)[f], col(6)[f]);
      s.w = Eigen::Vector3d(col(7)[f], col(8)[f], col(9)[f]);
      if (saturated_index >= 0) {
        const double n = chunk.columns[saturated_index][f];
        if (!(n >= 0.0 && n <= 1e9 && n == std::floor(n))) {
          return Status::Error(path + ": frame " + std::to_string(series.size()) + ": " +
                               kSaturatedColumn + " = " + internal::FormatNumber(n) +
                               ", expected a count of channels (an integer >= 0)");
        }
        saturated->push_back(static_cast<int>(n));
      }
      if (with_sigma) {
        double v[9];
        for (int i = 0; i < 9; ++i) {
          v[i] = chunk.columns[sigma_index[i]][f];
          if (!(std::isfinite(v[i]) && v[i] >= 0.0)) {
            return Status::Error(path + ": frame " + std::to_string(series.size()) +
                                 ": " + kKinematicsSigmaColumns[i] + " = " +
                                 internal::FormatNumber(v[i]) +
                                 ", expected a standard deviation (finite, >= 0)");
          }
        }
        KinematicsSample e;
        e.t = s.t;
        e.wdot = Eigen::Vector3d(v[0], v[1], v[2]);
        e.a = Eigen::Vector3d(v[3], v[4], v[5]);
        e.w = Eigen::Vector3d(v[6], v[7], v[8]);
        sigma->push_back(e);
      }
      if (with_split) {
        double v[27];
        for (int i = 0; i < 27; ++i) {
          v[i] = chunk.columns[split_index[i]][f];
          const bool ok =
              std::isfinite(v[i]) && (i < 18 ? v[i] >= 0.0 : std::abs(v[i]) <= 1.0);
          if (!ok) {
            return Status::Error(
                path + ": frame " + std::to_string(series.size()) + ": " +
                kKinematicsSigmaSplitColumns[i] + " = " + internal::FormatNumber(v[i]) +
                (i < 18 ? ", expected a standard deviation (finite, >= 0)"
                        : ", expected a correlation coefficient (in [-1, 1])"));
          }
        }
        KinematicsSeries* parts[3] = {&split->calibration, &split->noise,
                                      &split->correlation};
        for (int k = 0; k < 3; ++k) {
          KinematicsSample e;
          e.t = s.t;
          e.wdot = Eigen::Vector3d(v[9 * k], v[9 * k + 1], v[9 * k + 2]);
          e.a = Eigen::Vector3d(v[9 * k + 3], v[9 * k + 4], v[9 * k + 5]);
          e.w = Eigen::Vector3d(v[9 * k + 6], v[9 * k + 7], v[9 * k + 8]);
          parts[k]->push_back(e);
        }
      }
      series.push_back(s);
    }
  }
  return series;
}

}  // namespace shct
