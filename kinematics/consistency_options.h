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
  // Window length, frames (at least kMinConsistencyWindowFrames): 100 = 0.1 s at
  // 1 kHz, 5 ms at 20 kHz — short enough that an impact's quiet frames, where the
  // calibration's share is small, are tested apart from its peak.
  int window_frames = 100;
  // a: the calibration's share of E[χ²] allowed beyond its expectation (1: a window
  // whose calibration part is twice what its covariance predicts passes).
  double calibration_allowance = 1.0;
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
