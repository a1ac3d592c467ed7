// Kinematics CSV (SPEC §5.5); see io/kinematics_csv.h.
#include "io/kinematics_csv.h"

#include <fcntl.h>
#include <glog/logging.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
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
// The consistency χ² to 1e-3 (its values are a few to ~100 per frame).
constexpr int kConsistencyDecimals = 3;
constexpr double kPow10[10] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};

// "00" "01" … "99": two decimal digits at a time.
constexpr char kDigitPairs[201] =
    "0001020304050607080910111213141516171819202122232425262728293031323334353637383940"
    "4142434445464748495051525354555657585960616263646566676869707172737475767778798081"
    "828384858687888990919293949596979899";

// The 8 decimal digits of x < 10⁸, most significant first, as the bytes of a
// little-endian uint64 (SWAR: two 4-digit halves in 32-bit lanes, each split into
// 2-digit pairs in 16-bit lanes, each into digits in bytes; every split a multiply and
// a shift, exact over its lane's range: ⌊x·10486 / 2²⁰⌋ = ⌊x / 100⌋ for x < 10⁴,
// ⌊x·103 / 2¹⁰⌋ = ⌊x / 10⌋ for x < 100; no lane overflows into the next).
inline uint64_t EightDigits(uint64_t x) {
  uint64_t v = (x / 10000) | ((x % 10000) << 32);
  uint64_t q = ((v * 10486) >> 20) & 0x0000007F0000007FULL;
  v = q | ((v - q * 100) << 16);
  q = ((v * 103) >> 10) & 0x000F000F000F000FULL;
  v = q | ((v - q * 10) << 8);
  return v | 0x3030303030303030ULL;
}

constexpr uint64_t kDigitZeros = 0x3030303030303030ULL;  // "00000000"

// The general case of WriteFixed (any whole part; before the fast path below, the
// whole formatter): the digits of u, right-aligned at digits + 24, at least decimals +
// 1 of them; then copied in fixed-size moves (no library call for a variable length):
// the bytes past a part's end are garbage that the next part, or the next value,
// overwrites. At most 1 + 24 or 1 + 19 − decimals + 1 + 12 bytes are touched: within
// the 32 the caller leaves a value (FormatRow; kFixedDecimals ≥ 3), and digits has 24
// more to read.
__attribute__((noinline)) char* WriteFixedDigits(char* p, uint64_t u, int decimals) {
  char digits[48];
  char* const right = digits + 24;
  char* q = right;
  while (u >= 100) {
    q -= 2;
    std::memcpy(q, kDigitPairs + 2 * (u % 100), 2);
    u /= 100;
  }
  if (u >= 10) {
    q -= 2;
    std::memcpy(q, kDigitPairs + 2 * u, 2);
  } else {
    *--q = static_cast<char>('0' + u);
  }
  while (right - q < decimals + 1) *--q = '0';
  const int whole = static_cast<int>(right - q) - decimals;
  std::memcpy(p, q, 24);
  p += whole;
  const char* fraction = q + whole;
  int kept = decimals;
  while (kept > 0 && fraction[kept - 1] == '0') --kept;
  if (kept > 0) {
    *p = '.';
    std::memcpy(p + 1, fraction, 12);  // decimals ≤ 12: within the value's 32 bytes
    p += kept + 1;
  }
  return p;
}

// The fast path for kDecimals ≤ 8 and a whole part below 10⁸ (every value of a
// helmet's kinematics): below 10⁸ scaled (ω̇ below 10⁴ rad/s², a₀ − g below 10⁵ mm/s²,
// ω below 10 rad/s) all the digits as 8 at once (EightDigits), else whole and fraction
// apart by a division by a constant, each as 8 digits; the whole part's leading zeros
// and the fraction's trailing ones counted from the digits' bits, and both moved 8
// bytes at a time (at most 1 + 8 + 1 + 8 bytes touched, within the value's 32).
template <int kDecimals>
inline char* WriteFixedFast(char* p, uint64_t u) {
  static_assert(kDecimals >= 1 && kDecimals <= 8, "8 fraction digits at most");
  constexpr uint64_t kUnit = static_cast<uint64_t>(kPow10[kDecimals]);
  constexpr uint64_t kLeft = static_cast<uint64_t>(kPow10[8 - kDecimals]);
  if (kDecimals < 8 && u < 100000000) {
    // All the digits in one EightDigits: the whole part is bytes [0, kWhole), the
    // fraction bytes [kWhole, 8). Leading zeros of the whole part (keeping its last
    // digit: the bit in its byte kWhole − 1), trailing ones of the fraction.
    constexpr int kWhole = 8 - kDecimals;
    const uint64_t w = EightDigits(u);
    const uint64_t z = w - kDigitZeros;
    const int lead = __builtin_ctzll(z | (uint64_t{1} << (8 * kWhole - 8))) >> 3;
    const uint64_t shown = w >> (8 * lead);
    std::memcpy(p, &shown, 8);
    p += kWhole - lead;
    const uint64_t fz = z >> (8 * kWhole);  // the fraction's digits, low bytes
    if (fz == 0) return p;
    const int trail = (__builtin_clzll(fz) >> 3) - kWhole;
    const uint64_t f = w >> (8 * kWhole);
    *p = '.';
    std::memcpy(p + 1, &f, 8);
    return p + 1 + (kDecimals - trail);
  }
  const uint64_t whole = u / kUnit, frac = u % kUnit;
  if (__builtin_expect(whole >= 100000000, 0)) return WriteFixedDigits(p, u, kDecimals);
  // Leading zero digits (low bytes) of the whole part; "0" keeps one (the bit at 56).
  const uint64_t w = EightDigits(whole);
  const int lead = __builtin_ctzll((w - kDigitZeros) | (uint64_t{1} << 56)) >> 3;
  const uint64_t shown = w >> (8 * lead);
  std::memcpy(p, &shown, 8);
  p += 8 - lead;
  if (frac == 0) return p;
  // The fraction left-aligned in 8 digits; its trailing zeros are the high bytes.
  const uint64_t f = EightDigits(frac * kLeft);
  const int trail = __builtin_clzll(f - kDigitZeros) >> 3;
  *p = '.';
  std::memcpy(p + 1, &f, 8);
  return p + 1 + (8 - trail);
}

// Hand-written (no library formats a double to fixed decimals this fast): the value
// rounded to kDecimals fraction digits as a scaled integer, its digits printed (8 at
// a time on the fast path), trailing zeros of the fraction dropped, no sign for a value
// that rounds to 0. Values too large for the scaled integer fall back to the shortest
// round-trip form. Inlined with its decimals known (FormatRow): no call, no branch on
// the sign. (Before issue 19 the same digits came from std::llround, std::to_chars on
// the whole part and a digit loop on the fraction; tests/io/kinematics_csv_rows_test.cc
// holds the two to the same bytes.)
template <int kDecimals>
inline __attribute__((always_inline)) char* WriteFixedAt(char* p, double v) {
  const double scaled = v * kPow10[kDecimals];
  if (__builtin_expect(!(std::abs(scaled) < 9.0e18), 0))
    return std::to_chars(p, p + 32, v).ptr;
  // std::llround (half away from zero) without the library call: truncate, then step
  // by one where the dropped fraction is at least ½. `scaled − n` is exact: below 2⁵³
  // n and scaled share their binade's leading bits (Sterbenz), above it scaled is an
  // integer and n equals it.
  int64_t n = static_cast<int64_t>(scaled);
  const double rest = scaled - static_cast<double>(n);
  n += static_cast<int64_t>(rest >= 0.5) - static_cast<int64_t>(rest <= -0.5);
  // The sign without a branch (signs of kinematics are random): '-' always written,
  // kept only for n < 0.
  *p = '-';
  p += n < 0;
  const uint64_t u = n < 0 ? static_cast<uint64_t>(-n) : static_cast<uint64_t>(n);
#if __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  if constexpr (kDecimals <= 8) return WriteFixedFast<kDecimals>(p, u);
#endif
  return WriteFixedDigits(p, u, kDecimals);  // EightDigits' bytes are little-endian
}

// The same for decimals known at run time (the σ and split columns).
char* WriteFixed(char* p, double v, int decimals) {
  switch (decimals) {
    case 3:
      return WriteFixedAt<3>(p, v);
    case 4:
      return WriteFixedAt<4>(p, v);
    case 6:
      return WriteFixedAt<6>(p, v);
    case 7:
      return WriteFixedAt<7>(p, v);
    default:
      break;
  }
  const double scaled = v * kPow10[decimals];
  if (!(std::abs(scaled) < 9.0e18)) return std::to_chars(p, p + 32, v).ptr;
  int64_t n = static_cast<int64_t>(scaled);
  const double rest = scaled - static_cast<double>(n);
  n += static_cast<int64_t>(rest >= 0.5) - static_cast<int64_t>(rest <= -0.5);
  if (n < 0) {
    *p++ = '-';
    n = -n;
  }
  return WriteFixedDigits(p, static_cast<uint64_t>(n), decimals);
}

// The ten values of a kFixed row, each with its column's decimals (kFixedDecimals),
// comma-separated.
inline char* WriteFixedValues(char* p, const double* v) {
  p = WriteFixedAt<7>(p, v[0]);
  *p++ = ',';
  p = WriteFixedAt<4>(p, v[1]);
  *p++ = ',';
  p = WriteFixedAt<4>(p, v[2]);
  *p++ = ',';
  p = WriteFixedAt<4>(p, v[3]);
  *p++ = ',';
  p = WriteFixedAt<3>(p, v[4]);
  *p++ = ',';
  p = WriteFixedAt<3>(p, v[5]);
  *p++ = ',';
  p = WriteFixedAt<3>(p, v[6]);
  *p++ = ',';
  p = WriteFixedAt<7>(p, v[7]);
  *p++ = ',';
  p = WriteFixedAt<7>(p, v[8]);
  *p++ = ',';
  return WriteFixedAt<7>(p, v[9]);
}
static_assert(kFixedDecimals[0] == 7 && kFixedDecimals[1] == 4 &&
                  kFixedDecimals[2] == 4 && kFixedDecimals[3] == 4 &&
                  kFixedDecimals[4] == 3 && kFixedDecimals[5] == 3 &&
                  kFixedDecimals[6] == 3 && kFixedDecimals[7] == 7 &&
                  kFixedDecimals[8] == 7 && kFixedDecimals[9] == 7,
              "WriteFixedValues: the decimals of kFixedDecimals");

// The row's ten values in kKinematicsColumns' order.
struct RowValues {
  double v[10];
  explicit RowValues(const KinematicsSample& s)
      : v{s.t,     s.wdot.x(), s.wdot.y(), s.wdot.z(), s.a.x(),
          s.a.y(), s.a.z(),    s.w.x(),    s.w.y(),    s.w.z()} {}
};

// What makes a row unreadable, after "frame N" ("" if nothing): a non-finite value, a
// negative or non-finite σ; the t order is checked by the callers.
std::string RowValueProblem(const RowValues& r,
                            bool sigma_columns,
                            const double* sigma,
                            bool split_columns,
                            const double* split,
                            bool consistency_column,
                            double chi2) {
  for (int i = 0; i < 10; ++i) {
    if (!std::isfinite(r.v[i]))
      return std::string(" has ") + kKinematicsColumns[i] + " = " +
             internal::FormatNumber(r.v[i]);
  }
  for (int i = 0; sigma_columns && i < 9; ++i) {
    CHECK(sigma != nullptr) << "KinematicsCsvWriter: σ columns opened, none given";
    if (!(std::isfinite(sigma[i]) && sigma[i] >= 0.0))
      return std::string(" has ") + kKinematicsSigmaColumns[i] + " = " +
             internal::FormatNumber(sigma[i]);
  }
  // The split columns: σ ≥ 0 (18), then correlations in [−1, 1] (9).
  for (int i = 0; split_columns && i < 27; ++i) {
    CHECK(split != nullptr) << "KinematicsCsvWriter: split columns opened, none given";
    const bool ok =
        std::isfinite(split[i]) && (i < 18 ? split[i] >= 0.0 : std::abs(split[i]) <= 1.0);
    if (!ok)
      return std::string(" has ") + kKinematicsSigmaSplitColumns[i] + " = " +
             internal::FormatNumber(split[i]);
  }
  if (consistency_column && !(std::isfinite(chi2) && chi2 >= 0.0))
    return std::string(" has ") + kConsistencyColumn + " = " +
           internal::FormatNumber(chi2);
  return "";
}

std::string TimeProblem(double t, double last_t) {
  return " has t = " + internal::FormatNumber(t) + " s, not after " +
         internal::FormatNumber(last_t) + " s";
}

// One row's text at p (at most kMaxRowBytes), its end returned.
constexpr size_t kMaxRowBytes = 48 * 32 + 1;
char* FormatRow(char* p,
                KinematicsNumberFormat format,
                bool saturated_column,
                bool sigma_columns,
                bool split_columns,
                bool consistency_column,
                const RowValues& r,
                int saturated,
                const double* sigma,
                const double* split,
                double chi2) {
  if (format == KinematicsNumberFormat::kFixed) {
    p = WriteFixedValues(p, r.v);
  } else {
    for (int i = 0; i < 10; ++i) {
      if (i > 0) *p++ = ',';
      p = std::to_chars(p, p + 32, r.v[i]).ptr;
    }
  }
  if (saturated_column) {
    *p++ = ',';
    if (static_cast<unsigned>(saturated) < 10) {  // a count of channels: one digit
      *p++ = static_cast<char>('0' + saturated);
    } else {
      p = std::to_chars(p, p + 32, saturated).ptr;
    }
  }
  if (sigma_columns) {
    for (int i = 0; i < 9; ++i) {
      *p++ = ',';
      p = format == KinematicsNumberFormat::kFixed
              ? WriteFixed(p, sigma[i], kFixedDecimals[i + 1])
              : std::to_chars(p, p + 32, sigma[i]).ptr;
    }
  }
  if (split_columns) {
    for (int i = 0; i < 27; ++i) {
      *p++ = ',';
      // σ as their quantity's column; correlations to 1e-6.
      const int decimals = i < 18 ? kFixedDecimals[1 + i % 9] : 6;
      p = format == KinematicsNumberFormat::kFixed
              ? WriteFixed(p, split[i], decimals)
              : std::to_chars(p, p + 32, split[i]).ptr;
    }
  }
  if (consistency_column) {
    *p++ = ',';
    p = format == KinematicsNumberFormat::kFixed
            ? WriteFixed(p, chi2, kConsistencyDecimals)
            : std::to_chars(p, p + 32, chi2).ptr;
  }
  *p++ = '\n';
  return p;
}

}  // namespace

const std::array<const char*, 10> kKinematicsColumns = {
    "t", "wdot_x", "wdot_y", "wdot_z", "a_x", "a_y", "a_z", "w_x", "w_y", "w_z"};

const char* const kSaturatedColumn = "saturated";

const char* const kConsistencyColumn = "consistency_chi2";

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
                                 const std::vector<std::string>& comments,
                                 bool consistency_column,
                                 size_t reserved_comment_bytes) {
  CHECK(sigma_columns || !sigma_split_columns)
      << "KinematicsCsvWriter: split columns without the σ columns";
  path_ = path;
  format_ = format;
  saturated_column_ = saturated_column;
  sigma_columns_ = sigma_columns;
  sigma_split_columns_ = sigma_split_columns;
  consistency_column_ = consistency_column;
  CHECK(reserved_comment_bytes == 0 || reserved_comment_bytes >= 3)
      << "KinematicsCsvWriter: a reserved comment line holds at least \"#\\n\"";
  reserved_bytes_ = reserved_comment_bytes;
  reserved_text_.clear();
  buffer_.clear();
  problem_.clear();
  rows_ = 0;
  open_ = false;
  SHCT_RETURN_IF_ERROR(out_.Open(path));
  open_ = true;
  buffer_.reserve(kFlushBytes + 1024);
  // The reserved line: '#', spaces, '\n' until SetReservedComment's text replaces them.
  if (reserved_bytes_ > 0) buffer_ += "#" + std::string(reserved_bytes_ - 2, ' ') + "\n";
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
  if (consistency_column_) {
    buffer_ += ',';
    buffer_ += kConsistencyColumn;
  }
  buffer_ += '\n';
  return Status::Ok();
}

void KinematicsCsvWriter::Append(const KinematicsSample& s,
                                 int saturated,
                                 const double* sigma,
                                 const double* split,
                                 double chi2) {
  CHECK(open_) << "KinematicsCsvWriter::Append before a successful Open";
  const RowValues r(s);
  if (problem_.empty()) {
    std::string what = RowValueProblem(r, sigma_columns_, sigma, sigma_split_columns_,
                                       split, consistency_column_, chi2);
    if (what.empty() && rows_ > 0 && !(s.t > last_t_)) what = TimeProblem(s.t, last_t_);
    if (!what.empty()) problem_ = "frame " + std::to_string(rows_) + what;
  }
  last_t_ = s.t;
  char row[kMaxRowBytes];
  char* p =
      FormatRow(row, format_, saturated_column_, sigma_columns_, sigma_split_columns_,
                consistency_column_, r, saturated, sigma, split, chi2);
  buffer_.append(row, p);
  ++rows_;
  if (buffer_.size() >= kFlushBytes) Flush();
}

void KinematicsCsvRows::Reset(KinematicsNumberFormat format,
                              bool saturated_column,
                              bool sigma_columns,
                              bool sigma_split_columns,
                              bool consistency_column) {
  format_ = format;
  saturated_column_ = saturated_column;
  sigma_columns_ = sigma_columns;
  sigma_split_columns_ = sigma_split_columns;
  consistency_column_ = consistency_column;
  used_ = 0;
  rows_ = 0;
  first_t_ = last_t_ = 0.0;
  problem_row_ = kNoProblem;
  problem_.clear();
}

void KinematicsCsvRows::Append(const KinematicsSample& s,
                               int saturated,
                               const double* sigma,
                               const double* split,
                               double chi2) {
  const RowValues r(s);
  if (problem_row_ == kNoProblem) {
    // The first row's t is checked against the row before it by the writer.
    std::string what = RowValueProblem(r, sigma_columns_, sigma, sigma_split_columns_,
                                       split, consistency_column_, chi2);
    if (what.empty() && rows_ > 0 && !(s.t > last_t_)) what = TimeProblem(s.t, last_t_);
    if (!what.empty()) {
      problem_row_ = rows_;
      problem_ = std::move(what);
    }
  }
  if (rows_ == 0) first_t_ = s.t;
  last_t_ = s.t;
  // Formatted in place: text_ only grows (zero-filled once, by 256 rows at most, so
  // that its size stays near what a chunk needs), used_ is the rows' end.
  if (text_.size() < used_ + kMaxRowBytes) text_.resize(used_ + 256 * kMaxRowBytes);
  char* p = FormatRow(&text_[used_], format_, saturated_column_, sigma_columns_,
                      sigma_split_columns_, consistency_column_, r, saturated, sigma,
                      split, chi2);
  used_ = static_cast<size_t>(p - text_.data());
  ++rows_;
}

void KinematicsCsvWriter::Append(const KinematicsCsvRows& rows) {
  CHECK(open_) << "KinematicsCsvWriter::Append before a successful Open";
  CHECK(rows.format_ == format_ && rows.saturated_column_ == saturated_column_ &&
        rows.sigma_columns_ == sigma_columns_ &&
        rows.sigma_split_columns_ == sigma_split_columns_ &&
        rows.consistency_column_ == consistency_column_)
      << "KinematicsCsvWriter: rows formatted for other columns";
  if (rows.rows_ == 0) return;
  // The first problem in row order, as Append row by row would have found it.
  if (problem_.empty()) {
    if (rows.problem_row_ == 0) {
      problem_ = "frame " + std::to_string(rows_) + rows.problem_;
    } else if (rows_ > 0 && !(rows.first_t_ > last_t_)) {
      problem_ = "frame " + std::to_string(rows_) + TimeProblem(rows.first_t_, last_t_);
    } else if (rows.problem_row_ != KinematicsCsvRows::kNoProblem) {
      problem_ = "frame " + std::to_string(rows_ + rows.problem_row_) + rows.problem_;
    }
  }
  last_t_ = rows.last_t_;
  rows_ += rows.rows_;
  // A chunk's rows (~1 MB) go to the file as they are, after what is buffered; a few
  // rows are buffered.
  if (rows.used_ < kFlushBytes / 16) {
    buffer_.append(rows.text_.data(), rows.used_);
    if (buffer_.size() >= kFlushBytes) Flush();
    return;
  }
  if (!buffer_.empty()) Flush();
  out_.stream().write(rows.text_.data(), static_cast<std::streamsize>(rows.used_));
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
  if (reserved_bytes_ > 0 && !reserved_text_.empty()) {
    // The reserved first line, overwritten in place in the finished temporary.
    SHCT_RETURN_IF_ERROR(out_.Finish());
    std::string line = "# " + reserved_text_;
    std::replace(line.begin(), line.end(), '\n', ' ');
    std::replace(line.begin(), line.end(), '\r', ' ');
    line.resize(reserved_bytes_ - 1, ' ');
    line += '\n';
    const int fd = ::open(out_.temp_path().c_str(), O_WRONLY);
    bool ok = fd >= 0;
    ok = ok &&
         ::pwrite(fd, line.data(), line.size(), 0) == static_cast<ssize_t>(line.size());
    ok = ok && ::fsync(fd) == 0;
    if (fd >= 0) ok = (::close(fd) == 0) && ok;
    if (!ok) {
      const std::string why = std::strerror(errno);
      out_.Abandon();
      return Status::Error(path_ + ": write failed (" + why + "); not written");
    }
  }
  return out_.Commit();
}

void KinematicsCsvWriter::SetReservedComment(const std::string& text) {
  CHECK(reserved_bytes_ > 0) << "KinematicsCsvWriter: no reserved comment line opened";
  reserved_text_ = text;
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
  if (!in) return SystemFileError(path, "cannot open");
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

namespace {

// The number at the start of `s` (strtod), NaN if none.
double NumberAt(const std::string& s, size_t at) {
  if (at >= s.size()) return std::nan("");
  const char* b = s.c_str() + at;
  char* e = nullptr;
  const double v = std::strtod(b, &e);
  return e == b ? std::nan("") : v;
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

std::vector<std::string> SplitChannels(const std::string& list, const std::string& sep) {
  std::vector<std::string> out;
  size_t from = 0;
  while (from <= list.size()) {
    const size_t to = std::min(list.find(sep, from), list.size());
    if (to > from) out.push_back(list.substr(from, to - from));
    from = to + sep.size();
  }
  return out;
}

// STATE of the header's grammar (after any rest finding, before the tail).
void ParseTrialVerdict(const std::string& w, KinematicsConsistency* v) {
  using State = KinematicsConsistency::State;
  if (StartsWith(w, "consistent (")) {
    v->state = State::kConsistent;
  } else if (StartsWith(w, "inconsistent (")) {
    v->state = State::kInconsistent;
  } else if (StartsWith(w, "not checked (")) {
    v->state = State::kNotChecked;
    v->dof = 0;
    return;
  } else {
    v->state = State::kNotChecked;  // unreadable: say what the line says (text)
    return;
  }
  const std::string mean = "mean χ² ";
  const size_t m = w.find(mean);
  if (m != std::string::npos) {
    v->mean_chi2 = NumberAt(w, m + mean.size());
    const size_t f = w.find(" for ", m);
    if (f != std::string::npos) {
      const double dof = NumberAt(w, f + 5);
      if (std::isfinite(dof)) v->dof = static_cast<int>(dof);
      const size_t open = w.find(" dof (", f);
      const size_t close = open == std::string::npos ? open : w.find(')', open);
      if (close != std::string::npos) v->method = w.substr(open + 6, close - open - 6);
    }
  }
  if (v->state != State::kInconsistent) return;
  const std::string over = ") over t ";
  const size_t o = w.find(over);
  if (o == std::string::npos) return;
  v->t_start = NumberAt(w, o + over.size());
  const std::string dash = "–";
  const size_t d = w.find(dash, o + over.size());
  if (d != std::string::npos) v->t_end = NumberAt(w, d + dash.size());
  const size_t colon = w.find(" s: ", o);
  if (colon == std::string::npos) return;
  v->finding = w.substr(colon + 4);
  if (v->finding == "not isolated") return;
  // "acc_3, acc_4 swap (...)": channels end with ',' but the last; then the kind.
  size_t at = 0;
  while (at < v->finding.size()) {
    const size_t sp = v->finding.find(' ', at);
    if (sp == std::string::npos) break;
    std::string token = v->finding.substr(at, sp - at);
    const bool more = !token.empty() && token.back() == ',';
    if (more) token.pop_back();
    v->channels.push_back(token);
    at = sp + 1;
    if (!more) break;
  }
  const size_t sp = v->finding.find_first_of(" (", at);
  v->kind = v->finding.substr(at, sp == std::string::npos ? std::string::npos : sp - at);
}

}  // namespace

const char* KinematicsConsistencyStateName(KinematicsConsistency::State s) {
  switch (s) {
    case KinematicsConsistency::State::kConsistent:
      return "consistent";
    case KinematicsConsistency::State::kInconsistent:
      return "inconsistent";
    case KinematicsConsistency::State::kNotChecked:
      return "not checked";
    case KinematicsConsistency::State::kAbsent:
      break;
  }
  return "absent";
}

KinematicsConsistency ParseKinematicsConsistency(const std::string& first_comment) {
  KinematicsConsistency v;
  const std::string prefix = "kinematics: consistency: ";
  if (!StartsWith(first_comment, prefix)) return v;
  std::string w = first_comment.substr(prefix.size());
  while (!w.empty() && (w.back() == ' ' || w.back() == '\t')) w.pop_back();
  v.text = w;
  // The tail: "; re-estimated without X (as --exclude_channels=L)", "; without them: A".
  const std::string re = "; re-estimated without ",
                    as = "(as --exclude_channels=", without = "; without them: ";
  const size_t r = w.find(re);
  const size_t wo = w.find(without, r == std::string::npos ? 0 : r);
  if (wo != std::string::npos) v.after_exclusion = w.substr(wo + without.size());
  if (r != std::string::npos) {
    const size_t a = w.find(as, r);
    const size_t close = a == std::string::npos ? a : w.find(')', a);
    if (close != std::string::npos)
      v.excluded = SplitChannels(w.substr(a + as.size(), close - a - as.size()), ",");
  }
  w = w.substr(0, std::min(r, wo));
  const std::string rest = "rest: ", trial = "; the trial: ";
  if (StartsWith(w, rest)) {
    const size_t t = w.find(trial);
    v.rest_finding = w.substr(rest.size(), t == std::string::npos ? t : t - rest.size());
    if (t == std::string::npos) {  // the trial was not read: the rest's finding it is
      v.state = KinematicsConsistency::State::kInconsistent;
      v.finding = "rest: " + v.rest_finding;
      return v;
    }
    w = w.substr(t + trial.size());
  }
  ParseTrialVerdict(w, &v);
  return v;
}

StatusOr<KinematicsConsistency> ReadKinematicsConsistency(const std::string& path) {
  StatusOr<std::vector<std::string>> comments = ReadKinematicsCsvComments(path);
  if (!comments.ok()) return comments.status();
  if (comments->empty()) return KinematicsConsistency();
  return ParseKinematicsConsistency(comments->front());
}

StatusOr<KinematicsSeries> ReadKinematicsCsv(const std::string& path,
                                             double max_time_jitter,
                                             std::vector<int>* saturated,
                                             KinematicsSeries* sigma,
                                             KinematicsSigmaSplit* split,
                                             std::vector<double>* consistency_chi2) {
  if (consistency_chi2 != nullptr) consistency_chi2->clear();
  if (saturated != nullptr) saturated->clear();
  if (sigma != nullptr) sigma->clear();
  if (split != nullptr) *split = KinematicsSigmaSplit();
  TrialReadOptions options;
  options.required_columns.assign(kKinematicsColumns.begin(), kKinematicsColumns.end());
  options.wanted_columns = options.required_columns;
  // The optional extra column (header), kept when asked for and present.
  if (saturated != nullptr) options.wanted_columns.push_back(kSaturatedColumn);
  if (consistency_chi2 != nullptr) options.wanted_columns.push_back(kConsistencyColumn);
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
  int chi2_index = -1;
  if (consistency_chi2 != nullptr) {
    const auto& names = (*stream)->names();
    const auto it = std::find(names.begin(), names.end(), kConsistencyColumn);
    if (it != names.end()) chi2_index = static_cast<int>(it - names.begin());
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
      if (chi2_index >= 0) {
        const double x = chunk.columns[chi2_index][f];
        if (!(std::isfinite(x) && x >= 0.0)) {
          return Status::Error(path + ": frame " + std::to_string(series.size()) + ": " +
                               kConsistencyColumn + " = " + internal::FormatNumber(x) +
                               ", expected a chi-square (finite, >= 0)");
        }
        consistency_chi2->push_back(x);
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
