#pragma once
// `shct report` (issue #5): one self-contained HTML file describing a calibration and
// its verification, that opens offline in any browser.
//
// Self-contained. The page carries everything it uses: the charting library (uPlot,
// from report/web/node_modules, embedded into the binary at build time by
// report/embed_assets.cmake), the page's own script and style (report/web/report.js,
// report.css) and the data, as JSON in <script type="application/json"
// id="report-data">. A Content-Security-Policy meta tag (default-src 'none';
// script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:) makes the
// browser refuse any network request, so the report cannot depend on one by accident.
// Every string from the inputs (channel, file and session names, warnings) reaches the
// page only inside that JSON, with <, > and & written as \u003c, \u003e, \u0026 (so
// no "</script>" can close the block), and is put into the page by the script with
// textContent, never as markup; the <title> is HTML-escaped.
//
// Contents (the data are computed here, the script only draws them):
//   summary       helmet, calibration file and method, sessions (and which offsets were
//                 used for each), trials used and their frames, overall residual RMS,
//                 the verification RMSE table (verify/verify.h, with the reference rms
//                 and %), warnings: the calibration's own (provenance "warnings",
//                 "unobservable"), the readers', and every trial/channel whose residual
//                 rms exceeds ReportOptions::warn_residual_sigma times its noise σ,
//                 and the measured kinematics when their consistency verdict is
//                 inconsistent.
//   channels      per accelerometer and gyro: S, axis, its angle from the nominal axis
//                 — that channel's axis in ReportInputs::nominal_path (a calibration
//                 JSON: the design, a previous calibration, the simulator's truth.json)
//                 when given, else the nearest of ±x, ±y, ±z of {H} (the helmet
//                 description has no nominal axes, SPEC §5.2) —, offset, position, each
//                 with its 1-σ when the calibration has it (SPEC §5.4 std); as a table
//                 and as plots with ±1σ whiskers; positions in three views (x–y, x–z,
//                 y–z) of {H}.
//   trials        per trial used by the refinement model (refine/refine.h
//                 CollectRefineData: rest, dp_static holds, dp_dynamic and mp trimmed,
//                 so_motion frames with a good pose; unbinned, raw gyro voltages), the
//                 residual model − V (mV) of every channel over time (a gyro only in the
//                 trials that have its column: mp and so_motion trials may hold the
//                 accelerometers only), with the SPEC §3 models (models/cost_functions.h)
//                 and the calibration's S, n, r and offsets: the calibration's
//                 session_offsets of a session of that name when it has them, else its
//                 top-level offsets (the summary says which); min/max envelope decimation
//                 (report/decimate.h, `max_buckets`) and a histogram per channel with the
//                 N(0, σ²) the noise alone would give (σ: the channel's rest-trial noise,
//                 refine/refine.h "Whitening").
//   multipos      instead of the trials and positions, for a calibration of `shct
//                 calibrate-static` (provenance "holds"; report/multipos_section.h):
//                 with its one session's multipos trial, the accelerometer channels over
//                 time with the holds marked, the detector's statistic m(t), the
//                 residual of every hold (channel unit and σ of the hold mean), |a| − g
//                 per hold, the gyro angle per move, the drift verdict when the
//                 calibration has one; the channels in their own unit (data
//                 channels.unit, e.g. "counts": S per m/s² and per rad/s, offsets and
//                 noise σ in the unit; noise_sigma_v then holds the unit, not V).
//   verification  with measured and reference kinematics (SPEC §5.5): helmet and
//                 reference ω̇, a₀ − g, ω over time (decimated like the residuals), and
//                 the error helmet − reference after the verification's low-pass over
//                 the compared frames (exactly what the RMSE table measures); and the
//                 measured file's consistency verdict (issue 19: its first comment
//                 line, the channel(s), kind, span and policy; χ²/dof over time from
//                 its consistency_chi2 column; "not checked (written before the
//                 consistency check)" without the line; report/verification_section.h).
//
// Numbers are rounded for display to 5 significant digits of each series' largest
// magnitude (times to 1 µs), far below what a plot or a table shows.
//
// Errors (one line, nothing written): those of report/multipos_section.h for a
// multi-position calibration; a session or calibration that cannot be read,
// a nominal calibration that cannot be read or lacks a channel, a session whose helmet
// and the calibration have different channels ("... lacks channel acc_21 ..."), sessions
// of different helmets, only one of measured/reference, kinematics that cannot be read or
// compared, and the errors of CollectRefineData (among them one trial file under two
// entries of the sessions given, refine/refine.h "Trials").
//
// Example usage:
//   ReportInputs in;
//   in.session_paths = {"session.yaml"};
//   in.calibration_path = "helmet.json";
//   in.measured_path = "K_helmet.csv"; in.reference_path = "K_reference.csv";
//   ReportStats stats;
//   Status s = WriteReport(in, ReportOptions(), "report.html", &stats, &warnings);

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "health/rest_check.h"
#include "verify/verify.h"

namespace shct {

struct ReportInputs {
  std::vector<std::string> session_paths;  // SPEC §5.7 manifests, one helmet
  std::string calibration_path;            // SPEC §5.4
  // Verification (optional, both or neither): helmet and reference kinematics CSVs.
  std::string measured_path, reference_path;
  // Optional calibration JSON whose axes are the nominal ones (header "channels").
  std::string nominal_path;
  // Channels left out (--exclude_channels, health/channel_selection.h): dropped from the
  // calibration and the sessions' helmets; so are the channels the calibration lists as
  // excluded (provenance "excluded_channels"), so that it matches the helmets. A name
  // in neither the calibration nor a helmet is an error. The summary's warnings say
  // which channels were left out.
  std::vector<std::string> exclude_channels;
  // Optional: the prediction `shct plan --out` wrote for the plan the session was
  // recorded to (report/plan_section.h): a section compares its σ with the obtained.
  std::string plan_path;
};

struct ReportOptions {
  // Buckets of the min/max envelope per plotted series (2 points each): a plot is
  // ~1000 px wide, so 2000 buckets keep every pixel column exact at 2× zoom.
  size_t max_buckets = 2000;
  size_t histogram_bins = 60;
  // A trial/channel whose residual rms exceeds this many σ is listed as a warning.
  double warn_residual_sigma = 3.0;
  // The verification (as `shct verify`).
  VerifyOptions verify;
  // The timestamp tolerance of every trial and kinematics CSV read
  // (TrialReadOptions::max_time_jitter; SessionManifest::max_time_jitter).
  double max_time_jitter = kDefaultMaxTimeJitter;
  // The sessions' rest trials must be still and long enough (health/rest_check.h),
  // and in their stated attitude against the calibration reported (rest_check.attitude,
  // health/rest_attitude.h; refused naming the angle).
  RestCheckOptions rest_check;
  // Not owned; null = silent. Shows the reading of the sessions' trials ("reading
  // trials", CollectRefineData in refine/refine.h; core/progress.h).
  ProgressMeter* progress = nullptr;

  Status Check() const;
};

struct ReportStats {
  size_t html_bytes = 0;
  size_t plots = 0;   // charts the page will draw
  size_t points = 0;  // plotted values in the data
  size_t trials = 0;
  double seconds = 0.0;  // building the report (reading, residuals, rendering)
};

// Every channel of the session's helmet is in the calibration and the other way round;
// else "S.yaml: its helmet H.yaml has channel acc_21, which C.json lacks (...)".
Status CheckSameHelmet(const SessionManifest& session,
                       const Calibration& calibration,
                       const std::string& calibration_path);

// The report's data (layout: report/web/report.js, which draws it).
StatusOr<nlohmann::ordered_json> BuildReportData(const ReportInputs& inputs,
                                                 const ReportOptions& options,
                                                 Warnings* warnings);

// The page: the assets and `data` (escaped as in the header).
std::string RenderReportHtml(const nlohmann::ordered_json& data,
                             const std::string& title);

// JSON text safe inside <script>: <, >, & as \u003c, \u003e, \u0026 (only ever inside
// JSON strings, where the escapes mean the same characters).
std::string JsonForScript(const nlohmann::ordered_json& data);
std::string EscapeHtml(const std::string& text);

// BuildReportData + RenderReportHtml, written atomically to `out_path`
// (io/atomic_file.h).
Status WriteReport(const ReportInputs& inputs,
                   const ReportOptions& options,
                   const std::string& out_path,
                   ReportStats* stats,
                   Warnings* warnings);

}  // namespace shct
