#pragma once
// `shct calibrate-mp` (seed script II, "Taratura MP"; SPEC §4 "MP"): sensitivity, axis
// and offset of every accelerometer from the single pendulum, with the positions taken
// from a previous calibration (normally SO, `--positions`).
//
// Frames and units (SPEC §2, §3): {0} z up, g = (0, 0, −g₀) in {0} with g₀ the rig's
// gravity_mm_s2; {H} fixed to the pendulum by the mount of each rig description; mm,
// s, rad, V.
//
// Method. For every `mp` trial (normally two mountings: mp_x, and mp_y with the helmet
// remounted rotated 90° about the vertical):
//  1. θ = rad(enc − zero) (SPEC §4.2); θ̇, θ̈ by the zero-phase Butterworth low-pass and
//     central differences (SPEC §4.1, models/filters.h), and from them, analytically,
//     ω_H, ω̇_H and (a₀ − g)_H of the helmet origin (models/rig_kinematics.h).
//  2. The first and last edge_trim_s of the trial are dropped: there the filter's odd
//     extension biases θ̈ (filters.h: ≈ f_s/f_c frames; the default 0.3 s is three times
//     1/f_c at the default 10 Hz).
//  3. With rᵢ the position of channel i from `positions`, the specific force of the
//     element in {H} (SPEC §3)
//         fᵢ(t) = (aᵢ − g)_H = (a₀ − g)_H + W rᵢ,   W = F(ω̇_H) + F(ω_H)².
//  4. Per channel, over the frames of every trial stacked (one session: one offset),
//         [Sᵢ nᵢᵀ, Oᵢ] = argmin Σ_t (Vᵢ(t) − [Sᵢ nᵢᵀ, Oᵢ]·[fᵢ(t); 1])²,
//         Sᵢ = |Sᵢ nᵢᵀ|, nᵢ = Sᵢ nᵢᵀ / Sᵢ,
//     by estimators/linear_least_squares.h (column-scaled QR + SVD), with the
//     regression's predicted covariance C_stat.
//  5. The positions' own error (issue 18), common to every frame: it biases S and n
//     by about |W| δr / |f| (~0.3 % for 2 mm on the default rig), far above C_stat. With
//     θ = [Sᵢnᵢᵀ, Oᵢ], residuals e_t = θ·x_t − V_t, x_t = [fᵢ(t); 1], a position error
//     δr moves x_t by [W_t δr; 0], so ∂e_t/∂r = (Sᵢnᵢ)ᵀ W_t and, to first order
//     (estimators/linear_least_squares.h InputJacobian, the code DP uses for its static
//     term),
//         G = ∂θ̂/∂r = −(XᵀX)⁻¹ Σ_t x_t (Sᵢnᵢ)ᵀ W_t = −X⁺ E,   C_θ = C_stat + G C_r Gᵀ,
//     C_r = diag(std.position_mm²) of `positions` (diagonal: the file carries no
//     correlations, and the dominant component, element location, is independent per
//     coordinate; SO's tip and marker-model parts are correlated across coordinates and
//     channels of a site, and that is left out). C_θ goes through
//     estimators/channel_fit.h to S, n, O. A channel whose position has no std (e.g. a
//     truth file) gets C_stat alone, with a warning.
//     Provenance "uncertainty_budget" (core/uncertainty_budget.h), per channel:
//     sensitivity, axis_deg, offset as statistical (C_stat) and so_positions (G C_r Gᵀ),
//     each mapped through channel_fit alone: both maps are linear in the covariance,
//     so the two add in quadrature to the reported std exactly; position_x/y/z_mm as
//     the positions' own provenance gives them (copied when present).
//
// Uncertainty budget (issue 18, core/uncertainty_budget.h): the std reported is the
// root sum of squares of the regression's ("statistical") and the rig description's
// components (rig_geometry, encoder_zero, encoder_resolution, gravity, time_base), each
// channel's listed in provenance "uncertainty_budget": the rig files' and the session's
// stated σ re-fitted by rig/rig_regression.h AddRigBudget (options.budget).
//
// Excitation (rig/rig_regression.h). A pendulum swinging about one axis u keeps every
// specific force in the plane ⟂ u (gravity, tangential and centripetal terms all are),
// so Sᵢnᵢ·u is not excited by one mounting: the second mounting (another axis in {H})
// is what makes the problem solvable. Per channel the centred fᵢ(t) must vary by at
// least min_excitation_mm_s2 rms along every direction of {H}, else the call is refused
// naming the trials and the direction not excited. Below warn_excitation_mm_s2 the
// calibration is computed but a warning names the poorly determined parameters: a
// pendulum swinging freely has no tangential specific force at the bob (θ̈ = −(g/L) sin θ
// exactly), so only the lever arms rᵢ (~100 mm) excite the directions ⟂ the rod: 60–400
// mm/s² (0.006–0.04 g₀) on the simulated rig, against 2900–3400 mm/s² (~0.3 g₀) when the
// pendulum is driven off its natural frequency.
//
// Example usage:
//   StatusOr<Calibration> positions = ReadCalibrationJson("A_so.json");
//   Warnings warnings;
//   StatusOr<MpResult> mp = CalibrateMp(*session, *positions, MpOptions(), &warnings);
//   if (!mp.ok()) return mp.status();  // "mp_x.csv: ... is not excited ..."

#include <cstddef>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "health/channel_health.h"
#include "models/filters.h"
#include "rig/rig_budget_options.h"

namespace shct {

struct MpOptions {
  // Encoder differentiation (SPEC §4.1). The pendulum moves below ~2 Hz; a 4th-order
  // 10 Hz cut-off passes it to within 1e-8 in amplitude and keeps the second derivative
  // of the 0.01° encoder quantisation at ~0.01 rad/s² rms.
  LowPassOptions lowpass{/*order=*/4, /*cutoff_hz=*/10.0};
  // Dropped at each end of every trial, s (filter edges; see step 2).
  double edge_trim_s = 0.3;
  // Refusal: smallest rms variation of the specific force along any direction of {H},
  // mm/s² (1e-4 g₀: far above the rounding of a degenerate design, far below any
  // usable one).
  double min_excitation_mm_s2 = 1.0;
  // Warning: below this rms variation along some direction (≈ 0.1 g₀), mm/s².
  double warn_excitation_mm_s2 = 1000.0;
  // Frames needed after trimming, over all trials.
  size_t min_frames = 100;
  // Broken channels (health/channel_health.h), checked on every mp trial and on the fit:
  // named in the warnings and provenance "channel_health", marked "health" in the
  // output (estimate kept); the others are calibrated as usual. A channel marked in
  // `positions` is warned about (its position is used as given).
  ChannelHealthOptions health;
  // The rig description's components of the uncertainty budget (rig/rig_regression.h
  // AddRigBudget): the rig files' and the session's stated σ, re-fitted.
  // > 0: the channels' noise σ per sample, V, stated instead of estimated from the
  // residuals (estimators/linear_least_squares.h stated_sigma): the statistical
  // component is then stated_noise_v² (XᵀX)⁻¹ mapped to S, n, O. `shct plan`
  // predicts the command's σ on the plan's noise-free trials this way
  // (plan/plan_prediction.h). 0 (default): the residuals' σ̂, as always.
  double stated_noise_v = 0.0;
  RigBudgetOptions budget;

  // Not owned; null = silent. Shows the reading of each trial (core/progress.h).
  ProgressMeter* progress = nullptr;

  Status Check() const;
};

struct MpResult {
  // Per accelerometer channel (helmet order): S, n, O with std (sensitivity, axis_deg,
  // offset); position_mm (and std.position_mm if present) copied from `positions`.
  // Provenance: method, trials and frames used, residual RMS, excitation, warnings.
  Calibration calibration;
  std::vector<size_t> frames_used_per_trial;  // manifest order of the mp trials
  // Per channel (helmet order): the smallest excitation (mm/s², see above).
  std::vector<double> min_excitation_mm_s2;
};

// Errors (one line, naming the file): no mp trial, a trial without rig or channel, too
// short, a channel missing from `positions`, a direction not excited (e.g. one mounting
// only), a rank-deficient design. `warnings` (may be null) receives the readers'
// warnings and the ill-conditioning warning (also in the provenance).
StatusOr<MpResult> CalibrateMp(const SessionManifest& session,
                               const Calibration& positions,
                               const MpOptions& options,
                               Warnings* warnings);

}  // namespace shct
