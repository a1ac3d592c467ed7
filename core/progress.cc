// The one-line progress meter; see core/progress.h.
#include "core/progress.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <utility>

namespace shct {
namespace {

bool IsBytes(const std::string& unit) { return unit == "bytes"; }

// Decimal scale of a byte count: divisor and suffix.
std::pair<double, const char*> ByteScale(double bytes) {
  if (bytes >= 1e9) return {1e9, "GB"};
  if (bytes >= 1e6) return {1e6, "MB"};
  if (bytes >= 1e3) return {1e3, "kB"};
  return {1.0, "B"};
}

std::string Printf(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// A scaled value with 1 decimal under 10 (GB: 2 decimals), none above 100.
std::string Scaled(double v, double divisor) {
  const double x = v / divisor;
  if (divisor == 1.0) return Printf("%.0f", x);
  if (divisor == 1e9 && x < 10.0) return Printf("%.2f", x);
  return Printf(x < 100.0 ? "%.1f" : "%.0f", x);
}

}  // namespace

double SteadyClockSeconds() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string ProgressFileLabel(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string FormatThousands(uint64_t n) {
  std::string digits = std::to_string(n);
  std::string out;
  const size_t len = digits.size();
  for (size_t i = 0; i < len; ++i) {
    if (i > 0 && (len - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

std::string FormatBytes(double bytes) {
  const auto [divisor, suffix] = ByteScale(bytes);
  return Scaled(bytes, divisor) + " " + suffix;
}

std::string FormatRate(double per_second, const std::string& unit) {
  if (IsBytes(unit)) return FormatBytes(per_second) + "/s";
  const char* prefix = "";
  double x = per_second;
  if (per_second >= 1e9) {
    x = per_second / 1e9;
    prefix = "G ";
  } else if (per_second >= 1e6) {
    x = per_second / 1e6;
    prefix = "M ";
  } else if (per_second >= 1e3) {
    x = per_second / 1e3;
    prefix = "k ";
  }
  // One decimal under 10 ("1.9 M", "3.1"), whole numbers above, two significant
  // figures under 1 (a slow solver: "0.043").
  const char* format = x < 1.0 ? "%.2g" : x < 10.0 ? "%.1f" : "%.0f";
  return Printf(format, x) + " " + prefix + unit + "/s";
}

std::string FormatDuration(double seconds, bool tenths) {
  if (!(seconds >= 0.0)) seconds = 0.0;
  if (tenths && seconds < 9.95) return Printf("%.1f", seconds) + " s";
  const long long s = std::llround(seconds);
  char buf[64];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%lld s", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%lld min %02lld s", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lld h %02lld min", s / 3600, (s % 3600) / 60);
  }
  return buf;
}

ProgressMeter::ProgressMeter(std::ostream* out, ProgressClock clock)
    : out_(out), clock_(std::move(clock)) {}

ProgressMeter::ProgressMeter(std::ostream* out,
                             std::string label,
                             size_t total,
                             std::string unit,
                             ProgressClock clock)
    : ProgressMeter(out, std::move(clock)) {
  Start(std::move(label), total, std::move(unit));
}

ProgressMeter::~ProgressMeter() { Abandon(); }

void ProgressMeter::Start(std::string label,
                          size_t total,
                          std::string unit,
                          bool total_is_maximum) {
  Finish();
  total_is_maximum_ = total_is_maximum;
  label_ = std::move(label);
  unit_ = std::move(unit);
  note_.clear();
  total_ = total;
  done_ = 0;
  active_ = true;
  start_ = clock_();
  last_draw_ = start_;
  drawn_ = delay_s_ <= 0.0;
  if (drawn_) Draw(Line(0, 0.0), false);
}

void ProgressMeter::SetTotal(size_t total) { total_ = total; }

void ProgressMeter::SetNote(std::string note) { note_ = std::move(note); }

void ProgressMeter::Update(size_t done) {
  if (!active_) return;
  done_ = done;
  const double now = clock_();
  if (drawn_ ? now - last_draw_ < kRedrawSeconds : now - start_ < delay_s_) return;
  drawn_ = true;
  last_draw_ = now;
  Draw(Line(done, now - start_), false);
}

void ProgressMeter::Finish() {
  if (!active_) return;
  const double elapsed = clock_() - start_;
  if (drawn_ || elapsed >= delay_s_) Draw(FinalLine(done_, elapsed), true);
  active_ = false;
}

void ProgressMeter::Abandon() {
  if (!active_) return;
  if (drawn_ && out_ != nullptr) *out_ << '\n' << std::flush;
  last_length_ = 0;
  active_ = false;
}

std::string ProgressMeter::Counts(size_t done) const {
  if (IsBytes(unit_)) {
    const double scale_of =
        total_ > 0 ? static_cast<double>(total_) : static_cast<double>(done);
    const auto [divisor, suffix] = ByteScale(scale_of);
    std::string s = Scaled(static_cast<double>(done), divisor);
    if (total_ > 0) s += " / " + Scaled(static_cast<double>(total_), divisor);
    return s + " " + suffix;
  }
  std::string s = FormatThousands(done);
  if (total_ > 0) s += (total_is_maximum_ ? " / max " : " / ") + FormatThousands(total_);
  return s + " " + unit_;
}

std::string ProgressMeter::Line(size_t done, double elapsed_s) const {
  std::string s = label_;
  if (!unit_.empty()) {
    s += "  " + Counts(done);
    if (total_ > 0 && !total_is_maximum_) {
      // Nearest whole percent, but 100 % only once done reaches the total.
      const double fraction =
          std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
      double percent = std::round(100.0 * fraction);
      if (done < total_) percent = std::min(percent, 99.0);
      s += "  " + Printf("%.0f", percent) + " %";
    }
    if (done > 0 && elapsed_s > 0.0) {
      const double rate = static_cast<double>(done) / elapsed_s;
      s += "  " + FormatRate(rate, unit_);
      if (total_ > 0 && !total_is_maximum_ && done < total_) {
        const double remaining = static_cast<double>(total_ - done) / rate;
        s += "  ETA " + FormatDuration(std::ceil(remaining));
      }
    }
  }
  if (!note_.empty()) s += "  " + note_;
  return s;
}

std::string ProgressMeter::FinalLine(size_t done, double elapsed_s) const {
  std::string s = label_;
  if (!unit_.empty()) {
    // A phase that ended early (or a total that was an estimate) shows both numbers.
    if (total_ > 0 && done != total_ && !total_is_maximum_) {
      s += "  " + Counts(done);
    } else if (IsBytes(unit_)) {
      s += "  " + FormatBytes(static_cast<double>(done));
    } else {
      s += "  " + FormatThousands(done) + " " + unit_;
    }
  }
  s += "  in " + FormatDuration(elapsed_s, /*tenths=*/true);
  if (!unit_.empty() && done > 0 && elapsed_s > 0.0)
    s += "  " + FormatRate(static_cast<double>(done) / elapsed_s, unit_);
  if (!note_.empty()) s += "  " + note_;
  return s;
}

void ProgressMeter::Draw(const std::string& text, bool final_line) {
  if (observer_ && !observer_(text, final_line)) cancelled_ = true;
  if (out_ == nullptr) return;
  std::string line = "\r" + text;
  if (text.size() < last_length_) line += std::string(last_length_ - text.size(), ' ');
  if (final_line) {
    line += '\n';
    last_length_ = 0;
  } else {
    last_length_ = text.size();
  }
  *out_ << line << std::flush;
}

}  // namespace shct
