#pragma once
// The options and the result of CalibrateMultipos (multipos/multipos_calibration.h), in a
// header of their own so that its stages (multipos/multipos_accelerometers.h,
// multipos/multipos_gyros.h) use them without including the orchestrator.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/status.h"
#include "multipos/multipos_holds.h"

namespace shct {

struct MultiposOptions {
  HoldOptions holds;
  // Fewest holds: the linear ellipsoid fit has 9 unknowns; 12 leaves 3 of margin.
  size_t min_holds = 12;
  // Refusal: weakest/strongest rms spread of the whitened hold means
  // (multipos/multipos_accelerometers.h). 0.05 ≈
  // holds tilted ±3° out of a plane: below it the axes' components along the weak
  // direction are not separable from the offsets.
  double min_spread_fraction = 0.05;
  double huber_sigmas = 3.0;  // Huber threshold in (inflated) σ of the residuals
  // Moves longer than this are not used for the gyros (s): the helmet was put down,
  // the holds detection missed a hold, or the gyro would integrate a long drift.
  double max_move_s = 20.0;
  ProgressMeter* progress = nullptr;  // not owned; may be null
  Status Check() const;
};

struct MultiposHoldResidual {
  Hold hold;
  Eigen::Vector3d gravity_dir;    // u_k, {H}
  std::vector<double> residual;   // per accelerometer: V̄ − model, channel unit
  double norm_error_mm_s2 = 0.0;  // mean of |a| − g₀ over the hold's frames
};

struct MultiposResult {
  Calibration calibration;  // accelerometers (position 0, not estimated), gyroscopes
  std::vector<MultiposHoldResidual> holds;
  std::string gauge;                        // how the frame was fixed (printed)
  std::vector<double> accelerometer_noise;  // σ_i, channel unit (first hold)
  // |a| − g₀ over every frame of the holds, a = A⁺(V − O) with the calibration (mm/s²):
  // rms, its within-hold part (about each hold's mean) and the hold-mean part; the
  // same with the linear initial guess.
  double norm_rms_mm_s2 = 0.0, norm_within_mm_s2 = 0.0, norm_hold_mm_s2 = 0.0;
  double initial_norm_rms_mm_s2 = 0.0;
  // Gyros: the moves used and the rms angle between the gravity carried by the
  // integrated gyros and the gravity measured after the move, deg (initial, final).
  size_t gyro_moves = 0;
  double gyro_angle_rms_deg = 0.0, initial_gyro_angle_rms_deg = 0.0;
  std::vector<double> gyro_angle_deg;  // per move
  // Per move: k, the move from hold k to hold k + 1 (0-based indices into `holds`;
  // moves longer than max_move_s are skipped, so k need not be consecutive).
  std::vector<size_t> gyro_move_from_hold;
};

}  // namespace shct
