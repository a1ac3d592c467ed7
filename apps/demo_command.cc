// shct demo: simulate the default campaign, run the whole linear pipeline on it and
// compare every estimate with the simulator's truth.
//
// The campaign has two sessions (days, offsets drifted), the second recorded as many
// labs do: its mp and so_motion trials hold the accelerometers only (no gyro columns,
// sim::CampaignOptions::accelerometer_only_sessions), so that this path of the data
// contract (SPEC §5.1) runs every time. The linear pipeline runs on session 1; the
// refinement and the report on both. Session 1 also holds three simulated head impacts
// (20 kHz), run through `shct impact`'s batch with the refined calibration and compared
// with the truth metrics (step 8).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/simulate_flags.h"
#include "health/inspect.h"
#include "impact_batch/impact_batch.h"
#include "io/kinematics_csv.h"
#include "io/output_path.h"
#include "kinematics/kinematics.h"
#include "kinematics/kinematics_ml.h"
#include "pipeline/pipeline.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "report/report.h"
#include "sim/campaign.h"
#include "sim/impact.h"
#include "verify/summary.h"

namespace shct::apps {
namespace {

// The demo's trials are this fraction of --duration_scale's (see RunDemo).
constexpr double kDemoDurationScale = 0.5;
// Simulated head impacts in session 1 (sim/impact.h: 100 ms at 20 kHz each).
constexpr int kDemoImpacts = 3;

// `truth` with the top-level offsets of `session` (truth.json's top level is the last
// session's, SPEC §5.4), to compare a calibration of that session alone.
Calibration TruthOfSession(Calibration truth, const std::string& session) {
  for (AccelerometerCalibration& a : truth.accelerometers)
    a.offset = truth.SessionOffset(session, a.channel).value_or(a.offset);
  for (GyroscopeCalibration& g : truth.gyroscopes)
    g.offset = truth.SessionOffset(session, g.channel).value_or(g.offset);
  return truth;
}

// "session_1: mp_x.csv, ...; session_2: ..." — the trials a channel has rows in.
std::string TrialsWithRows(const RefineResult& r, const std::string& channel) {
  const std::vector<std::string> sessions =
      r.calibration.provenance.value("sessions", std::vector<std::string>());
  std::string out;
  for (size_t k = 0; k < sessions.size(); ++k) {
    std::string files;
    for (const ResidualStats& st : r.residuals)
      if (st.channel == channel && st.session == static_cast<int>(k))
        files += (files.empty() ? "" : ", ") + st.file;
    out +=
        (out.empty() ? "" : "; ") + sessions[k] + ": " + (files.empty() ? "none" : files);
  }
  return out;
}

// Step 8: `shct impact`'s batch on the simulated impacts with `c` (the ML estimator;
// σ by Monte Carlo over c's covariance, once per trial, and the channels' noise per
// frame), each metric printed against the truth: the same definitions
// (impact/impact_metrics.h) applied to the simulator's truth kinematics.
Status RunDemoImpacts(const Calibration& c,
                      const TrialEntry& rest,
                      const std::string& campaign_dir,
                      const std::string& out_dir) {
  std::vector<std::string> trials, truths;
  for (int k = 1; k <= kDemoImpacts; ++k) {
    trials.push_back(campaign_dir + "/impact_" + std::to_string(k) + ".csv");
    truths.push_back(campaign_dir + "/impact_" + std::to_string(k) + "_truth.csv");
  }
  Warnings warnings;
  CalibratedSourceOptions source_options;
  source_options.method = KinematicsMethod::kMl;
  source_options.sigma = true;
  StatusOr<ImpactKinematicsSource> source = CalibratedTrialSource(
      c, rest.file_path, rest.gravity_in_helmet, kDefaultMaxTimeJitter,
      RestCheckOptions(), &warnings, source_options);
  if (!source.ok()) return source.status();
  const ImpactBatchOptions options;
  StatusOr<std::vector<ImpactTrialResult>> results =
      RunImpactBatch(trials, *source, options);
  if (!results.ok()) return results.status();
  SHCT_RETURN_IF_ERROR(WriteImpactCsv(out_dir + "/impacts.csv", *results));
  const std::vector<std::string>& names = ImpactMetricNames();
  const char* shown[] = {"hic15",         "hic36",        "peak_a_g",
                         "dwell_150g_ms", "peak_w_rad_s", "peak_wdot_rad_s2",
                         "bric"};
  for (size_t k = 0; k < results->size(); ++k) {
    const ImpactTrialResult& r = (*results)[k];
    StatusOr<KinematicsSeries> truth = ReadKinematicsCsv(truths[k]);
    if (!truth.ok()) return truth.status();
    StatusOr<ImpactMetrics> tm = ComputeImpactMetrics(*truth, options.impact, nullptr);
    if (!tm.ok()) return tm.status();
    const std::vector<double> measured = FlattenImpactMetrics(r.metrics);
    const std::vector<double> expected = FlattenImpactMetrics(*tm);
    std::printf("   impact_%zu.csv (%d draws for σ)\n", k + 1, r.sigma_draws);
    std::printf("     %-18s %12s %10s %12s %8s\n", "metric", "measured", "σ", "truth",
                "err/σ");
    for (const char* name : shown) {
      const size_t i = static_cast<size_t>(std::find(names.begin(), names.end(), name) -
                                           names.begin());
      if (i >= names.size()) continue;
      const double sigma = r.sigma.empty() ? NAN : r.sigma[i];
      const double z = sigma > 0 ? (measured[i] - expected[i]) / sigma : NAN;
      if (std::isfinite(z)) {
        std::printf("     %-18s %12.4g %10.3g %12.4g %8.2f\n", name, measured[i], sigma,
                    expected[i], z);
      } else {  // σ = 0: e.g. no dwell above 150 g in any draw
        std::printf("     %-18s %12.4g %10.3g %12.4g %8s\n", name, measured[i], sigma,
                    expected[i], "—");
      }
    }
  }
  std::printf("   written %s/impacts.csv\n", out_dir.c_str());
  return Status::Ok();
}
}  // namespace

int RunDemo() {
  const char* kName = "demo";
  std::string dir = FLAGS_out;
  // A folder (created if missing): checked before anything is simulated.
  if (!dir.empty()) {
    if (const Status s = CheckOutputFolder("out", dir); !s.ok())
      return Fail(kName, s.message());
  }
  if (dir.empty()) {
    char tmpl[] = "/tmp/shct-demo-XXXXXX";
    if (!::mkdtemp(tmpl)) return Fail(kName, "cannot create a temporary folder");
    dir = tmpl;
  }
  const std::string campaign_dir = dir + "/campaign";
  const std::string out_dir = dir + "/out";
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) return Fail(kName, out_dir + ": cannot create (" + ec.message() + ")");

  StatusOr<sim::CampaignOptions> from_flags = CampaignOptionsFromFlags();
  if (!from_flags.ok()) return Fail(kName, from_flags.status().message());
  sim::CampaignOptions options = *from_flags;
  options.sessions = 2;
  options.accelerometer_only_sessions = {2};
  options.impact_trials = kDemoImpacts;
  // Two sessions of half-length trials hold the frames of one full-length session, so
  // the demo's runtime stays that of the one-session demo (~4 s): the simulation,
  // refinement and report scale with the frames. Every scaled duration stays above the
  // simulator's floors (sim/campaign.h; so_motion 30 s × 0.5 = 15 s > 12 s).
  options.duration_scale *= kDemoDurationScale;
  SHCT_CHECK_OPTIONS(kName, options);
  std::printf(
      "1. simulating the default campaign (seed %llu) into %s: 2 sessions of trials "
      "%.2g× the default durations, the second with accelerometer-only mp and "
      "so_motion trials (no gyro columns)\n",
      static_cast<unsigned long long>(options.seed), campaign_dir.c_str(),
      options.duration_scale);
  // One meter for every step (null unless stderr is a terminal, apps/command.h).
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  sim::CampaignSummary summary;
  Status s = sim::SimulateCampaign(options, campaign_dir, &summary, progress.get(),
                                   ImpactTruthMetrics);
  if (!s.ok()) {
    progress.reset();
    return Fail(kName, s.message());
  }
  std::printf("   %zu trials, %zu values\n\n", summary.trials.size(), summary.values);

  const std::string session_path = campaign_dir + "/session.yaml";
  const std::string session2_path = campaign_dir + "/session_2/session.yaml";
  StatusOr<SessionManifest> session = ReadSessionYaml(session_path);
  if (!session.ok()) return Fail(kName, session.status().message());
  StatusOr<SessionManifest> session2 = ReadSessionYaml(session2_path);
  if (!session2.ok()) return Fail(kName, session2.status().message());
  for (const SessionManifest* m : {&*session, &*session2}) {
    const SessionInspection inspection = InspectSession(*m);
    std::printf("2. inspect %s: %s\n", m->session.c_str(),
                inspection.ok() ? "every trial valid" : "INVALID trials");
    if (!inspection.ok()) {
      std::cout << FormatInspection(inspection);
      return Fail(kName, "the simulated campaign does not validate");
    }
  }
  std::printf("\n");

  std::printf(
      "3. linear pipeline (SO, MP, DP, gyro, save-cluster, kinematics, "
      "dp-reference, verify) on %s into %s\n",
      session->session.c_str(), out_dir.c_str());
  StatusOr<PipelineResult> r = RunLinearPipeline(session_path, out_dir, progress.get());
  if (!r.ok()) {
    progress.reset();
    return Fail(kName, r.status().message());
  }
  for (const auto& [step, seconds] : r->step_seconds)
    std::printf("   %-16s %7.3f s\n", step.c_str(), seconds);
  if (!FLAGS_quiet) {
    for (const Warning& w : r->warnings)
      std::printf("   warning: %s\n", w.message.c_str());
  }

  // truth.json's top-level offsets are the last session's; the linear pipeline
  // calibrates session 1's.
  const Calibration truth = sim::TrueCalibration(options);
  const Calibration truth1 = TruthOfSession(truth, session->session);
  std::printf(
      "\n4. errors against the simulator's truth (rms over channels; σ: mean "
      "reported 1-σ)\n");
  std::printf("   %s\n", FormatErrorSummary("SO accelerometers",
                                            CompareAccelerometers(r->so, truth1), true)
                             .c_str());
  std::printf("   %s\n", FormatErrorSummary("MP accelerometers",
                                            CompareAccelerometers(r->mp, truth1), false)
                             .c_str());
  std::printf("   %s\n", FormatErrorSummary("DP accelerometers",
                                            CompareAccelerometers(r->dp, truth1), true)
                             .c_str());
  std::printf("   %s\n", FormatErrorSummary("DP gyroscopes",
                                            CompareGyroscopes(r->gyro, truth1), false)
                             .c_str());
  std::printf("\n5. verification on dp_verify (helmet vs encoder reference)\n%s\n",
              r->verification_table.c_str());

  std::printf(
      "6. joint refinement (Ceres, Huber loss) over every trial of both sessions\n");
  RefineOptions refine_options;
  refine_options.progress = progress.get();
  std::vector<SessionManifest> sessions = {*session, *session2};
  StatusOr<RefineResult> refined =
      Refine(sessions, std::nullopt, refine_options, nullptr);
  if (!refined.ok()) {
    progress.reset();  // an open phase's line ends before the message
    return Fail(kName, refined.status().message());
  }
  s = WriteCalibrationJson(out_dir + "/helmet_refined.json", refined->calibration);
  if (!s.ok()) return Fail(kName, s.message());
  if (!refined->calibration.gyroscopes.empty()) {
    const std::string& g = refined->calibration.gyroscopes.front().channel;
    std::printf("   gyro rows (e.g. %s) only from the trials with gyro columns: %s\n",
                g.c_str(), TrialsWithRows(*refined, g).c_str());
  }
  std::printf(
      "   solved in %.2f s (%d iterations); errors against truth, σ reported "
      "(offsets: lin %s's, refined %s's, its top level):\n",
      refined->solve_seconds, refined->iterations, session->session.c_str(),
      session2->session.c_str());
  std::printf("   %s\n", FormatErrorSummary("DP accelerometers (lin)",
                                            CompareAccelerometers(r->dp, truth1), true)
                             .c_str());
  std::printf("   %s\n",
              FormatErrorSummary("refined accelerometers",
                                 CompareAccelerometers(refined->calibration, truth), true)
                  .c_str());
  std::printf("   %s\n", FormatErrorSummary("DP gyroscopes (lin)",
                                            CompareGyroscopes(r->gyro, truth1), false)
                             .c_str());
  std::printf("   %s\n",
              FormatErrorSummary("refined gyroscopes",
                                 CompareGyroscopes(refined->calibration, truth), false)
                  .c_str());

  // The report of the refined calibration, verified on dp_verify like the linear one.
  std::printf("\n7. report of the refined calibration\n");
  const std::vector<const TrialEntry*> rest = session->TrialsOfKind(TrialKind::kRest);
  const std::vector<const TrialEntry*> verify =
      session->TrialsOfKind(TrialKind::kDpVerify);
  if (rest.empty() || verify.empty())
    return Fail(kName,
                session_path + ": the report needs a 'rest' and a 'dp_verify' trial");
  Warnings report_warnings;
  s = ComputeKinematicsFile(refined->calibration, rest.front()->file_path,
                            rest.front()->gravity_in_helmet, verify.front()->file_path,
                            out_dir + "/K_helmet_refined.csv", &report_warnings,
                            progress.get());
  if (!s.ok()) {
    progress.reset();
    return Fail(kName, s.message());
  }
  ReportInputs report_inputs;
  report_inputs.session_paths = {session_path, session2_path};
  report_inputs.calibration_path = out_dir + "/helmet_refined.json";
  report_inputs.measured_path = out_dir + "/K_helmet_refined.csv";
  report_inputs.reference_path = out_dir + "/K_reference.csv";
  // The simulator's design axes are not in any file; its truth.json is the helmet's
  // real axes, so the angles shown are the refined axes' errors (compare their σ).
  report_inputs.nominal_path = campaign_dir + "/truth.json";
  ReportStats report_stats;
  const std::string report_path = out_dir + "/report.html";
  s = WriteReport(report_inputs, ReportOptions(), report_path, &report_stats,
                  &report_warnings);
  if (!s.ok()) return Fail(kName, s.message());
  std::printf("   %zu plots, %.1f MB, built in %.2f s\n", report_stats.plots,
              report_stats.html_bytes / 1e6, report_stats.seconds);

  std::printf(
      "\n8. head impacts: %d simulated (100 ms at 20 kHz) through `shct impact` "
      "with the refined calibration (--method=ml), against the truth\n",
      kDemoImpacts);
  s = RunDemoImpacts(refined->calibration, *rest.front(), campaign_dir, out_dir);
  if (!s.ok()) return Fail(kName, s.message());
  std::printf("outputs: %s\n", out_dir.c_str());
  std::printf("report: %s\n", report_path.c_str());
  return 0;
}

}  // namespace shct::apps
