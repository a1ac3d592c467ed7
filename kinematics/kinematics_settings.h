#pragma once
// The kinematics options of `shct kinematics` (and of `shct impact --calibration`) as a
// user gives them: apps/flags.cc --method, --sigma, --point_mm, --threads,
// --on_inconsistent, --consistency_false_alarm, --consistency_window_frames, and the
// keyword arguments of shct.kinematics / shct.impact_metrics (the same names, text
// forms and defaults). Their one translation, checked, into KinematicsFileOptions: both
// front ends fill a KinematicsSettings and call KinematicsFileOptionsFrom, so that a
// value the CLI refuses is refused by Python with the same one-line message. (`shct
// impact` copies method, point_mm, consistency and on_inconsistent from the result into
// its CalibratedSourceOptions, impact_batch/impact_batch.h.)

#include <string>

#include "core/status.h"
#include "kinematics/consistency_options.h"
#include "kinematics/kinematics.h"

namespace shct {

struct KinematicsSettings {
  std::string method = "pinv";           // pinv or ml (kinematics/kinematics_ml.h)
  bool sigma = false;                    // the σ columns
  std::string point_mm;                  // "x,y,z" mm of {H}; "" = the origin
  int threads = 0;                       // 0 = one per core up to 4; at least 0
  std::string on_inconsistent = "warn";  // warn, refuse or exclude
  double consistency_false_alarm = ConsistencyOptions().false_alarm;
  int consistency_window_frames = ConsistencyOptions().window_frames;
};

// In the CLI's order: the method (ParseKinematicsMethod), the policy
// (ParseInconsistencyPolicy), the consistency options (ConsistencyOptions::Check),
// --threads ("--threads=<n>: expected 0 (one per core) or more"), --point_mm
// (ParsePointMm); the first error's message.
StatusOr<KinematicsFileOptions> KinematicsFileOptionsFrom(const KinematicsSettings& s);

}  // namespace shct
