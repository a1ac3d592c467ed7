// report/impact_page.h: the page of one impact trial is self-contained (uPlot and the
// page's script inlined, the data as escaped JSON), cut to the window about the peak,
// with σ bands only when the trial has σ; the page paths keep one file per trial.
#include "report/impact_page.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "report/assets.h"

namespace shct {
namespace {

// 200 ms at 1 kHz, the peak |a| at 100 ms.
ImpactTrialResult Trial(const std::string& name, bool sigma) {
  ImpactTrialResult r;
  r.trial = name;
  r.metrics.peak_a_t = 0.100;
  for (int k = 0; k < 200; ++k) {
    r.curves.t_ms.push_back(k);
    r.curves.a_g.push_back(k == 100 ? 50.0 : 1.0);
    for (int i = 0; i < 3; ++i) {
      r.curves.w_rad_s[i].push_back(0.5 * i);
      r.curves.wdot_rad_s2[i].push_back(10.0 * i);
    }
  }
  if (sigma) {
    r.sigma.assign(ImpactMetricNames().size(), 1.0);
    r.sigma_source = "method pinv";
    r.sigma_draws = 20;
    r.curves_sigma = r.curves;
  }
  return r;
}

// The JSON of the page's #impact-data block.
nlohmann::json Data(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"impact-data\">";
  const size_t a = html.find(open);
  EXPECT_NE(a, std::string::npos);
  const size_t b = html.find("</script>", a);
  return nlohmann::json::parse(html.substr(a + open.size(), b - a - open.size()));
}

TEST(ImpactPage, SelfContainedWindowAboutThePeakAndEscapedStrings) {
  const std::string html = RenderImpactPage(Trial("<b>T1</b>.csv", false));
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find(report_assets::ImpactJs()), std::string::npos);
  EXPECT_NE(html.find(report_assets::UplotJs()), std::string::npos);
  // Escaped in <title> and in the JSON; nothing fetched.
  EXPECT_EQ(html.find("<b>T1"), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  const nlohmann::json d = Data(html);
  EXPECT_EQ(d["trial"], "<b>T1</b>.csv");
  // 50 ms before to 100 ms after the peak at 100 ms: t = 50 … 199 (the data's end).
  ASSERT_EQ(d["t_ms"].size(), 150u);
  EXPECT_EQ(d["t_ms"].front(), 50.0);
  EXPECT_EQ(d["a_g"][50], 50.0);
  EXPECT_EQ(d["w"].size(), 3u);
  EXPECT_FALSE(d.contains("a_g_sigma"));
  EXPECT_EQ(d["sigma_source"], "σ: none (no uncertainty model for this input)");
}

TEST(ImpactPage, SigmaBandsWhenTheTrialHasSigma) {
  const nlohmann::json d = Data(RenderImpactPage(Trial("T2.csv", true)));
  EXPECT_EQ(d["a_g_sigma"].size(), d["a_g"].size());
  EXPECT_EQ(d["wdot_sigma"].size(), 3u);
  EXPECT_EQ(d["sigma_source"], "σ bands: method pinv, 20 Monte Carlo draws");
}

TEST(ImpactPage, PathsPerTrialStemWithoutCollisions) {
  EXPECT_EQ(ImpactPagePaths("out", {"a/T1.csv", "b/T1.csv", "T2.c3d", "c/T1.mat"}),
            (std::vector<std::string>{"out/T1.html", "out/T1_2.html", "out/T2.html",
                                      "out/T1_3.html"}));
}

}  // namespace
}  // namespace shct
