#pragma once
// The parameters of the refinement (refine/refine.h) in the solver's units, and their
// start values ("Initial values"): the linear DP and gyro calibrations, or a given
// calibration, with each session's offsets from its rest trials.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/session.h"
#include "core/status.h"
#include "core/uncertainty_budget.h"
#include "refine/refine_data.h"
#include "refine/refine_options.h"

namespace shct {

// Sensitivity blocks: accelerometers in µV/(mm/s²) (conditioning, cost_functions.h),
// gyros in V/(rad/s).
constexpr double kRefineAccUnit = 1e-6;
constexpr double kRefineGyroUnit = 1.0;

struct RefineAccParams {
  double s = 0.0;  // S / kRefineAccUnit
  Eigen::Vector3d n = Eigen::Vector3d::UnitX();
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  std::vector<double> offset;  // per session
};
struct RefineGyroParams {
  double s = 0.0;  // S / kRefineGyroUnit
  Eigen::Vector3d n = Eigen::Vector3d::UnitX();
  std::vector<double> offset;  // per session
};

struct RefineStart {
  std::vector<RefineAccParams> acc;  // helmet order
  std::vector<RefineGyroParams> gyr;
  // Gyros whose column is in no mp or dp_dynamic trial used (refine/refine.h "Trials"):
  // their S and n are held at the start values.
  std::vector<size_t> unturned;
  // Where the gyros' S and n were looked for, for the messages.
  std::string looked_at;
  // The session whose linear gyro calibration gave the gyros' start ("" if none).
  std::string gyro_init_session;
  bool init_has_gyros = false;  // init given with gyros
  // The rig description's components (rig_geometry, encoder_zero, encoder_resolution,
  // time_base; no statistical) of the linear gyro calibration's sensitivity and
  // axis_deg, per gyro: refine/refine.h "Uncertainty budget". Empty when the linear gyro
  // calibration did not run (an init with gyros) or the covariance is not computed.
  std::vector<ChannelBudget> gyro_rig_budgets;
  // The same calibration's cross-channel modes (core/calibration.h CalibrationMode) on
  // its gyros; refine keeps only the time base's (refine/refine.cc AddRefineBudget; the
  // others are its own, refine/refine_modes.h). Empty when gyro_rig_budgets is.
  std::vector<CalibrationMode> gyro_rig_modes;
};

// The start values (refine/refine.h "Initial values"); errors: a gyro no trial turns
// without a start value, an init without some channel or position, a failed linear
// initialisation.
// `start_trials` (may be null): the trials MarkStartTrials marked, as the collection of
// `data` kept them; the linear calibrations read them from there (no file is read
// twice), and they are freed.
StatusOr<RefineStart> StartValues(const std::vector<SessionManifest>& sessions,
                                  const RefineData& data,
                                  const std::optional<Calibration>& init,
                                  const RefineOptions& options,
                                  Warnings* warnings,
                                  RigTrialCache* start_trials = nullptr);

// Marks in `start_trials` the trials StartValues will read with `init`: without an
// init, the first session's dp_static and dp_dynamic trials (the linear DP calibration
// and, without an init of the gyros, the linear gyro calibration's first try).
void MarkStartTrials(const std::vector<SessionManifest>& sessions,
                     const std::optional<Calibration>& init,
                     RigTrialCache* start_trials);

// The parameters as a calibration: S, n, r and the last session's offsets at the top
// level, with session_offsets per session when there are several (no std).
Calibration RefineCalibration(const RefineData& data,
                              const std::vector<RefineAccParams>& acc,
                              const std::vector<RefineGyroParams>& gyr);

}  // namespace shct
