#pragma once
// Options of the rig description's part of the uncertainty budget of calibrate-mp,
// -dp and -gyro (issue 18; the method: rig/rig_regression.h AddRigBudget). In its own
// header because the procedures' public options (MpOptions, DpOptions, GyroOptions)
// hold it.

#include <cstdint>

#include "core/progress.h"
#include "core/status.h"
#include "models/filters.h"

namespace shct {

struct RigBudgetOptions {
  bool enabled = true;  // false: no rig component (refine's start values)
  // Dither draws of the encoder quantisation (0: no encoder_resolution component).
  // With M draws the component is within ≈ 1/√(2M) of its value (32: 12.5 %).
  int resolution_draws = 32;
  uint64_t seed = 18;  // of the dither draws (fixed: the output is reproducible)
  // The proxy of the true angle for the dither draws (a 4th-order 10 Hz low-pass: the
  // rigs move below 3 Hz).
  LowPassOptions smoothing{/*order=*/4, /*cutoff_hz=*/10.0};
  // Parameters the caller estimates itself (refine --refine_encoder_zeros,
  // --refine_mount_rotation, --refine_mount_origin; refine/refine.h "Uncertainty
  // budget"): left out of the re-fits, their σ is in the caller's own covariance. All
  // false: every stated σ (calibrate-mp, -dp, -gyro).
  bool skip_encoder_zeros = false;
  bool skip_mount_rotation = false;
  bool skip_mount_origin = false;
  // Only the rig lengths (joint points, mount origins): refine's accelerometer modes
  // from its linear DP start (refine/refine.h "Uncertainty budget").
  bool lengths_only = false;
  // Not owned; null = silent. The re-fits as a phase "uncertainty budget" (count of
  // re-fits, total unknown); a cancelled meter (core/progress.h) stops them between
  // two re-fits: AddRigBudget returns Status::Error(kCancelledMessage). The procedures
  // (calibrate-mp, -dp, -gyro) set it to their own options.progress.
  ProgressMeter* progress = nullptr;
  Status Check() const;
};

// A procedure's options.budget with its options.progress as the re-fits' meter.
template <typename ProcedureOptions>
RigBudgetOptions BudgetWithProgress(const ProcedureOptions& options) {
  RigBudgetOptions budget = options.budget;
  budget.progress = options.progress;
  return budget;
}

}  // namespace shct
