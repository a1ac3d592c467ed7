// shct report --session=S.yaml[,S2.yaml ...] --calibration=helmet.json
//             [--measured=K_helmet.csv --reference=K_reference.csv] [--nominal=N.json]
//             --out=report.html

#include <cstdio>
#include <iostream>
#include <sstream>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/output_checks.h"
#include "health/channel_selection.h"
#include "report/report.h"

namespace shct::apps {

int RunReport() {
  const char* kName = "report";
  if (FLAGS_session.empty() || FLAGS_calibration.empty() || FLAGS_out.empty())
    return Fail(kName,
                "--session=S.yaml[,S2.yaml ...], --calibration=helmet.json and "
                "--out=report.html are required");
  {  // --out before any work: writable, not a folder, none of the inputs
    std::vector<NamedInput> inputs;
    AddSessionListInputs(FLAGS_session, &inputs);
    AddFlagInput("calibration", FLAGS_calibration, &inputs);
    AddFlagInput("measured", FLAGS_measured, &inputs);
    AddFlagInput("reference", FLAGS_reference, &inputs);
    AddFlagInput("nominal", FLAGS_nominal, &inputs);
    AddFlagInput("plan", FLAGS_plan, &inputs);
    Status s = CheckOutputFile("out", FLAGS_out);
    if (s.ok()) s = CheckOutputIsNotAnInput("out", FLAGS_out, inputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  ReportInputs in;
  std::stringstream list(FLAGS_session);
  for (std::string path; std::getline(list, path, ',');) {
    if (path.empty()) return Fail(kName, "--session: empty path in the list");
    in.session_paths.push_back(path);
  }
  in.calibration_path = FLAGS_calibration;
  in.measured_path = FLAGS_measured;
  in.reference_path = FLAGS_reference;
  in.nominal_path = FLAGS_nominal;
  in.plan_path = FLAGS_plan;
  StatusOr<std::vector<std::string>> excluded =
      ParseChannelList("exclude_channels", FLAGS_exclude_channels);
  if (!excluded.ok()) return Fail(kName, excluded.status().message());
  in.exclude_channels = *excluded;
  if (in.measured_path.empty() != in.reference_path.empty())
    return Fail(
        kName, "--measured and --reference go together (the verification compares them)");
  ReportOptions options;
  if (FLAGS_report_buckets < 10)
    return Fail(kName, "--report_buckets must be ≥ 10, got " +
                           std::to_string(FLAGS_report_buckets));
  options.max_buckets = static_cast<size_t>(FLAGS_report_buckets);
  options.verify.cutoff_hz = FLAGS_verify_cutoff_hz;
  options.verify.filter_order = FLAGS_verify_filter_order;
  options.verify.trim_s = FLAGS_trim_s;
  options.verify.max_time_jitter = FLAGS_max_time_jitter;
  options.max_time_jitter = FLAGS_max_time_jitter;
  options.rest_check.max_noise_ratio = FLAGS_rest_max_noise_ratio;
  options.rest_check.attitude.offset_tolerance_mm_s2 = FLAGS_rest_offset_tolerance_mm_s2;
  options.rest_check.attitude.false_alarm = FLAGS_rest_attitude_false_alarm;
  SHCT_CHECK_OPTIONS(kName, options);
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  Warnings warnings;
  ReportStats stats;
  const Status s = WriteReport(in, options, FLAGS_out, &stats, &warnings);
  progress.reset();
  if (!s.ok()) return Fail(kName, s.message());
  PrintWarnings(kName, warnings);
  if (!FLAGS_quiet) {
    std::printf("written %s (%.1f MB, %zu plots, %zu trials, %.2f s)\n",
                FLAGS_out.c_str(), stats.html_bytes / 1e6, stats.plots, stats.trials,
                stats.seconds);
  }
  return 0;
}

}  // namespace shct::apps
