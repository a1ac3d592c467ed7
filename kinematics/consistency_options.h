#pragma once
// The consistency check's options and policy (issue 19), apart from
// kinematics/consistency.h so that kinematics/kinematics.h's file options can hold them
// (consistency.h needs the estimators of kinematics.h and kinematics_ml.h).

#include <string>

#include "core/status.h"

namespace shct {

// The detector's settings (kinematics/consistency.h "The detector").
struct ConsistencyOptions {
  // P(a clean trial is called inconsistent), per trial.
  double false_alarm = 0.01;
  // Window length, s: 0.1 s = 100 frames at 1 kHz, 2000 at 20 kHz (at least
  // kMinConsistencyWindowFrames).
  double window_s = 0.1;
  // a: the calibration's share of E[χ²] allowed beyond its expectation (3² − 1: a
  // calibration error up to 3σ passes).
  double calibration_allowance = 8.0;
  // Errors naming the option and the expected range.
  Status Check() const;
};

// --on_inconsistent: what a command does with an inconsistent trial.
enum class InconsistencyPolicy {
  kWarn,     // write the result, the verdict on stderr and in the output
  kRefuse,   // write nothing, exit non-zero naming channel(s), kind, span
  kExclude,  // re-estimate without the isolated channel(s), as --exclude_channels
};
// "warn", "refuse", "exclude"; else "--on_inconsistent=x: expected warn (...), refuse
// (...) or exclude (...)".
StatusOr<InconsistencyPolicy> ParseInconsistencyPolicy(const std::string& s);
const char* InconsistencyPolicyName(InconsistencyPolicy p);

}  // namespace shct
