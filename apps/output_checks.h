#pragma once
// The inputs of the commands, for io/output_path.h's CheckOutputIsNotAnInput: every file
// flag, and for the commands that read session manifests the files those name (helmet,
// rigs, trials), so that `--out` (or `--mat`) can never overwrite what the run reads.

#include <string>
#include <vector>

#include "core/session.h"
#include "io/output_path.h"

namespace shct::apps {

// "--<flag>=<value>" with path `value`; nothing if `value` is empty.
void AddFlagInput(const std::string& flag,
                  const std::string& value,
                  std::vector<NamedInput>* inputs);

// The manifest itself, its helmet, every rig and every trial file.
void AddSessionInputs(const SessionManifest& session, std::vector<NamedInput>* inputs);

// Each manifest of a comma-separated --session list and its files. A manifest that
// cannot be read is skipped here (the command itself then reports it, in its words).
void AddSessionListInputs(const std::string& list, std::vector<NamedInput>* inputs);

}  // namespace shct::apps
