#pragma once
// One trial's impact results (its metrics, their 1-σ, the filtered curves) and their
// text forms: the CSV row of `shct impact`, the one-line summary, and the comparison
// with the metrics of a known truth. Pure functions: the batch that fills them from
// trial files is impact_batch/impact_batch.h.
//
// CSV (FormatImpactCsv): header `trial`, then every metric of ImpactMetricNames()
// (units in the names: hic15, hic15_t1_ms, ..., peak_a_g, dwell_150g_ms,
// peak_w_rad_s, ..., bric), each followed by `<name>_sigma` when any trial has σ
// (empty for a trial without), then `sigma_draws` and `sigma_source` (the source's
// description, or "none"), then, when any trial has a verdict (`--calibration`: the
// check's; `--kinematics`: the file's first line's, "unknown" without one),
// `consistency`: the trial's verdict, "ok" or the channel(s), kind and span of its
// fault, e.g. "acc_3+acc_4 swap 0.000-0.100s" (with " excluded" when
// --on_inconsistent=exclude re-estimated without them; "not checked" for a trial
// without). Numbers with 7 significant digits; a trial name holding a
// comma or a quote is quoted (RFC 4180).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/status.h"
#include "impact/impact_metrics.h"

namespace shct {

struct ImpactTrialResult {
  std::string trial;
  ImpactMetrics metrics;
  std::vector<double> sigma;  // per ImpactMetricNames(); empty: no σ
  std::string sigma_source;   // empty: no σ
  int sigma_draws = 0;
  // The trial's consistency verdict (kinematics/consistency.h ConsistencyVerdict::
  // Short; impact_batch/impact_batch.h KinematicsFileConsistency for kinematics
  // files), empty when the source gave none.
  std::string consistency;
  // With ImpactBatchOptions::keep_curves (curves_sigma only with σ).
  ImpactCurves curves, curves_sigma;
  Warnings warnings;  // the trial's (reader, filter sample rate), each naming it
};

// Every metric of `series` (filtered per `options`, ComputeImpactMetrics) as
// {name: value} in the order of ImpactMetricNames() — the truth metrics `shct simulate`
// writes into impacts_truth.json from each impact's truth kinematics; {"error": why}
// when they cannot be computed.
nlohmann::ordered_json ImpactMetricsJson(const KinematicsSeries& series,
                                         const ImpactOptions& options);

// The CSV described above.
std::string FormatImpactCsv(const std::vector<ImpactTrialResult>& results);

// One line: "T.csv: HIC15 654.1 ± 3.2 (22.55–27.80 ms), HIC36 ..., peak |a| ... g at
// ... ms, >150 g ... ms, >200 g ... ms, peak |ω| ... rad/s, peak |ω̇| ... rad/s²,
// BrIC ..."; values with 4 significant digits, σ with 2, times in ms with 2 decimals.
std::string FormatImpactSummary(const ImpactTrialResult& r);

// What the σ of a batch covers, one line: "σ: <source>, <draws> Monte Carlo draws" of
// the first trial with σ, or "σ: none (no uncertainty model for this input)".
std::string DescribeImpactSigma(const std::vector<ImpactTrialResult>& results);

// The measured metrics of `r` against `truth` (the same definitions applied to the
// true kinematics): a header and one row per metric shown (hic15, hic36, peak_a_g,
// dwell_150g_ms, peak_w_rad_s, peak_wdot_rad_s2, bric) with the measured value, its σ,
// the truth and (measured − truth)/σ ("—" where σ is 0 or absent), each line indented
// by 5 spaces and ended by a newline.
std::string FormatImpactAgainstTruth(const ImpactTrialResult& r,
                                     const ImpactMetrics& truth);

}  // namespace shct
