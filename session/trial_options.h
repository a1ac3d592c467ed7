#pragma once
// The reader options a session implies for each of its trials: the columns a trial
// must hold and those it may hold (from the helmet and the entry's rig), the name
// mapping of its columns, the rails checked. What LoadSessionTrial
// (session/session_trials.h) reads with, and what `shct inspect` checks against.

#include <map>
#include <string>
#include <vector>

#include "core/session.h"
#include "io/trial_reader.h"

namespace shct {

// The columns a trial of `kind` must hold for `session`'s helmet and the entry's rig.
std::vector<std::string> RequiredColumns(const SessionManifest& session,
                                         const TrialEntry& entry);
// The reader options for a session trial: required columns, and every column the
// helmet/rig knows of as wanted (the rest is reported as ignored).
// Their column_labels are ColumnLabels(helmet, session).
TrialReadOptions TrialOptionsFor(const SessionManifest& session, const TrialEntry& entry);
// The name mapping of a session's trials (TrialReadOptions::column_labels): the
// helmet's channel and marker labels, overridden by the manifest's; a marker H1 →
// "helmet:H1" maps H1_x → "helmet:H1_x" and so on.
std::map<std::string, std::string> ColumnLabels(const HelmetDescription& helmet,
                                                const SessionManifest& session);

}  // namespace shct
