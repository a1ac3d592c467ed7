// impact/impact_results.h: the text forms of a trial's impact results, on hand-made
// metrics (the line of `shct impact`, the σ line, the table against a truth) and the
// truth metrics' JSON of a hand-computed pulse.
#include "impact/impact_results.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace shct {
namespace {

ImpactTrialResult Result() {
  ImpactTrialResult r;
  r.trial = "T1.csv";
  ImpactMetrics& m = r.metrics;
  m.hic15 = {654.123, 0.02255, 0.0278};
  m.hic36 = {700.5, 0.0201, 0.0301};
  m.peak_a_g = 105.7;
  m.peak_a_t = 0.0252;
  m.dwell_150g_s = 0.0;
  m.dwell_200g_s = 0.0;
  m.peak_w_rad_s = 34.27;
  m.peak_wdot_rad_s2 = 6517.0;
  m.bric = 0.6108;
  return r;
}

// Every σ 1 but those of `set` ({name, σ}).
void SetSigma(ImpactTrialResult* r,
              const std::vector<std::pair<std::string, double>>& set) {
  const std::vector<std::string>& names = ImpactMetricNames();
  r->sigma.assign(names.size(), 1.0);
  for (size_t i = 0; i < names.size(); ++i)
    for (const auto& [name, v] : set)
      if (names[i] == name) r->sigma[i] = v;
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
    ++n;
  return n;
}

TEST(ImpactResultsText, SummaryLineWithAndWithoutSigma) {
  ImpactTrialResult r = Result();
  EXPECT_EQ(FormatImpactSummary(r),
            "T1.csv: HIC15 654.1 (22.55–27.80 ms), HIC36 700.5, peak |a| 105.7 g at "
            "25.20 ms, >150 g 0.00 ms, >200 g 0.00 ms, peak |ω| 34.27 rad/s, peak |ω̇| "
            "6517 rad/s², BrIC 0.6108");
  SetSigma(&r, {{"hic15", 3.21}});
  const std::string line = FormatImpactSummary(r);
  EXPECT_NE(line.find("HIC15 654.1 ± 3.2 (22.55–27.80 ms)"), std::string::npos) << line;
  EXPECT_NE(line.find("BrIC 0.6108 ± 1"), std::string::npos) << line;
}

TEST(ImpactResultsText, SigmaLineNamesTheFirstTrialWithSigma) {
  std::vector<ImpactTrialResult> results = {Result(), Result()};
  EXPECT_EQ(DescribeImpactSigma(results),
            "σ: none (no uncertainty model for this input)");
  SetSigma(&results[1], {});
  results[1].sigma_source = "method ml";
  results[1].sigma_draws = 20;
  EXPECT_EQ(DescribeImpactSigma(results), "σ: method ml, 20 Monte Carlo draws");
}

TEST(ImpactResultsText, AgainstTruthGivesErrorOverSigmaOrADashWithoutSigma) {
  ImpactTrialResult r = Result();
  ImpactMetrics truth = r.metrics;
  truth.hic15.value = 650.123;  // measured − truth = 4
  SetSigma(&r, {{"hic15", 2.0}, {"dwell_150g_ms", 0.0}});
  const std::string table = FormatImpactAgainstTruth(r, truth);
  std::vector<std::string> lines;
  for (size_t a = 0, b; (b = table.find('\n', a)) != std::string::npos; a = b + 1)
    lines.push_back(table.substr(a, b - a));
  ASSERT_EQ(lines.size(), 8u);  // the header and seven metrics
  char expect[160];
  std::snprintf(expect, sizeof expect, "     %-18s %12s %10s %12s %8s", "metric",
                "measured", "σ", "truth", "err/σ");
  EXPECT_EQ(lines[0], expect);
  std::snprintf(expect, sizeof expect, "     %-18s %12.4g %10.3g %12.4g %8.2f", "hic15",
                654.123, 2.0, 650.123, 2.0);
  EXPECT_EQ(lines[1], expect);
  EXPECT_EQ(lines[4].rfind("     dwell_150g_ms", 0), 0u) << lines[4];
  // σ = 0: no err/σ.
  EXPECT_EQ(Count(table, "—"), 1u) << table;
  // No σ at all: no row has an err/σ.
  r.sigma.clear();
  EXPECT_EQ(Count(FormatImpactAgainstTruth(r, truth), "—"), 7u);
}

TEST(ImpactResultsText, MetricsJsonInTheOrderOfTheNamesOrTheError) {
  // A triangle of 100 g over 10 ms, unfiltered: HIC by hand (4T/7)(5P/7)^2.5.
  KinematicsSeries s;
  for (int k = 0; k <= 1000; ++k) {
    KinematicsSample f;
    f.t = k / 20000.0;
    const double x = (f.t - 0.010) / 0.010;
    const double g = (x <= 0 || x >= 1) ? 0.0 : 100.0 * (1 - std::abs(2 * x - 1));
    f.a = Eigen::Vector3d(0, g * 9806.65, 0);
    s.push_back(f);
  }
  ImpactOptions o;
  o.a_cfc = o.w_cfc = o.wdot_cfc = 0;
  const nlohmann::ordered_json j = ImpactMetricsJson(s, o);
  const std::vector<std::string>& names = ImpactMetricNames();
  ASSERT_EQ(j.size(), names.size());
  size_t i = 0;
  for (const auto& [key, value] : j.items()) EXPECT_EQ(key, names[i++]);
  const double hand = (4 * 0.010 / 7) * std::pow(5 * 100.0 / 7, 2.5);
  EXPECT_NEAR(j["hic15"].get<double>(), hand, 1e-9 * hand);
  EXPECT_TRUE(ImpactMetricsJson(KinematicsSeries(2), o).contains("error"));
}

}  // namespace
}  // namespace shct
