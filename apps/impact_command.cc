// shct impact (issue 12): impact criteria of a batch of trials (impact_batch/), and
// with --plots one self-contained HTML page per trial (report/impact_page.h).

#include <filesystem>
#include <iostream>
#include <sstream>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/output_checks.h"
#include "core/parse.h"
#include "health/channel_selection.h"
#include "health/rest_attitude.h"
#include "impact_batch/impact_batch.h"
#include "io/atomic_file.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics_ml.h"
#include "kinematics/kinematics_settings.h"
#include "records/calibration_json.h"
#include "report/impact_page.h"

namespace shct::apps {
namespace {

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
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
  StatusOr<CfcStandard> standard = ParseCfcStandard(FLAGS_cfc_standard);
  if (!standard.ok()) return Fail(kName, standard.status().message());
  options.impact.standard = *standard;
  options.impact.a_cfc = FLAGS_a_cfc;
  options.impact.w_cfc = FLAGS_w_cfc;
  options.impact.wdot_cfc = FLAGS_wdot_cfc;
  StatusOr<Eigen::Vector3d> critical =
      internal::ParseXyzFlag("bric_critical_rad_s", FLAGS_bric_critical_rad_s);
  if (!critical.ok()) return Fail(kName, critical.status().message());
  options.impact.bric_critical_rad_s = *critical;
  SHCT_CHECK_OPTIONS(kName, options.impact);
  options.monte_carlo.draws = FLAGS_sigma_draws;
  SHCT_CHECK_OPTIONS(kName, options.monte_carlo);
  StatusOr<int> threads = ThreadsFlag();
  if (!threads.ok()) return Fail(kName, threads.status().message());
  options.threads = *threads;
  options.keep_curves = !FLAGS_plots.empty();

  Warnings warnings;
  ImpactKinematicsSource source;
  std::string rest_attitude;  // the attitude check's summary (with --calibration)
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
    rest_check.attitude.offset_tolerance_mm_s2 = FLAGS_rest_offset_tolerance_mm_s2;
    rest_check.attitude.false_alarm = FLAGS_rest_attitude_false_alarm;
    SHCT_CHECK_OPTIONS(kName, rest_check);
    StatusOr<Calibration> c = ReadCalibrationJson(FLAGS_calibration);
    if (!c.ok()) return Fail(kName, c.status().message());
    const Status ex = ExcludeChannels(*excluded, &*c, FLAGS_calibration);
    if (!ex.ok()) return Fail(kName, ex.message());
    // The kinematics flags, translated as `kinematics` does
    // (kinematics/kinematics_settings.h).
    KinematicsSettings settings;
    settings.method = FLAGS_method;
    settings.point_mm = FLAGS_point_mm;
    settings.on_inconsistent = FLAGS_on_inconsistent;
    settings.consistency_false_alarm = FLAGS_consistency_false_alarm;
    settings.consistency_window_frames = FLAGS_consistency_window_frames;
    StatusOr<KinematicsFileOptions> kinematics = KinematicsFileOptionsFrom(settings);
    if (!kinematics.ok()) return Fail(kName, kinematics.status().message());
    CalibratedSourceOptions source_options;
    source_options.method = kinematics->method;
    source_options.point_mm = kinematics->point_mm;
    source_options.sigma = FLAGS_sigma_draws > 0;
    source_options.on_inconsistent = kinematics->on_inconsistent;
    source_options.consistency = kinematics->consistency;
    RestAttitudeFit attitude;
    StatusOr<ImpactKinematicsSource> s =
        CalibratedTrialSource(*c, FLAGS_rest, *g, FLAGS_max_time_jitter, rest_check,
                              &warnings, source_options, &attitude);
    if (!s.ok()) return Fail(kName, s.status().message());
    // The rest's attitude check (health/rest_attitude.h), printed with the results.
    rest_attitude = attitude.Summary();
    source = std::move(*s);
  }
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  StatusOr<std::vector<ImpactTrialResult>> results =
      RunImpactBatch(trials, source, options);
  progress.reset();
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
    const std::vector<std::string> paths = ImpactPagePaths(FLAGS_plots, trials);
    for (size_t k = 0; k < results->size(); ++k) {
      const Status s = pages[k].Open(paths[k]);
      if (!s.ok()) return Fail(kName, s.message());
      pages[k].stream() << RenderImpactPage((*results)[k]);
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
    for (const ImpactTrialResult& r : *results)
      std::cout << FormatImpactSummary(r) << "\n";
    if (!rest_attitude.empty()) std::cout << rest_attitude << "\n";
    std::cout << DescribeImpactSigma(*results) << "\nwritten " << FLAGS_out << "\n";
    if (!FLAGS_plots.empty()) std::cout << "plots in " << FLAGS_plots << "\n";
  }
  return 0;
}

}  // namespace shct::apps
