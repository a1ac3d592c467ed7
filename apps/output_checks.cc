// The inputs of the commands; see apps/output_checks.h.
#include "apps/output_checks.h"

#include <sstream>

#include "records/session_yaml.h"

namespace shct::apps {

void AddFlagInput(const std::string& flag,
                  const std::string& value,
                  std::vector<NamedInput>* inputs) {
  if (!value.empty()) inputs->push_back({"--" + flag + "=" + value, value});
}

void AddSessionInputs(const SessionManifest& session, std::vector<NamedInput>* inputs) {
  inputs->push_back({session.path + " (session manifest)", session.path});
  inputs->push_back(
      {session.helmet_path + " (helmet of " + session.path + ")", session.helmet_path});
  for (const TrialEntry& t : session.trials) {
    const std::string at = session.path + ":" + std::to_string(t.manifest_line);
    inputs->push_back(
        {t.file_path + " (" + TrialKindName(t.kind) + " trial of " + at + ")",
         t.file_path});
    if (!t.rig_path.empty())
      inputs->push_back({t.rig_path + " (rig of " + at + ")", t.rig_path});
  }
}

void AddSessionListInputs(const std::string& list, std::vector<NamedInput>* inputs) {
  std::stringstream in(list);
  for (std::string path; std::getline(in, path, ',');) {
    if (path.empty()) continue;
    AddFlagInput("session", path, inputs);
    StatusOr<SessionManifest> s = ReadSessionYaml(path);
    if (s.ok()) AddSessionInputs(*s, inputs);
  }
}

}  // namespace shct::apps
