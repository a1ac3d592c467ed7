// shct impact (issue 12): impact criteria of a batch of trials (calib/impact.h), and
// with --plots one self-contained HTML page per trial.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/output_checks.h"
#include "calib/channel_selection.h"
#include "calib/impact.h"
#include "calib/kinematics_ml.h"
#include "core/parse.h"
#include "core/version.h"
#include "io/atomic_file.h"
#include "io/calibration_json.h"
#include "report/assets.h"
#include "report/report.h"

namespace shct::apps {
namespace {

using Json = nlohmann::ordered_json;

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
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

// One line per trial on stdout.
std::string Summary(const ImpactTrialResult& r) {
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

// The page's script: three uPlot charts (|a|, ω, ω̇) from the JSON block, with ±1σ
// bands when the data have them. Inputs reach the page only through that JSON and
// textContent (report/report.h "Self-contained").
constexpr char kPlotScript[] = R"JS(
(function () {
  const d = JSON.parse(document.getElementById('impact-data').textContent);
  document.getElementById('trial').textContent = d.trial;
  document.getElementById('summary').textContent = d.summary;
  document.getElementById('sigma').textContent = d.sigma_source;
  const colors = ['#1f77b4', '#d62728', '#2ca02c'];
  function chart(id, title, unit, curves) {
    const data = [d.t_ms];
    const series = [{label: 't (ms)'}];
    const bands = [];
    curves.forEach(function (c, i) {
      data.push(c.v);
      series.push({label: c.label, stroke: colors[i], width: 1.5});
      if (c.s) {
        const hi = c.v.map(function (v, k) { return v + c.s[k]; });
        const lo = c.v.map(function (v, k) { return v - c.s[k]; });
        data.push(hi, lo);
        series.push({label: c.label + ' +1σ', stroke: colors[i], width: 0.5, dash: [4, 4]});
        series.push({label: c.label + ' −1σ', stroke: colors[i], width: 0.5, dash: [4, 4]});
        bands.push({series: [data.length - 2, data.length - 1], fill: colors[i] + '33'});
      }
    });
    const box = document.getElementById(id);
    const h = document.createElement('h2');
    h.textContent = title + ' (' + unit + ')';
    box.appendChild(h);
    new uPlot({width: Math.min(1100, window.innerWidth - 40), height: 300,
               scales: {x: {time: false}}, series: series, bands: bands,
               axes: [{label: 't (ms)'}, {label: unit}]}, data, box);
  }
  chart('a', 'resultant linear acceleration |a₀ − g|', 'g',
        [{label: '|a|', v: d.a_g, s: d.a_g_sigma}]);
  chart('w', 'angular velocity ω', 'rad/s', ['x', 'y', 'z'].map(function (x, i) {
    return {label: 'ω_' + x, v: d.w[i], s: d.w_sigma ? d.w_sigma[i] : null};
  }));
  chart('wdot', 'angular acceleration ω̇', 'rad/s²', ['x', 'y', 'z'].map(function (x, i) {
    return {label: 'ω̇_' + x, v: d.wdot[i], s: d.wdot_sigma ? d.wdot_sigma[i] : null};
  }));
})();
)JS";

std::string PlotPage(const ImpactTrialResult& r) {
  const ImpactCurves& c = r.curves;
  // 50 ms before to 100 ms after the peak |a| (the HIC36 window and the rotation's
  // peak, which trails the contact, are inside).
  const double peak_ms = r.metrics.peak_a_t * 1e3;
  const auto lower = std::lower_bound(c.t_ms.begin(), c.t_ms.end(), peak_ms - 50.0);
  const auto upper = std::upper_bound(c.t_ms.begin(), c.t_ms.end(), peak_ms + 100.0);
  const size_t b = static_cast<size_t>(lower - c.t_ms.begin());
  const size_t e = static_cast<size_t>(upper - c.t_ms.begin());
  Json data;
  data["trial"] = r.trial;
  data["summary"] = Summary(r);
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
  html += kPlotScript;
  html += "</script>\n</body>\n</html>\n";
  return html;
}

// DIR/<trial file's stem>.html; two trials of one stem get _2, _3, ...
std::vector<std::string> PlotPaths(const std::string& dir,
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

}  // namespace

int RunImpact() {
  const char* kName = "impact";
  const bool from_kinematics = !FLAGS_kinematics.empty();
  const bool from_trials =
      !FLAGS_calibration.empty() || !FLAGS_rest.empty() || !FLAGS_trial.empty();
  if (FLAGS_out.empty() || from_kinematics == from_trials ||
      (from_trials &&
       (FLAGS_calibration.empty() || FLAGS_rest.empty() || FLAGS_trial.empty()))) {
    return Fail(kName,
                "either --calibration=C.json, --rest=REST.csv and --trial=T1.csv[,...] "
                "or --kinematics=K1.csv[,...], and --out=impacts.csv, are required");
  }
  const std::vector<std::string> trials =
      SplitList(from_kinematics ? FLAGS_kinematics : FLAGS_trial);
  if (trials.empty()) return Fail(kName, "no trial given");
  // Before anything is read: --out (and --plots) writable and not an input.
  {
    std::vector<NamedInput> inputs;
    AddFlagInput("calibration", FLAGS_calibration, &inputs);
    AddFlagInput("rest", FLAGS_rest, &inputs);
    for (const std::string& t : trials)
      AddFlagInput(from_kinematics ? "kinematics" : "trial", t, &inputs);
    Status s = CheckOutputFile("out", FLAGS_out);
    if (s.ok()) s = CheckOutputIsNotAnInput("out", FLAGS_out, inputs);
    if (s.ok() && !FLAGS_plots.empty()) s = CheckOutputFolder("plots", FLAGS_plots);
    if (!s.ok()) return Fail(kName, s.message());
  }
  ImpactBatchOptions options;
  if (FLAGS_cfc_standard == "sae") {
    options.impact.standard = CfcStandard::kSaeJ211;
  } else if (FLAGS_cfc_standard == "iso") {
    options.impact.standard = CfcStandard::kIso6487;
  } else {
    return Fail(kName, "--cfc_standard=" + FLAGS_cfc_standard + ": expected sae or iso");
  }
  options.impact.a_cfc = FLAGS_a_cfc;
  options.impact.w_cfc = FLAGS_w_cfc;
  options.impact.wdot_cfc = FLAGS_wdot_cfc;
  StatusOr<Eigen::Vector3d> critical =
      internal::ParseXyzFlag("bric_critical_rad_s", FLAGS_bric_critical_rad_s);
  if (!critical.ok()) return Fail(kName, critical.status().message());
  options.impact.bric_critical_rad_s = *critical;
  SHCT_CHECK_OPTIONS(kName, options.impact);
  if (FLAGS_sigma_draws < 0 || FLAGS_sigma_draws == 1)
    return Fail(kName, "--sigma_draws=" + std::to_string(FLAGS_sigma_draws) +
                           ": expected 0 (no σ) or at least 2");
  options.monte_carlo.draws = FLAGS_sigma_draws;
  if (FLAGS_threads < 0)
    return Fail(kName, "--threads=" + std::to_string(FLAGS_threads) +
                           ": expected 0 (one per core) or more");
  options.threads = FLAGS_threads;
  options.keep_curves = !FLAGS_plots.empty();

  Warnings warnings;
  ImpactKinematicsSource source;
  if (from_kinematics) {
    source = KinematicsFileSource();
  } else {
    StatusOr<Eigen::Vector3d> g =
        ParseDirectionFlag("rest_gravity_in_helmet", FLAGS_rest_gravity_in_helmet);
    if (!g.ok()) return Fail(kName, g.status().message());
    StatusOr<std::vector<std::string>> excluded =
        ParseChannelList("exclude_channels", FLAGS_exclude_channels);
    if (!excluded.ok()) return Fail(kName, excluded.status().message());
    RestCheckOptions rest_check;
    rest_check.max_noise_ratio = FLAGS_rest_max_noise_ratio;
    SHCT_CHECK_OPTIONS(kName, rest_check);
    StatusOr<Calibration> c = ReadCalibrationJson(FLAGS_calibration);
    if (!c.ok()) return Fail(kName, c.status().message());
    const Status ex = ExcludeChannels(*excluded, &*c, FLAGS_calibration);
    if (!ex.ok()) return Fail(kName, ex.message());
    CalibratedSourceOptions source_options;
    StatusOr<KinematicsMethod> method = ParseKinematicsMethod(FLAGS_method);
    if (!method.ok()) return Fail(kName, method.status().message());
    source_options.method = *method;
    if (!FLAGS_point_mm.empty()) {
      StatusOr<Eigen::Vector3d> p = ParsePointMm(FLAGS_point_mm);
      if (!p.ok()) return Fail(kName, p.status().message());
      source_options.point_mm = *p;
    }
    source_options.sigma = FLAGS_sigma_draws > 0;
    StatusOr<ImpactKinematicsSource> s = CalibratedTrialSource(
        *c, FLAGS_rest, *g, FLAGS_max_time_jitter, rest_check, &warnings, source_options);
    if (!s.ok()) return Fail(kName, s.status().message());
    source = std::move(*s);
  }
  StatusOr<std::vector<ImpactTrialResult>> results =
      RunImpactBatch(trials, source, options);
  if (!results.ok()) return Fail(kName, results.status().message());

  // The table and the plots: all or nothing (io/atomic_file.h CommitTogether).
  std::vector<AtomicOutputFile> pages(FLAGS_plots.empty() ? 0 : results->size());
  AtomicOutputFile table;
  std::vector<AtomicOutputFile*> outputs = {&table};
  {
    const Status s = table.Open(FLAGS_out);
    if (!s.ok()) return Fail(kName, s.message());
    table.stream() << FormatImpactCsv(*results);
  }
  if (!FLAGS_plots.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(FLAGS_plots, ec);
    if (ec) return Fail(kName, "--plots=" + FLAGS_plots + ": " + ec.message());
    const std::vector<std::string> paths = PlotPaths(FLAGS_plots, trials);
    for (size_t k = 0; k < results->size(); ++k) {
      const Status s = pages[k].Open(paths[k]);
      if (!s.ok()) return Fail(kName, s.message());
      pages[k].stream() << PlotPage((*results)[k]);
      outputs.push_back(&pages[k]);
    }
  }
  {
    const Status s = CommitTogether(outputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  for (const ImpactTrialResult& r : *results)
    for (const Warning& w : r.warnings) warnings.push_back(w);
  PrintWarnings(kName, warnings);
  if (!FLAGS_quiet) {
    for (const ImpactTrialResult& r : *results) std::cout << Summary(r) << "\n";
    const auto with_sigma =
        std::find_if(results->begin(), results->end(),
                     [](const ImpactTrialResult& r) { return !r.sigma.empty(); });
    std::cout << (with_sigma == results->end()
                      ? std::string("σ: none (no uncertainty model for this input)")
                      : "σ: " + with_sigma->sigma_source + ", " +
                            std::to_string(with_sigma->sigma_draws) +
                            " Monte Carlo draws")
              << "\nwritten " << FLAGS_out << "\n";
    if (!FLAGS_plots.empty()) std::cout << "plots in " << FLAGS_plots << "\n";
  }
  return 0;
}

}  // namespace shct::apps
