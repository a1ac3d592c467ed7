// shct inspect --session=S.yaml | --trial=T.csv [--helmet=H.yaml] [--rig=R.yaml]

#include <iostream>

#include "apps/command.h"
#include "apps/flags.h"
#include "health/channel_selection.h"
#include "health/inspect.h"
#include "records/helmet_yaml.h"
#include "records/rig_yaml.h"
#include "records/session_yaml.h"
#include "session/trial_options.h"

namespace shct::apps {

int RunInspect() {
  const char* kName = "inspect";
  if (FLAGS_session.empty() == FLAGS_trial.empty())
    return Fail(kName, "give exactly one of --session=S.yaml or --trial=T.csv");
  StatusOr<std::vector<std::string>> excluded =
      ParseChannelList("exclude_channels", FLAGS_exclude_channels);
  if (!excluded.ok()) return Fail(kName, excluded.status().message());
  SessionInspection inspection;
  std::unique_ptr<ProgressMeter> progress = MakeProgressMeter();
  if (!FLAGS_session.empty()) {
    StatusOr<SessionManifest> session = ReadSessionYaml(FLAGS_session);
    if (!session.ok()) return Fail(kName, session.status().message());
    session->max_time_jitter = FLAGS_max_time_jitter;
    const Status ex = ExcludeChannels(*excluded, &*session);
    if (!ex.ok()) return Fail(kName, ex.message());
    std::cout << "session " << session->session << "  (" << session->path << ")\n"
              << "helmet " << session->helmet_path << ": "
              << session->helmet_description.accelerometers.size() << " accelerometers, "
              << session->helmet_description.gyroscopes.size() << " gyroscopes, "
              << session->helmet_description.sites.size() << " sites, "
              << session->helmet_description.markers.size() << " markers\n";
    if (!excluded->empty())
      std::cout << "excluded (--exclude_channels, not read or required): "
                << JoinChannels(*excluded) << "\n";
    std::cout << "\n";
    RestCheckOptions rest_check;
    rest_check.max_noise_ratio = FLAGS_rest_max_noise_ratio;
    SHCT_CHECK_OPTIONS(kName, rest_check);
    inspection = InspectSession(*session, progress.get(), rest_check);
  } else {
    std::vector<std::string> required = {"t"};
    std::map<std::string, std::string> labels;
    if (!FLAGS_helmet.empty()) {
      StatusOr<HelmetDescription> helmet = ReadHelmetYaml(FLAGS_helmet);
      if (!helmet.ok()) return Fail(kName, helmet.status().message());
      const Status ex = ExcludeChannels(*excluded, &*helmet);
      if (!ex.ok()) return Fail(kName, ex.message());
      if (!excluded->empty())
        std::cout << "excluded (--exclude_channels, not required): "
                  << JoinChannels(*excluded) << "\n\n";
      required.insert(required.end(), helmet->accelerometers.begin(),
                      helmet->accelerometers.end());
      labels = ColumnLabels(*helmet, SessionManifest());
    }
    if (!FLAGS_rig.empty()) {
      StatusOr<RigDescription> rig = ReadRigYaml(FLAGS_rig);
      if (!rig.ok()) return Fail(kName, rig.status().message());
      for (const auto& j : rig->joints) required.push_back(j.encoder);
    }
    TrialInspection t = InspectTrial(FLAGS_trial, required, progress.get(),
                                     FLAGS_max_time_jitter, labels);
    if (!t.ok) inspection.problems.push_back(t.error);
    inspection.trials.push_back(std::move(t));
  }
  progress.reset();
  std::cout << FormatInspection(inspection);
  if (!inspection.ok()) {
    std::cerr << "shct inspect: " << inspection.problems.size()
              << " invalid trial(s); first: " << inspection.problems.front() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace shct::apps
