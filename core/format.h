#pragma once
// Numbers in messages and text reports, one formatter for each way SHCT writes them
// (hand-written: std::to_chars gives the shortest round trip, printf the rest; no
// library formats durations with their unit).
//   FormatNumber(0.1)                 "0.1"        a value as given (file, option)
//   FormatG(0.000123456, 3)           "0.000123"   printf %.*g: computed values
//   FormatFixed(0.6667, 2)            "0.67"       printf %.*f
//   FormatSignificant(100.0099, 6)    "100.010"    fixed notation, sig digits
//   FormatDuration(0.0099)            "9.90 ms"
//   FormatPercent(0.01)               "1.0 %"

#include <string>

namespace shct::internal {

// Shortest round-trip representation. For values as given (a file's numbers, an
// option); computed values use the formats below.
std::string FormatNumber(double v);
// printf's %.<sig>g: `sig` significant digits, exponent notation outside 1e-4 … 1e<sig>.
std::string FormatG(double v, int sig);
// `decimals` digits after the point (printf's %.*f): FormatFixed(2.0/3.0, 2) = "0.67".
std::string FormatFixed(double v, int decimals);
// `sig` significant digits, fixed notation: FormatSignificant(100.0099, 6) = "100.010".
std::string FormatSignificant(double v, int sig);
// A duration with its unit (s, ms, µs, ns) and `sig` significant digits: "9.90 ms".
std::string FormatDuration(double seconds, int sig = 3);
// In the unit FormatDuration would use for like_s: jitter in the unit of its interval
// ("0.260 ms" beside "9.999 ms").
std::string FormatDurationLike(double seconds, double like_s, int sig = 3);
// Two durations in the unit of the larger, 3 significant digits each: "9.00–10.4 ms".
std::string FormatDurationRange(double from_s, double to_s);
// A fraction as a percentage with 1 decimal: "1.0 %".
std::string FormatPercent(double fraction);

}  // namespace shct::internal
