#include "session/session_trials.h"

#include "io/trial_csv.h"
#include "session/trial_options.h"

namespace shct {

StatusOr<Trial> LoadSessionTrial(const SessionManifest& session,
                                 const TrialEntry& entry,
                                 Warnings* warnings,
                                 ProgressMeter* progress) {
  TrialReadOptions options = TrialOptionsFor(session, entry);
  options.progress = progress;
  return ReadTrial(entry.file_path, options, warnings);
}

StatusOr<std::vector<const TrialEntry*>> RequireTrials(const SessionManifest& session,
                                                       TrialKind kind,
                                                       const std::string& needed_by) {
  std::vector<const TrialEntry*> out = session.TrialsOfKind(kind);
  if (out.empty()) {
    return Status::Error(session.path + ": no '" + TrialKindName(kind) +
                         "' trial (needed by " + needed_by + ")");
  }
  return out;
}

}  // namespace shct
