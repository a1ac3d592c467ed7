// The kinematics options as given, translated once; see kinematics/kinematics_settings.h.
#include "kinematics/kinematics_settings.h"

#include "kinematics/kinematics_ml.h"

namespace shct {

StatusOr<KinematicsFileOptions> KinematicsFileOptionsFrom(const KinematicsSettings& s) {
  KinematicsFileOptions o;
  StatusOr<KinematicsMethod> method = ParseKinematicsMethod(s.method);
  if (!method.ok()) return method.status();
  o.method = *method;
  o.sigma = s.sigma;
  StatusOr<InconsistencyPolicy> policy = ParseInconsistencyPolicy(s.on_inconsistent);
  if (!policy.ok()) return policy.status();
  o.on_inconsistent = *policy;
  o.consistency.false_alarm = s.consistency_false_alarm;
  o.consistency.window_frames = s.consistency_window_frames;
  SHCT_RETURN_IF_ERROR(o.consistency.Check());
  if (s.threads < 0)
    return Status::Error("--threads=" + std::to_string(s.threads) +
                         ": expected 0 (one per core) or more");
  o.threads = s.threads;
  if (!s.point_mm.empty()) {
    StatusOr<Eigen::Vector3d> p = ParsePointMm(s.point_mm);
    if (!p.ok()) return p.status();
    o.point_mm = *p;
  }
  return o;
}

}  // namespace shct
