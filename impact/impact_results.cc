// The text forms of impact results; see impact/impact_results.h.
#include "impact/impact_results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/format.h"

namespace shct {
namespace {

// The CSV's numbers, 7 significant digits: HIC to 0.001 of ~1000, times in ms to
// 0.1 µs at t ~ 100 s.
std::string Number(double v) { return internal::FormatG(v, 7); }

// RFC 4180 quoting when needed.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// 4 significant digits (σ: 2), as "654.1 ± 3.2"; the value alone without σ.
std::string WithSigma(const ImpactTrialResult& r, const std::string& name, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  std::string s = buf;
  if (r.sigma.empty()) return s;
  const auto& names = ImpactMetricNames();
  const size_t i = std::find(names.begin(), names.end(), name) - names.begin();
  std::snprintf(buf, sizeof(buf), " ± %.2g", r.sigma[i]);
  return s + buf;
}

}  // namespace

nlohmann::ordered_json ImpactMetricsJson(const KinematicsSeries& series,
                                         const ImpactOptions& options) {
  StatusOr<ImpactMetrics> m = ComputeImpactMetrics(series, options, nullptr);
  if (!m.ok()) return {{"error", m.status().message()}};
  const std::vector<double> values = FlattenImpactMetrics(*m);
  const std::vector<std::string>& names = ImpactMetricNames();
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (size_t i = 0; i < names.size(); ++i) j[names[i]] = values[i];
  return j;
}

std::string FormatImpactCsv(const std::vector<ImpactTrialResult>& results) {
  const std::vector<std::string>& names = ImpactMetricNames();
  const bool any_sigma =
      std::any_of(results.begin(), results.end(),
                  [](const ImpactTrialResult& r) { return !r.sigma.empty(); });
  std::string text = "trial";
  for (const std::string& n : names) {
    text += "," + n;
    if (any_sigma) text += "," + n + "_sigma";
  }
  const bool any_consistency =
      std::any_of(results.begin(), results.end(),
                  [](const ImpactTrialResult& r) { return !r.consistency.empty(); });
  text += ",sigma_draws,sigma_source";
  text += any_consistency ? ",consistency\n" : "\n";
  for (const ImpactTrialResult& r : results) {
    text += CsvField(r.trial);
    const std::vector<double> v = FlattenImpactMetrics(r.metrics);
    for (size_t i = 0; i < v.size(); ++i) {
      text += "," + Number(v[i]);
      if (any_sigma) text += "," + (r.sigma.empty() ? std::string() : Number(r.sigma[i]));
    }
    text += "," + std::to_string(r.sigma.empty() ? 0 : r.sigma_draws) + "," +
            CsvField(r.sigma.empty() ? "none" : r.sigma_source);
    if (any_consistency)
      text += "," + CsvField(r.consistency.empty() ? "not checked" : r.consistency);
    text += "\n";
  }
  return text;
}

std::string FormatImpactSummary(const ImpactTrialResult& r) {
  const ImpactMetrics& m = r.metrics;
  return r.trial + ": HIC15 " + WithSigma(r, "hic15", m.hic15.value) + " (" +
         Fixed(m.hic15.t1 * 1e3, 2) + "–" + Fixed(m.hic15.t2 * 1e3, 2) + " ms), HIC36 " +
         WithSigma(r, "hic36", m.hic36.value) + ", peak |a| " +
         WithSigma(r, "peak_a_g", m.peak_a_g) + " g at " + Fixed(m.peak_a_t * 1e3, 2) +
         " ms, >150 g " + Fixed(m.dwell_150g_s * 1e3, 2) + " ms, >200 g " +
         Fixed(m.dwell_200g_s * 1e3, 2) + " ms, peak |ω| " +
         WithSigma(r, "peak_w_rad_s", m.peak_w_rad_s) + " rad/s, peak |ω̇| " +
         WithSigma(r, "peak_wdot_rad_s2", m.peak_wdot_rad_s2) + " rad/s², BrIC " +
         WithSigma(r, "bric", m.bric);
}

std::string DescribeImpactSigma(const std::vector<ImpactTrialResult>& results) {
  const auto with_sigma =
      std::find_if(results.begin(), results.end(),
                   [](const ImpactTrialResult& r) { return !r.sigma.empty(); });
  return with_sigma == results.end()
             ? std::string("σ: none (no uncertainty model for this input)")
             : "σ: " + with_sigma->sigma_source + ", " +
                   std::to_string(with_sigma->sigma_draws) + " Monte Carlo draws";
}

std::string FormatImpactAgainstTruth(const ImpactTrialResult& r,
                                     const ImpactMetrics& truth) {
  const std::vector<std::string>& names = ImpactMetricNames();
  const char* shown[] = {"hic15",         "hic36",        "peak_a_g",
                         "dwell_150g_ms", "peak_w_rad_s", "peak_wdot_rad_s2",
                         "bric"};
  const std::vector<double> measured = FlattenImpactMetrics(r.metrics);
  const std::vector<double> expected = FlattenImpactMetrics(truth);
  char line[160];
  std::snprintf(line, sizeof line, "     %-18s %12s %10s %12s %8s\n", "metric",
                "measured", "σ", "truth", "err/σ");
  std::string out = line;
  for (const char* name : shown) {
    const size_t i =
        static_cast<size_t>(std::find(names.begin(), names.end(), name) - names.begin());
    if (i >= names.size()) continue;
    const double sigma = r.sigma.empty() ? NAN : r.sigma[i];
    const double z = sigma > 0 ? (measured[i] - expected[i]) / sigma : NAN;
    if (std::isfinite(z)) {
      std::snprintf(line, sizeof line, "     %-18s %12.4g %10.3g %12.4g %8.2f\n", name,
                    measured[i], sigma, expected[i], z);
    } else {  // σ = 0: e.g. no dwell above 150 g in any draw
      std::snprintf(line, sizeof line, "     %-18s %12.4g %10.3g %12.4g %8s\n", name,
                    measured[i], sigma, expected[i], "—");
    }
    out += line;
  }
  return out;
}

}  // namespace shct
