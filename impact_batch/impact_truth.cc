// The truth side of an impact comparison; see impact_batch/impact_truth.h.
#include "impact_batch/impact_truth.h"

#include "io/kinematics_csv.h"

namespace shct {

StatusOr<std::vector<ImpactMetrics>> TruthImpactMetrics(
    const std::vector<std::string>& truth_paths, const ImpactOptions& options) {
  std::vector<ImpactMetrics> out;
  for (const std::string& path : truth_paths) {
    StatusOr<KinematicsSeries> truth = ReadKinematicsCsv(path);
    if (!truth.ok()) return truth.status();
    StatusOr<ImpactMetrics> m = ComputeImpactMetrics(*truth, options, nullptr);
    if (!m.ok()) return m.status();
    out.push_back(*m);
  }
  return out;
}

}  // namespace shct
