#pragma once
// A batch's results against a known truth (`shct demo`, step 8): the impact criteria of
// each trial's true kinematics, with the same definitions and filters the batch
// applies to the measured ones, so that a measured metric and its σ can be compared
// with the truth (impact/impact_results.h FormatImpactAgainstTruth).

#include <string>
#include <vector>

#include "core/status.h"
#include "impact/impact_metrics.h"

namespace shct {

// ComputeImpactMetrics with `options` of each kinematics CSV of `truth_paths` (SPEC §5.5;
// e.g. the simulator's impact_k_truth.csv), in order. Errors: the first file that
// cannot be read or whose metrics cannot be computed.
StatusOr<std::vector<ImpactMetrics>> TruthImpactMetrics(
    const std::vector<std::string>& truth_paths, const ImpactOptions& options);

}  // namespace shct
