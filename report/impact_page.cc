// The pages of `shct impact --plots`; see report/impact_page.h.
#include "report/impact_page.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/version.h"
#include "report/assets.h"
#include "report/report.h"

namespace shct {
namespace {

using Json = nlohmann::ordered_json;

// 6 significant digits for the page (far below what a plot shows).
double Round6(double v) {
  if (v == 0.0 || !std::isfinite(v)) return v;
  const double scale =
      std::pow(10.0, 5 - static_cast<int>(std::floor(std::log10(std::abs(v)))));
  return std::round(v * scale) / scale;
}

Json Series(const std::vector<double>& v, size_t begin, size_t end) {
  Json a = Json::array();
  for (size_t k = begin; k < end && k < v.size(); ++k) a.push_back(Round6(v[k]));
  return a;
}

}  // namespace

std::string RenderImpactPage(const ImpactTrialResult& r) {
  const ImpactCurves& c = r.curves;
  // 50 ms before to 100 ms after the peak |a| (header).
  const double peak_ms = r.metrics.peak_a_t * 1e3;
  const auto lower = std::lower_bound(c.t_ms.begin(), c.t_ms.end(), peak_ms - 50.0);
  const auto upper = std::upper_bound(c.t_ms.begin(), c.t_ms.end(), peak_ms + 100.0);
  const size_t b = static_cast<size_t>(lower - c.t_ms.begin());
  const size_t e = static_cast<size_t>(upper - c.t_ms.begin());
  Json data;
  data["trial"] = r.trial;
  data["summary"] = FormatImpactSummary(r);
  data["sigma_source"] =
      r.sigma.empty() ? std::string("σ: none (no uncertainty model for this input)")
                      : "σ bands: " + r.sigma_source + ", " +
                            std::to_string(r.sigma_draws) + " Monte Carlo draws";
  data["t_ms"] = Series(c.t_ms, b, e);
  data["a_g"] = Series(c.a_g, b, e);
  data["w"] = Json::array();
  data["wdot"] = Json::array();
  for (int i = 0; i < 3; ++i) {
    data["w"].push_back(Series(c.w_rad_s[i], b, e));
    data["wdot"].push_back(Series(c.wdot_rad_s2[i], b, e));
  }
  if (!r.sigma.empty()) {
    const ImpactCurves& s = r.curves_sigma;
    data["a_g_sigma"] = Series(s.a_g, b, e);
    data["w_sigma"] = Json::array();
    data["wdot_sigma"] = Json::array();
    for (int i = 0; i < 3; ++i) {
      data["w_sigma"].push_back(Series(s.w_rad_s[i], b, e));
      data["wdot_sigma"].push_back(Series(s.wdot_rad_s2[i], b, e));
    }
  }
  std::string html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
      "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">\n"
      "<meta name=\"generator\" content=\"shct " SHCT_VERSION "\">\n<title>impact ";
  html += EscapeHtml(r.trial);
  html += "</title>\n<style>\n";
  html += report_assets::UplotCss();
  html +=
      "\nbody{font-family:sans-serif;margin:20px}h2{font-size:1.05em;margin:18px 0 4px}"
      "\n</style>\n</head>\n<body>\n<h1 id=\"trial\"></h1>\n<p id=\"summary\"></p>\n"
      "<p id=\"sigma\"></p>\n<div id=\"a\"></div>\n<div id=\"w\"></div>\n"
      "<div id=\"wdot\"></div>\n<noscript>The plots need JavaScript.</noscript>\n"
      "<script type=\"application/json\" id=\"impact-data\">";
  html += JsonForScript(data);
  html += "</script>\n<script>\n";
  html += report_assets::UplotJs();
  html += "\n</script>\n<script>\n";
  html += report_assets::ImpactJs();
  html += "</script>\n</body>\n</html>\n";
  return html;
}

std::vector<std::string> ImpactPagePaths(const std::string& dir,
                                         const std::vector<std::string>& trials) {
  std::vector<std::string> paths;
  std::vector<std::string> used;
  for (const std::string& t : trials) {
    const std::string stem = std::filesystem::path(t).stem().string();
    std::string name = stem;
    for (int k = 2; std::find(used.begin(), used.end(), name) != used.end(); ++k)
      name = stem + "_" + std::to_string(k);
    used.push_back(name);
    paths.push_back((std::filesystem::path(dir) / (name + ".html")).string());
  }
  return paths;
}

}  // namespace shct
