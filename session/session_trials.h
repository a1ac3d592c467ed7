#pragma once
// Reading the trials of a session for a calibration procedure: the reader options come
// from the helmet and the entry's rig (session/trial_options.h), and errors
// keep the reader's file:line:col message.

#include <vector>

#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "core/trial.h"

namespace shct {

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
