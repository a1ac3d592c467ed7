// Message number formatting (core/format.h).
#include "core/format.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace shct::internal {

std::string FormatNumber(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string FormatG(double v, int sig) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", sig, v);
  return buf;
}

std::string FormatFixed(double v, int decimals) {
  char buf[400];  // |v| up to 1e308 in fixed notation
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string FormatSignificant(double v, int sig) {
  if (!std::isfinite(v) || v == 0.0) return FormatNumber(v);
  const int magnitude = static_cast<int>(std::floor(std::log10(std::fabs(v))));
  int decimals = std::max(0, sig - 1 - magnitude);
  char buf[400];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  // Rounding up to the next power of ten (9.9996 → "10.000") adds a digit: drop one.
  if (decimals > 0 &&
      std::fabs(std::strtod(buf, nullptr)) >= std::pow(10.0, magnitude + 1))
    std::snprintf(buf, sizeof buf, "%.*f", decimals - 1, v);
  return buf;
}

namespace {

struct TimeUnit {
  double seconds;
  const char* name;
};

// The unit in which |seconds| reads 1 … 999.
TimeUnit UnitOf(double seconds) {
  const double a = std::fabs(seconds);
  if (a >= 1.0 || !std::isfinite(a) || a == 0.0) return {1.0, "s"};
  if (a >= 1e-3) return {1e-3, "ms"};
  if (a >= 1e-6) return {1e-6, "µs"};
  return {1e-9, "ns"};
}

}  // namespace

std::string FormatDuration(double seconds, int sig) {
  const TimeUnit u = UnitOf(seconds);
  std::string s = FormatSignificant(seconds / u.seconds, sig);
  // 999.7 µs at 3 digits reads "1000 µs": say "1.00 ms".
  if (u.seconds < 1.0 && std::fabs(std::strtod(s.c_str(), nullptr)) >= 1000.0)
    return FormatDuration(std::copysign(u.seconds * 1000.0, seconds), sig);
  return s + " " + u.name;
}

std::string FormatDurationLike(double seconds, double like_s, int sig) {
  const TimeUnit u = UnitOf(like_s);
  return FormatSignificant(seconds / u.seconds, sig) + " " + u.name;
}

std::string FormatDurationRange(double from_s, double to_s) {
  const TimeUnit u = UnitOf(std::max(std::fabs(from_s), std::fabs(to_s)));
  return FormatSignificant(from_s / u.seconds, 3) + "–" +
         FormatSignificant(to_s / u.seconds, 3) + " " + u.name;
}

std::string FormatPercent(double fraction) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100.0 * fraction);
  return buf;
}

}  // namespace shct::internal
