#pragma once
// The refinement's record of itself (refine/refine.h "Provenance"): the provenance
// entries of a pass, those of the rig parameters' outer loop, and the phases' time.

#include <ceres/ceres.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "refine/refine_problem.h"
#include "session/provenance.h"

namespace shct {

// Provenance "timing_s": the phases of RefineResult::Timing, s.
nlohmann::ordered_json TimingJson(const RefineResult::Timing& t);

// The entries of one pass (trials and frames, residual rms per channel, noise σ, loss,
// per-trial residuals, solver, initialisation, covariance, unobservable, filter, gyro
// voltages, binning); sets result->binning.
void AddRefineProvenance(const RefineData& data,
                         const RefineOptions& options,
                         const std::optional<Calibration>& init,
                         const RefineStart& start,
                         const RefineFit& fit,
                         const ceres::Solver::Summary& summary,
                         RefineResult* result,
                         Provenance* provenance);

// provenance "rig_parameters" (refine/rig_parameters.h): the slots selected, passes,
// convergence and per rig the nominal, refined, correction and std of every slot.
nlohmann::ordered_json RigParametersProvenance(const RefineOptions& options,
                                               const std::vector<RigParameters>& rigs,
                                               int passes,
                                               bool converged);

}  // namespace shct
