// shct calibrate-so | calibrate-mp | calibrate-dp | calibrate-gyro | save-cluster
// (seed scripts I–V). Each reads a session manifest, runs the procedure (so/, rig/,
// multipos/, cluster/), writes the calibration JSON atomically and prints what the
// procedure's room formats (verify/summary.h FormatCalibrationTable and the rest).

#include <iostream>
#include <optional>
#include <utility>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/output_checks.h"
#include "cluster/cluster.h"
#include "health/channel_selection.h"
#include "multipos/multipos_calibration.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "rig/dp_calibration.h"
#include "rig/gyro_calibration.h"
#include "rig/mp_calibration.h"
#include "so/so_calibration.h"
#include "verify/summary.h"

namespace shct::apps {
namespace {

LowPassOptions EncoderFilterFromFlags() {
  LowPassOptions o;
  o.order = FLAGS_encoder_filter_order;
  o.cutoff_hz = FLAGS_encoder_cutoff_hz;
  return o;
}

// Common tail: write, print the table and the warnings.
int Finish(const char* name, const Calibration& c, const Warnings& warnings) {
  const Status s = WriteCalibrationJson(FLAGS_out, c);
  if (!s.ok()) return Fail(name, s.message());
  PrintWarnings(name, warnings);
  if (!FLAGS_quiet) {
    std::cout << FormatCalibrationTable(c);
    std::cout << "written " << FLAGS_out << "\n";
  }
  return 0;
}

// The manifest, after --out is checked (writable, not a folder, not one of the
// inputs: --session, the files it names, and `inputs`), before any trial is read;
// without the channels of --exclude_channels (health/channel_selection.h).
StatusOr<SessionManifest> SessionFromFlags(std::vector<NamedInput> inputs = {}) {
  if (FLAGS_session.empty()) return Status::Error("--session=S.yaml is required");
  if (FLAGS_out.empty()) return Status::Error("--out=FILE.json is required");
  SHCT_RETURN_IF_ERROR(CheckOutputFile("out", FLAGS_out));
  StatusOr<std::vector<std::string>> excluded =
      ParseChannelList("exclude_channels", FLAGS_exclude_channels);
  if (!excluded.ok()) return excluded.status();
  StatusOr<SessionManifest> session = ReadSessionYaml(FLAGS_session);
  if (!session.ok()) return session;
  session->max_time_jitter = FLAGS_max_time_jitter;
  AddFlagInput("session", FLAGS_session, &inputs);
  AddSessionInputs(*session, &inputs);
  SHCT_RETURN_IF_ERROR(CheckOutputIsNotAnInput("out", FLAGS_out, inputs));
  SHCT_RETURN_IF_ERROR(ExcludeChannels(*excluded, &*session));
  return session;
}

}  // namespace

int RunCalibrateSo() {
  const char* kName = "calibrate-so";
  StatusOr<SessionManifest> session = SessionFromFlags();
  if (!session.ok()) return Fail(kName, session.status().message());
  SoOptions options;
  options.max_fit_rms_mm = FLAGS_max_fit_rms_mm;
  SHCT_CHECK_OPTIONS(kName, options);
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  Warnings warnings;
  StatusOr<SoResult> r = CalibrateSo(*session, options, &warnings);
  progress.reset();
  if (!r.ok()) return Fail(kName, r.status().message());
  return Finish(kName, r->calibration, warnings);
}

int RunCalibrateMp() {
  const char* kName = "calibrate-mp";
  std::vector<NamedInput> positions_input;
  AddFlagInput("positions", FLAGS_positions, &positions_input);
  StatusOr<SessionManifest> session = SessionFromFlags(positions_input);
  if (!session.ok()) return Fail(kName, session.status().message());
  if (FLAGS_positions.empty())
    return Fail(kName, "--positions=A_so.json is required (accelerometer positions)");
  StatusOr<Calibration> positions = ReadCalibrationJson(FLAGS_positions);
  if (!positions.ok()) return Fail(kName, positions.status().message());
  MpOptions options;
  options.lowpass = EncoderFilterFromFlags();
  SHCT_CHECK_OPTIONS(kName, options);
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  Warnings warnings;
  StatusOr<MpResult> r = CalibrateMp(*session, *positions, options, &warnings);
  progress.reset();
  if (!r.ok()) return Fail(kName, r.status().message());
  return Finish(kName, r->calibration, warnings);
}

int RunCalibrateDp() {
  const char* kName = "calibrate-dp";
  StatusOr<SessionManifest> session = SessionFromFlags();
  if (!session.ok()) return Fail(kName, session.status().message());
  DpOptions options;
  options.lowpass = EncoderFilterFromFlags();
  SHCT_CHECK_OPTIONS(kName, options);
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  Warnings warnings;
  StatusOr<DpResult> r = CalibrateDp(*session, options, &warnings);
  progress.reset();
  if (!r.ok()) return Fail(kName, r.status().message());
  if (!FLAGS_quiet) std::cout << FormatDpHolds(*r);
  return Finish(kName, r->calibration, warnings);
}

int RunCalibrateGyro() {
  const char* kName = "calibrate-gyro";
  StatusOr<SessionManifest> session = SessionFromFlags();
  if (!session.ok()) return Fail(kName, session.status().message());
  GyroOptions options;
  options.lowpass = EncoderFilterFromFlags();
  SHCT_CHECK_OPTIONS(kName, options);
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  Warnings warnings;
  StatusOr<GyroResult> r = CalibrateGyro(*session, options, &warnings);
  progress.reset();
  if (!r.ok()) return Fail(kName, r.status().message());
  return Finish(kName, r->calibration, warnings);
}

int RunCalibrateStatic() {
  const char* kName = "calibrate-static";
  std::vector<NamedInput> reference_input;
  AddFlagInput("reference", FLAGS_reference, &reference_input);
  StatusOr<SessionManifest> session = SessionFromFlags(reference_input);
  if (!session.ok()) return Fail(kName, session.status().message());
  std::optional<Calibration> reference;
  if (!FLAGS_reference.empty()) {
    StatusOr<Calibration> r = ReadCalibrationJson(FLAGS_reference);
    if (!r.ok()) return Fail(kName, r.status().message());
    reference = *r;
  }
  if (!(FLAGS_drift_sigmas > 0.0)) return Fail(kName, "--drift_sigmas must be > 0");
  MultiposOptions options;
  SHCT_CHECK_OPTIONS(kName, options);
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  Warnings warnings;
  StatusOr<MultiposResult> r =
      CalibrateMultipos(*session, options, reference ? &*reference : nullptr, &warnings);
  progress.reset();
  if (!r.ok()) return Fail(kName, r.status().message());
  if (!FLAGS_quiet) std::cout << FormatMultiposSummary(*r);
  // The drift verdict goes into the provenance too ("drift"; `shct report` shows it).
  std::vector<ChannelDrift> drift;
  if (reference) {
    drift = CompareCalibrations(r->calibration, *reference, FLAGS_drift_sigmas);
    r->calibration.provenance["drift"] =
        DriftJson(drift, FLAGS_drift_sigmas, FLAGS_reference);
  }
  const int rc = Finish(kName, r->calibration, warnings);
  if (rc != 0 || !reference) return rc;
  if (!FLAGS_quiet) std::cout << FormatDriftTable(drift, FLAGS_drift_sigmas);
  return 0;
}

int RunSaveCluster() {
  const char* kName = "save-cluster";
  if (FLAGS_accel.empty() || FLAGS_gyro.empty() || FLAGS_out.empty())
    return Fail(kName,
                "--accel=A.json, --gyro=G.json and --out=helmet.json are required");
  std::vector<NamedInput> inputs;
  AddFlagInput("accel", FLAGS_accel, &inputs);
  AddFlagInput("gyro", FLAGS_gyro, &inputs);
  for (const auto& [flag, path] :
       {std::pair{"out", FLAGS_out}, std::pair{"mat", FLAGS_mat}}) {
    if (path.empty()) continue;
    Status s = CheckOutputFile(flag, path);
    if (s.ok()) s = CheckOutputIsNotAnInput(flag, path, inputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  if (!FLAGS_mat.empty() && SameFile(FLAGS_out, FLAGS_mat))
    return Fail(kName, "--mat=" + FLAGS_mat + ": is also --out=" + FLAGS_out +
                           "; the JSON and the .mat need two files");
  StatusOr<std::vector<std::string>> excluded =
      ParseChannelList("exclude_channels", FLAGS_exclude_channels);
  if (!excluded.ok()) return Fail(kName, excluded.status().message());
  Warnings warnings;  // the health marks carried (cluster/cluster.h)
  const Status s = SaveClusterFiles(FLAGS_accel, FLAGS_gyro, FLAGS_out, FLAGS_mat,
                                    *excluded, &warnings);
  if (!s.ok()) return Fail(kName, s.message());
  PrintWarnings(kName, warnings);
  if (!FLAGS_quiet) {
    std::cout << "written " << FLAGS_out;
    if (!FLAGS_mat.empty()) std::cout << " and " << FLAGS_mat;
    std::cout << "\n";
  }
  return 0;
}

}  // namespace shct::apps
