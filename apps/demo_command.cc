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

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/simulate_flags.h"
#include "health/inspect.h"
#include "impact/impact_results.h"
#include "impact_batch/impact_batch.h"
#include "impact_batch/impact_truth.h"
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

// The demo's trials are this fraction of --duration_scale's (see SimulateDemoCampaign).
constexpr double kDemoDurationScale = 0.5;
// Simulated head impacts in session 1 (sim/impact.h: 100 ms at 20 kHz each).
constexpr int kDemoImpacts = 3;

// The folders of one run: DIR (--out or a fresh temp folder), DIR/campaign, DIR/out.
struct DemoFolders {
  std::string campaign, out;
};

StatusOr<DemoFolders> MakeDemoFolders() {
  std::string dir = FLAGS_out;
  // A folder (created if missing): checked before anything is simulated.
  if (!dir.empty()) SHCT_RETURN_IF_ERROR(CheckOutputFolder("out", dir));
  if (dir.empty()) {
    char tmpl[] = "/tmp/shct-demo-XXXXXX";
    if (!::mkdtemp(tmpl)) return Status::Error("cannot create a temporary folder");
    dir = tmpl;
  }
  DemoFolders f{dir + "/campaign", dir + "/out"};
  std::error_code ec;
  std::filesystem::create_directories(f.out, ec);
  if (ec) return Status::Error(f.out + ": cannot create (" + ec.message() + ")");
  return f;
}

// Step 1: the default campaign of the flags, two sessions (the second with
// accelerometer-only mp and so_motion trials), kDemoImpacts impacts in session 1.
StatusOr<sim::CampaignOptions> DemoCampaignOptions() {
  StatusOr<sim::CampaignOptions> options = CampaignOptionsFromFlags();
  if (!options.ok()) return options;
  options->sessions = 2;
  options->accelerometer_only_sessions = {2};
  options->impact_trials = kDemoImpacts;
  // Two sessions of half-length trials hold the frames of one full-length session, so
  // the demo's runtime stays that of the one-session demo (~4 s): the simulation,
  // refinement and report scale with the frames. Every scaled duration stays above the
  // simulator's floors (sim/campaign.h; so_motion 30 s × 0.5 = 15 s > 12 s).
  options->duration_scale *= kDemoDurationScale;
  SHCT_RETURN_IF_ERROR(options->Check());
  return options;
}

Status SimulateDemoCampaign(const sim::CampaignOptions& options,
                            const std::string& campaign_dir,
                            ProgressMeter* progress) {
  std::printf(
      "1. simulating the default campaign (seed %llu) into %s: 2 sessions of trials "
      "%.2g× the default durations, the second with accelerometer-only mp and "
      "so_motion trials (no gyro columns)\n",
      static_cast<unsigned long long>(options.seed), campaign_dir.c_str(),
      options.duration_scale);
  sim::CampaignSummary summary;
  SHCT_RETURN_IF_ERROR(sim::SimulateCampaign(options, campaign_dir, &summary, progress,
                                             ImpactTruthMetrics));
  std::printf("   %zu trials, %zu values\n\n", summary.trials.size(), summary.values);
  return Status::Ok();
}

// Step 2: every trial of both sessions validates. On failure the inspection is
// printed and the error says so.
Status InspectDemoSessions(const std::vector<SessionManifest>& sessions) {
  for (const SessionManifest& m : sessions) {
    const SessionInspection inspection = InspectSession(m);
    std::printf("2. inspect %s: %s\n", m.session.c_str(),
                inspection.ok() ? "every trial valid" : "INVALID trials");
    if (!inspection.ok()) {
      std::cout << FormatInspection(inspection);
      return Status::Error("the simulated campaign does not validate");
    }
  }
  std::printf("\n");
  return Status::Ok();
}

void PrintErrors(const char* label, const ErrorSummary& e, bool positions) {
  std::printf("   %s\n", FormatErrorSummary(label, e, positions).c_str());
}

// Steps 3–5: the linear pipeline on session 1, its errors against the truth and its
// verification on dp_verify.
StatusOr<PipelineResult> RunDemoPipeline(const std::string& session_path,
                                         const std::string& session,
                                         const std::string& out_dir,
                                         const Calibration& truth1,
                                         ProgressMeter* progress) {
  std::printf(
      "3. linear pipeline (SO, MP, DP, gyro, save-cluster, kinematics, "
      "dp-reference, verify) on %s into %s\n",
      session.c_str(), out_dir.c_str());
  StatusOr<PipelineResult> r = RunLinearPipeline(session_path, out_dir, progress);
  if (!r.ok()) return r;
  for (const auto& [step, seconds] : r->step_seconds)
    std::printf("   %-16s %7.3f s\n", step.c_str(), seconds);
  if (!FLAGS_quiet) {
    for (const Warning& w : r->warnings)
      std::printf("   warning: %s\n", w.message.c_str());
  }
  std::printf(
      "\n4. errors against the simulator's truth (rms over channels; σ: mean "
      "reported 1-σ)\n");
  PrintErrors("SO accelerometers", CompareAccelerometers(r->so, truth1), true);
  PrintErrors("MP accelerometers", CompareAccelerometers(r->mp, truth1), false);
  PrintErrors("DP accelerometers", CompareAccelerometers(r->dp, truth1), true);
  PrintErrors("DP gyroscopes", CompareGyroscopes(r->gyro, truth1), false);
  std::printf("\n5. verification on dp_verify (helmet vs encoder reference)\n%s\n",
              r->verification_table.c_str());
  return r;
}

// Step 6: the joint refinement over both sessions, written to helmet_refined.json, its
// errors against the truth next to the linear DP's.
StatusOr<RefineResult> RunDemoRefine(const std::vector<SessionManifest>& sessions,
                                     const std::string& out_dir,
                                     const PipelineResult& linear,
                                     const Calibration& truth,
                                     const Calibration& truth1,
                                     ProgressMeter* progress) {
  std::printf(
      "6. joint refinement (Ceres, Huber loss) over every trial of both sessions\n");
  RefineOptions refine_options;
  refine_options.progress = progress;
  StatusOr<RefineResult> refined =
      Refine(sessions, std::nullopt, refine_options, nullptr);
  if (!refined.ok()) return refined;
  SHCT_RETURN_IF_ERROR(
      WriteCalibrationJson(out_dir + "/helmet_refined.json", refined->calibration));
  if (!refined->calibration.gyroscopes.empty()) {
    const std::string& g = refined->calibration.gyroscopes.front().channel;
    std::printf("   gyro rows (e.g. %s) only from the trials with gyro columns: %s\n",
                g.c_str(), TrialsWithRows(*refined, g).c_str());
  }
  std::printf(
      "   solved in %.2f s (%d iterations); errors against truth, σ reported "
      "(offsets: lin %s's, refined %s's, its top level):\n",
      refined->solve_seconds, refined->iterations, sessions[0].session.c_str(),
      sessions[1].session.c_str());
  PrintErrors("DP accelerometers (lin)", CompareAccelerometers(linear.dp, truth1), true);
  PrintErrors("refined accelerometers",
              CompareAccelerometers(refined->calibration, truth), true);
  PrintErrors("DP gyroscopes (lin)", CompareGyroscopes(linear.gyro, truth1), false);
  PrintErrors("refined gyroscopes", CompareGyroscopes(refined->calibration, truth),
              false);
  return refined;
}

// Step 7 (after its heading): the report of the refined calibration, verified on
// dp_verify like the linear one. Returns the report's path.
StatusOr<std::string> WriteDemoReport(const Calibration& refined,
                                      const TrialEntry& rest,
                                      const TrialEntry& verify,
                                      const std::vector<std::string>& session_paths,
                                      const DemoFolders& folders,
                                      ProgressMeter* progress) {
  const std::string& out_dir = folders.out;
  Warnings report_warnings;
  SHCT_RETURN_IF_ERROR(ComputeKinematicsFile(
      refined, rest.file_path, rest.gravity_in_helmet, verify.file_path,
      out_dir + "/K_helmet_refined.csv", &report_warnings, progress));
  ReportInputs report_inputs;
  report_inputs.session_paths = session_paths;
  report_inputs.calibration_path = out_dir + "/helmet_refined.json";
  report_inputs.measured_path = out_dir + "/K_helmet_refined.csv";
  report_inputs.reference_path = out_dir + "/K_reference.csv";
  // The simulator's design axes are not in any file; its truth.json is the helmet's
  // real axes, so the angles shown are the refined axes' errors (compare their σ).
  report_inputs.nominal_path = folders.campaign + "/truth.json";
  ReportStats report_stats;
  const std::string report_path = out_dir + "/report.html";
  SHCT_RETURN_IF_ERROR(WriteReport(report_inputs, ReportOptions(), report_path,
                                   &report_stats, &report_warnings));
  std::printf("   %zu plots, %.1f MB, built in %.2f s\n", report_stats.plots,
              report_stats.html_bytes / 1e6, report_stats.seconds);
  return report_path;
}

// Step 8: `shct impact`'s batch on the simulated impacts with `c` (the ML estimator;
// σ by Monte Carlo over c's covariance, once per trial, and the channels' noise per
// frame), each metric printed against the truth: the same definitions
// (impact/impact_metrics.h) applied to the simulator's truth kinematics.
Status RunDemoImpacts(const Calibration& c,
                      const TrialEntry& rest,
                      const std::string& campaign_dir,
                      const std::string& out_dir) {
  std::printf(
      "\n8. head impacts: %d simulated (100 ms at 20 kHz) through `shct impact` "
      "with the refined calibration (--method=ml), against the truth\n",
      kDemoImpacts);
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
  StatusOr<std::vector<ImpactMetrics>> truth = TruthImpactMetrics(truths, options.impact);
  if (!truth.ok()) return truth.status();
  for (size_t k = 0; k < results->size(); ++k) {
    const ImpactTrialResult& r = (*results)[k];
    std::printf("   impact_%zu.csv (%d draws for σ)\n", k + 1, r.sigma_draws);
    std::fputs(FormatImpactAgainstTruth(r, (*truth)[k]).c_str(), stdout);
  }
  std::printf("   written %s/impacts.csv\n", out_dir.c_str());
  return Status::Ok();
}

}  // namespace

int RunDemo() {
  const char* kName = "demo";
  // One meter for every step (null unless stderr is a terminal, apps/command.h); reset
  // before an error so that the message starts on its own line.
  std::unique_ptr<ProgressMeter> progress;
  const auto fail = [&](const Status& s) {
    progress.reset();
    return Fail(kName, s.message());
  };
  StatusOr<DemoFolders> folders = MakeDemoFolders();
  if (!folders.ok()) return fail(folders.status());
  StatusOr<sim::CampaignOptions> options = DemoCampaignOptions();
  if (!options.ok()) return fail(options.status());
  progress = MakeProgressMeter();
  Status s = SimulateDemoCampaign(*options, folders->campaign, progress.get());
  if (!s.ok()) return fail(s);

  const std::vector<std::string> session_paths = {
      folders->campaign + "/session.yaml", folders->campaign + "/session_2/session.yaml"};
  std::vector<SessionManifest> sessions;
  for (const std::string& path : session_paths) {
    StatusOr<SessionManifest> m = ReadSessionYaml(path);
    if (!m.ok()) return fail(m.status());
    sessions.push_back(std::move(*m));
  }
  s = InspectDemoSessions(sessions);
  if (!s.ok()) return fail(s);

  // truth.json's top-level offsets are the last session's; the linear pipeline
  // calibrates session 1's.
  const Calibration truth = sim::TrueCalibration(*options);
  const Calibration truth1 = WithSessionOffsets(truth, sessions[0].session);
  StatusOr<PipelineResult> linear = RunDemoPipeline(session_paths[0], sessions[0].session,
                                                    folders->out, truth1, progress.get());
  if (!linear.ok()) return fail(linear.status());
  StatusOr<RefineResult> refined =
      RunDemoRefine(sessions, folders->out, *linear, truth, truth1, progress.get());
  if (!refined.ok()) return fail(refined.status());

  std::printf("\n7. report of the refined calibration\n");
  const std::vector<const TrialEntry*> rest = sessions[0].TrialsOfKind(TrialKind::kRest);
  const std::vector<const TrialEntry*> verify =
      sessions[0].TrialsOfKind(TrialKind::kDpVerify);
  if (rest.empty() || verify.empty())
    return fail(Status::Error(session_paths[0] +
                              ": the report needs a 'rest' and a 'dp_verify' trial"));
  StatusOr<std::string> report_path =
      WriteDemoReport(refined->calibration, *rest.front(), *verify.front(), session_paths,
                      *folders, progress.get());
  if (!report_path.ok()) return fail(report_path.status());
  s = RunDemoImpacts(refined->calibration, *rest.front(), folders->campaign,
                     folders->out);
  if (!s.ok()) return fail(s);
  std::printf("outputs: %s\n", folders->out.c_str());
  std::printf("report: %s\n", report_path->c_str());
  return 0;
}

}  // namespace shct::apps
