#pragma once
// Encoder-only reference kinematics of the helmet on a rig (seed script VII
// "Confronto DP"; SPEC §4 "DP reference", §4.1, §4.2).
//
// Per frame, from the encoder columns alone (models/rig_kinematics.h): joint angles
// θₖ = rad(encₖ − zeroₖ), their rates θ̇ₖ, θ̈ₖ by zero-phase Butterworth low-pass and
// central differences (models/filters.h, `options`), and the chain's closed-form
// kinematics, expressed in the helmet frame {H}:
//   ω_H = Rᵀ Σₖ aₖ θ̇ₖ   (rad/s),
//   ω̇_H = Rᵀ ω̇          (rad/s², with the Coriolis terms ωₖ₋₁ × aₖ θ̇ₖ),
//   (a₀ − g)_H = Rᵀ (a₀ − g)  (mm/s², a₀ of the helmet origin, g = (0, 0, −g₀) in {0}).
// The sensors (acc_, gyro_) are not used: this is the independent witness the helmet's
// own kinematics (kinematics/kinematics.h) is verified against (verify/verify.h).
//
// Edges: θ̇, θ̈ inherit the filter's edge behaviour (models/filters.h: biased in the
// first/last ≈ f_s/f_c frames of a moving rig); Verify trims them.
// Memory: the filter is non-causal (forward–backward), so the whole trial is in memory.

#include <string>

#include "core/kinematics.h"
#include "core/progress.h"
#include "core/rig.h"
#include "core/status.h"
#include "core/trial.h"
#include "models/filters.h"

namespace shct {

// One sample per frame of `trial`, t from its `t` column. Errors as RigStatesFromTrial
// (no joints, encoder column missing, too few frames, invalid `options`), naming the
// trial's file.
StatusOr<KinematicsSeries> DpReference(const RigDescription& rig,
                                       const Trial& trial,
                                       const LowPassOptions& options);

// On files: the rig YAML (SPEC §5.3), the trial (CSV or .mat, only `t` and the rig's
// encoder columns are read), the kinematics CSV (SPEC §5.5) written atomically.
// `warnings` (may be null) receives the reader's warnings. `progress` (may be null)
// shows the reading (bytes), the filter and rig kinematics, then the frames written.
// `max_time_jitter`: the reader's timestamp tolerance (TrialReadOptions).
Status ComputeDpReferenceFile(const std::string& rig_path,
                              const std::string& trial_path,
                              const std::string& out_path,
                              const LowPassOptions& options,
                              Warnings* warnings = nullptr,
                              ProgressMeter* progress = nullptr,
                              double max_time_jitter = kDefaultMaxTimeJitter);

}  // namespace shct
