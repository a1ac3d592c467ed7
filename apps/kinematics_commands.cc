// shct kinematics | dp-reference | verify (seed scripts VI–VIII).

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/output_checks.h"
#include "health/channel_selection.h"
#include "health/rest_attitude.h"
#include "kinematics/consistency.h"
#include "kinematics/kinematics.h"
#include "kinematics/kinematics_ml.h"
#include "kinematics/kinematics_settings.h"
#include "records/calibration_json.h"
#include "verify/dp_reference.h"
#include "verify/verify.h"

namespace shct::apps {
namespace {

// --out: writable, not a folder, not one of `inputs` (io/output_path.h).
Status CheckOutput(const std::vector<NamedInput>& inputs) {
  SHCT_RETURN_IF_ERROR(CheckOutputFile("out", FLAGS_out));
  return CheckOutputIsNotAnInput("out", FLAGS_out, inputs);
}

}  // namespace

int RunKinematics() {
  const char* kName = "kinematics";
  if (FLAGS_calibration.empty() || FLAGS_rest.empty() || FLAGS_trial.empty() ||
      FLAGS_out.empty()) {
    return Fail(kName,
                "--calibration=helmet.json, --rest=REST.csv, --trial=T.csv and "
                "--out=K.csv are required");
  }
  // Before anything is read: a run that cannot write its result, or would overwrite
  // one of its inputs, is refused at once.
  {
    std::vector<NamedInput> inputs;
    AddFlagInput("calibration", FLAGS_calibration, &inputs);
    AddFlagInput("rest", FLAGS_rest, &inputs);
    AddFlagInput("trial", FLAGS_trial, &inputs);
    const Status s = CheckOutput(inputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  StatusOr<Eigen::Vector3d> g =
      ParseDirectionFlag("rest_gravity_in_helmet", FLAGS_rest_gravity_in_helmet);
  if (!g.ok()) return Fail(kName, g.status().message());
  StatusOr<std::vector<std::string>> excluded =
      ParseChannelList("exclude_channels", FLAGS_exclude_channels);
  if (!excluded.ok()) return Fail(kName, excluded.status().message());
  // The kinematics flags, translated once (kinematics/kinematics_settings.h).
  KinematicsSettings settings;
  settings.method = FLAGS_method;
  settings.sigma = FLAGS_sigma;
  settings.point_mm = FLAGS_point_mm;
  settings.threads = FLAGS_threads;  // 0 stays 0: one per core, at most 4
  settings.on_inconsistent = FLAGS_on_inconsistent;
  settings.consistency_false_alarm = FLAGS_consistency_false_alarm;
  settings.consistency_window_frames = FLAGS_consistency_window_frames;
  StatusOr<KinematicsFileOptions> from_flags = KinematicsFileOptionsFrom(settings);
  if (!from_flags.ok()) return Fail(kName, from_flags.status().message());
  const KinematicsFileOptions output = std::move(*from_flags);
  RestCheckOptions rest_check;
  rest_check.max_noise_ratio = FLAGS_rest_max_noise_ratio;
  rest_check.attitude.offset_tolerance_mm_s2 = FLAGS_rest_offset_tolerance_mm_s2;
  rest_check.attitude.false_alarm = FLAGS_rest_attitude_false_alarm;
  SHCT_CHECK_OPTIONS(kName, rest_check);
  StatusOr<Calibration> c = ReadCalibrationJson(FLAGS_calibration);
  if (!c.ok()) return Fail(kName, c.status().message());
  // Channels left out (health/channel_selection.h): the kinematics run on the others,
  // and the noise they cost is said with the result.
  Warnings warnings;
  StatusOr<KinematicsExclusion> exclusion = ExcludeKinematicsChannels(
      *c, *excluded, {FLAGS_rest}, rest_check, &warnings, FLAGS_max_time_jitter);
  if (!exclusion.ok()) return Fail(kName, exclusion.status().message());
  const Calibration& remaining = exclusion->remaining;
  const std::string& noise_table = exclusion->note;
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  RestAttitudeFit attitude;
  ConsistencyVerdict verdict;
  const Status s = ComputeKinematicsFile(
      remaining, FLAGS_rest, *g, FLAGS_trial, FLAGS_out, &warnings, progress.get(),
      FLAGS_max_time_jitter, rest_check, output, &attitude, &verdict);
  progress.reset();
  if (!s.ok()) return Fail(kName, s.message());
  // The consistency verdict (kinematics/consistency.h), one line, the output's first
  // comment too: an inconsistent trial on stderr (also with --quiet: never silent), a
  // consistent one on stdout with the result (short work leaves stderr silent).
  if (verdict.checked && !verdict.consistent)
    std::cerr << "shct " << kName << ": " << verdict.Summary() << "\n";
  else if (!FLAGS_quiet)
    std::cout << verdict.Summary() << "\n";
  if (!FLAGS_quiet && !noise_table.empty()) {
    std::stringstream lines(noise_table);
    for (std::string line; std::getline(lines, line);)
      std::cerr << "shct " << kName << ": " << line << "\n";
  }
  PrintWarnings(kName, warnings);
  // The rest's attitude check (health/rest_attitude.h): what it found and the smallest
  // tilt it can detect, with the result (stdout: short work leaves stderr silent).
  if (!FLAGS_quiet)
    std::cout << attitude.Summary() << "\n"
              << "written " << FLAGS_out << "\n";
  return 0;
}

int RunDpReference() {
  const char* kName = "dp-reference";
  if (FLAGS_rig.empty() || FLAGS_trial.empty() || FLAGS_out.empty())
    return Fail(kName, "--rig=dp.yaml, --trial=T.csv and --out=K.csv are required");
  {
    std::vector<NamedInput> inputs;
    AddFlagInput("rig", FLAGS_rig, &inputs);
    AddFlagInput("trial", FLAGS_trial, &inputs);
    const Status s = CheckOutput(inputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  LowPassOptions options;
  options.order = FLAGS_encoder_filter_order;
  options.cutoff_hz = FLAGS_encoder_cutoff_hz;
  Warnings warnings;
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  const Status s =
      ComputeDpReferenceFile(FLAGS_rig, FLAGS_trial, FLAGS_out, options, &warnings,
                             progress.get(), FLAGS_max_time_jitter);
  progress.reset();
  if (!s.ok()) return Fail(kName, s.message());
  PrintWarnings(kName, warnings);
  if (!FLAGS_quiet) std::cout << "written " << FLAGS_out << "\n";
  return 0;
}

int RunVerify() {
  const char* kName = "verify";
  if (FLAGS_measured.empty() || FLAGS_reference.empty() || FLAGS_out.empty()) {
    return Fail(kName,
                "--measured=K1.csv, --reference=K2.csv and --out=rmse.json are required");
  }
  {
    std::vector<NamedInput> inputs;
    AddFlagInput("measured", FLAGS_measured, &inputs);
    AddFlagInput("reference", FLAGS_reference, &inputs);
    const Status s = CheckOutput(inputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  VerifyOptions options;
  options.cutoff_hz = FLAGS_verify_cutoff_hz;
  options.filter_order = FLAGS_verify_filter_order;
  options.trim_s = FLAGS_trim_s;
  options.max_time_jitter = FLAGS_max_time_jitter;
  SHCT_CHECK_OPTIONS(kName, options);
  std::string table;
  const Status s = ComputeVerificationFile(FLAGS_measured, FLAGS_reference, FLAGS_out,
                                           options, &table);
  if (!s.ok()) return Fail(kName, s.message());
  if (!FLAGS_quiet) std::cout << table << "written " << FLAGS_out << "\n";
  return 0;
}

}  // namespace shct::apps
