#pragma once
// Reading the trials of a session for a calibration procedure: the reader options come
// from the helmet and the entry's rig (TrialOptionsFor), and errors keep the reader's
// file:line:col message.

#include <map>
#include <string>
#include <vector>

#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "core/trial.h"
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

// `progress` (may be null) shows the reading (TrialReadOptions::progress).
StatusOr<Trial> LoadSessionTrial(const SessionManifest& session,
                                 const TrialEntry& entry,
                                 Warnings* warnings,
                                 ProgressMeter* progress = nullptr);

// The entries of `kind`; an error naming the manifest and the missing kind if there
// are none ("session.yaml: no 'dp_static' trial (needed by calibrate-dp)").
StatusOr<std::vector<const TrialEntry*>> RequireTrials(const SessionManifest& session,
                                                       TrialKind kind,
                                                       const std::string& needed_by);

}  // namespace shct
