// shct refine --session=S1.yaml[,S2.yaml ...] [--init=helmet.json] --out=helmet.json

#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "apps/command.h"
#include "apps/flags.h"
#include "apps/output_checks.h"
#include "health/channel_selection.h"
#include "records/calibration_json.h"
#include "records/session_yaml.h"
#include "refine/refine.h"
#include "refine/refine_settings.h"

namespace shct::apps {

int RunRefine() {
  const char* kName = "refine";
  if (FLAGS_session.empty() || FLAGS_out.empty())
    return Fail(kName,
                "--session=S1.yaml[,S2.yaml ...] and --out=helmet.json are required");
  {  // --out before any work: writable, not a folder, none of the inputs
    std::vector<NamedInput> inputs;
    AddSessionListInputs(FLAGS_session, &inputs);
    AddFlagInput("init", FLAGS_init, &inputs);
    Status s = CheckOutputFile("out", FLAGS_out);
    if (s.ok()) s = CheckOutputIsNotAnInput("out", FLAGS_out, inputs);
    if (!s.ok()) return Fail(kName, s.message());
  }
  StatusOr<std::vector<std::string>> excluded =
      ParseChannelList("exclude_channels", FLAGS_exclude_channels);
  if (!excluded.ok()) return Fail(kName, excluded.status().message());
  std::vector<SessionManifest> sessions;
  std::stringstream list(FLAGS_session);
  for (std::string path; std::getline(list, path, ',');) {
    if (path.empty()) return Fail(kName, "--session: empty path in the list");
    StatusOr<SessionManifest> s = ReadSessionYaml(path);
    if (!s.ok()) return Fail(kName, s.status().message());
    s->max_time_jitter = FLAGS_max_time_jitter;
    const Status ex = ExcludeChannels(*excluded, &*s);
    if (!ex.ok()) return Fail(kName, ex.message());
    sessions.push_back(std::move(*s));
  }
  std::optional<Calibration> init;
  if (!FLAGS_init.empty()) {
    StatusOr<Calibration> c = ReadCalibrationJson(FLAGS_init);
    if (!c.ok()) return Fail(kName, c.status().message());
    init = std::move(*c);
  }
  RefineSettings settings;  // the flags, translated once (refine/refine_settings.h)
  settings.loss = FLAGS_loss;
  settings.loss_scale_sigma = FLAGS_loss_scale_sigma;
  settings.bin_frames = FLAGS_bin_frames;
  settings.refine_encoder_zeros = FLAGS_refine_encoder_zeros;
  settings.refine_mount_rotation = FLAGS_refine_mount_rotation;
  settings.refine_mount_origin = FLAGS_refine_mount_origin;
  settings.refine_dp_slider = FLAGS_refine_dp_slider;
  settings.rig_max_passes = FLAGS_rig_max_passes;
  settings.rest_max_noise_ratio = FLAGS_rest_max_noise_ratio;
  settings.rest_offset_tolerance_mm_s2 = FLAGS_rest_offset_tolerance_mm_s2;
  settings.rest_attitude_false_alarm = FLAGS_rest_attitude_false_alarm;
  settings.threads = FLAGS_threads;
  StatusOr<RefineOptions> from_flags = RefineOptionsFrom(settings);
  if (!from_flags.ok()) return Fail(kName, from_flags.status().message());
  RefineOptions options = std::move(*from_flags);
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  options.progress = progress.get();
  Warnings warnings;
  StatusOr<RefineResult> r = Refine(sessions, init, options, &warnings);
  progress.reset();
  if (!r.ok()) return Fail(kName, r.status().message());
  const Status s = WriteCalibrationJson(FLAGS_out, r->calibration);
  if (!s.ok()) return Fail(kName, s.message());
  PrintWarnings(kName, warnings);
  if (!FLAGS_quiet) {
    std::cout << FormatRefineReport(*r) << "written " << FLAGS_out << "\n";
  }
  return 0;
}

}  // namespace shct::apps
