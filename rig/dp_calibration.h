#pragma once
// `shct calibrate-dp` (seed script III, "Taratura DP"; SPEC §4 "DP static" and "DP
// positions", seed eq. 15): sensitivity and axis of every accelerometer from attitudes
// held on the double pendulum, then positions and offsets from a dynamic trial.
//
// Frames and units (SPEC §2, §3): {0} z up, g = (0, 0, −g₀) in {0} with g₀ the rig's
// gravity_mm_s2; {H} fixed by the rig mount; mm, s, rad, V. Rig kinematics from the two
// encoders: models/rig_kinematics.h (θ = rad(enc − zero), θ̇ and θ̈ by filtered
// differentiation, SPEC §4.1).
//
// 1. Rest detection (dp_static). A frame is at rest when the encoder-derived angular
//    velocity and acceleration of the helmet are both small,
//        |ω_H| ≤ rest_rate_deg_s   and   |ω̇_H| ≤ rest_accel_deg_s2
//    (for the DP's perpendicular axes |ω|² = θ̇₁² + θ̇₂²). A run of consecutive rest
//    frames lasting at least min_hold_s is a hold; hold_margin_s is dropped at each end
//    of it (the frames next to a move, where the filtered rates have not settled and
//    the rig may still creep). What remains are the frames kept for that attitude.
//    Holds whose mean gravity directions in {H} are within same_attitude_deg of each
//    other count as one distinct attitude.
// 2. Sensitivity and axis (SPEC §4 "DP static", as SO): per kept frame
//        −g_H = R₀ₕᵀ (0, 0, g₀),   R₀ₕ from the raw (unfiltered) encoder angles,
//    and per channel [Sᵢ nᵢᵀ, Oᵢ] = argmin Σ_t (Vᵢ − [Sᵢ nᵢᵀ, Oᵢ]·[−g_H; 1])², one
//    factorisation for all channels (estimators/linear_least_squares.h), Sᵢ = |Sᵢnᵢᵀ|,
//    nᵢ = Sᵢnᵢᵀ/Sᵢ, std propagated (estimators/channel_fit.h). Refused when fewer than
//    min_attitudes distinct attitudes are held, or when their gravity directions are
//    (nearly) coplanar: with u the unit gravity direction of the kept frames,
//    sqrt(λ_min(Cov u)) < min_gravity_spread (the axis component ⟂ that plane, or, for
//    directions on a cone, the axis component along the cone's axis, is then confounded
//    with the offset). Same measure and default as SO (so/so_calibration.h).
// 3. Positions and offsets (SPEC §4 "DP positions", seed eq. 15), dp_dynamic trials,
//    edge_trim_s dropped at each end (filter edges): with pᵢ = Sᵢ nᵢ from step 2 and
//    (a₀ − g)_H, W = F(ω̇_H) + F(ω_H)² from the encoders,
//        [rᵢ; Oᵢ] = argmin Σ_t (Vᵢ − pᵢᵀ(a₀ − g) − [pᵢᵀ W, 1][rᵢ; Oᵢ])².
//    The offset of step 3 is the one reported (same session; the dynamic trial is the
//    later one). The std of rᵢ and Oᵢ is the regression's plus, to first order, that of
//    pᵢ from step 2: x = A(p)⁺ (V − F₀ p), so dx = −A⁺ F dp with F the rows
//    fᵢ(t)ᵀ = ((a₀ − g) + W rᵢ)ᵀ, and Cov x += A⁺F Σ_p (A⁺F)ᵀ (it matters for Oᵢ: the
//    mean specific force is ~g₀, so 0.03 % of p is a few µV).
//    Excitation: a 1 mm error of rᵢ along a unit direction d changes the modelled
//    specific force along nᵢ by nᵢᵀ W d mm/s²; per channel the centred rows nᵢᵀ W(t)
//    (unit s⁻², i.e. mm/s² per mm) must vary by at least min_position_excitation_s2 rms
//    along every direction (rig/rig_regression.h), else the trial is refused as too
//    gentle to locate the positions (a motion about one axis only never excites the
//    coordinate along it; tiny amplitudes excite nothing). A position std above
//    warn_position_std_mm is warned about.
// 4. Broken channels (health/channel_health.h): every dp_static and dp_dynamic trial is
//    checked for dead and railed channels, the static fit (S, residual) and the
//    dynamic fit (residual) for implausible ones. A broken channel is named in the
//    warnings and in provenance "channel_health" and marked "health" in its entry; it
//    keeps its static S, n, O and, when its design allows, its fitted position (else
//    position 0 without std); its own excitation or rank refusal does not stop the
//    others, which are calibrated as usual.
//
// 5. Uncertainty budget (issue 18, core/uncertainty_budget.h): the std reported is the
//    root sum of squares of the regression's ("statistical") and the rig description's
//    components (rig_geometry, encoder_zero, encoder_resolution, gravity, time_base),
//    each channel's listed in provenance "uncertainty_budget": the rig files' and the
//    session's stated σ re-fitted by rig/rig_regression.h AddRigBudget (options.budget).
// 6. Per-channel covariance (issue 18; covariance.channels, SPEC §5.4 "shct-covariance/1"
//    blocks over S, n_x, n_y, n_z, r_x, r_y, r_z, n ambient with rank 2; no offset):
//    step 3 fits rᵢ at the static pᵢ, so its error holds −A⁺F dp, correlated with the
//    static errors of S and n. With dS = nᵀdp and dn = (I − n nᵀ) dp / S the
//    statistical block is M Σ_p Mᵀ + diag(0, 0, Cov_fit(r)), M = [nᵀ; (I − n nᵀ)/S;
//    (A⁺F)ᵣ (sign kept)] (7×3); the budget's other components that are not
//    cross-channel modes (encoder_resolution) are added on the diagonal (the axis'
//    isotropically in its tangent plane), so that block + Σₘ d dᵀ holds each std's
//    variance, as kinematics/kinematics_ml.h CalibrationUncertainty takes it. Without
//    the blocks (files written before) the channel's S, axis and position are drawn
//    independently from their std, and the σ of what they move together at an impact
//    (HIC, peak |a|, peak |ω̇|: benchmarks/README.md) came out 5–13 % too large.
//    A channel left unfitted (marked broken, no position std) gets no block.
//
// Example usage:
//   Warnings warnings;
//   StatusOr<DpResult> dp = CalibrateDp(*session, DpOptions(), &warnings);
//   if (!dp.ok()) return dp.status();  // "dp_static.csv: gravity directions coplanar"
//   WriteCalibrationJson("A_dp.json", dp->calibration);

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "health/channel_health.h"
#include "models/filters.h"
#include "models/rig_kinematics.h"
#include "rig/rig_budget_options.h"

namespace shct {

class RigTrialCache;  // rig/rig_regression.h

struct DpOptions {
  // Encoder differentiation (SPEC §4.1). The DP moves below ~3 Hz; a 4th-order 10 Hz
  // cut-off passes 3 Hz to within 3e-5 in amplitude and keeps θ̈ of the 0.01° encoder
  // quantisation at ~0.01 rad/s² rms.
  LowPassOptions lowpass{/*order=*/4, /*cutoff_hz=*/10.0};

  // ---- Rest detection (dp_static), step 1.
  // |ω_H| at rest, deg/s. A still encoder gives 0; a code flickering by one 0.01° step
  // gives < 0.5 deg/s after the 10 Hz filter.
  double rest_rate_deg_s = 0.5;
  // |ω̇_H| at rest, deg/s² (20 deg/s² ≈ 0.35 rad/s²: above a flickering code, below
  // any real move); the margins below remove the slow ends of the moves.
  double rest_accel_deg_s2 = 20.0;
  // Shortest hold, s (the simulator's shortest hold is 0.3 s).
  double min_hold_s = 0.2;
  // Dropped at each end of every hold, s (≈ the filter's settling, 1/f_c at 10 Hz,
  // plus the creep of the move's end).
  double hold_margin_s = 0.05;
  // Holds closer than this in gravity direction are one distinct attitude, deg.
  double same_attitude_deg = 2.0;
  // Distinct attitudes needed: 4 parameters per channel need 4 non-coplanar
  // directions; two more leave residuals to check the fit by.
  int min_attitudes = 6;
  // Refusal: sqrt(λ_min(Cov u)) of the unit gravity directions u of the kept frames
  // (dimensionless; attitudes spread over the sphere give ≈ 0.58, coplanar ones 0).
  double min_gravity_spread = 0.1;

  // ---- Positions (dp_dynamic), step 3.
  // Dropped at each end of every dynamic trial, s (filter edges: three times 1/f_c).
  double edge_trim_s = 0.3;
  // Refusal: smallest rms of the centred nᵢᵀW(t) along any direction, s⁻² (mm/s² per
  // mm of position error). At 0.4 mV (≈ 200 mm/s²) of noise and 10⁴ frames, 1 s⁻² means
  // a position std of ≈ 2 mm along the weakest direction.
  double min_position_excitation_s2 = 1.0;
  // Warning: a position coordinate std above this, mm.
  double warn_position_std_mm = 1.0;
  // Frames needed after trimming (dynamic) and after rest detection (static).
  size_t min_frames = 100;
  // Broken channels (health/channel_health.h), checked on every dp_static and
  // dp_dynamic trial and on both fits.
  ChannelHealthOptions health;
  // The rig description's components of the uncertainty budget (rig/rig_regression.h
  // AddRigBudget): the rig files' and the session's stated σ, re-fitted.
  // > 0: the channels' noise σ per sample, V, stated instead of estimated from the
  // residuals (estimators/linear_least_squares.h stated_sigma): the statistical
  // component is then stated_noise_v² (XᵀX)⁻¹ mapped to S, n, O (and r, O of step 3).
  // `shct plan` predicts the command's σ on the plan's noise-free trials this way
  // (plan/plan_prediction.h). 0 (default): the residuals' σ̂, as always.
  double stated_noise_v = 0.0;
  RigBudgetOptions budget;

  // Not owned; null = silent. Shows the reading of each trial (core/progress.h).
  ProgressMeter* progress = nullptr;
  // Not owned; may be null. Trials already read by the caller (refine's start
  // values: rig/rig_regression.h RigTrialCache).
  RigTrialCache* trial_cache = nullptr;

  Status Check() const;
};

// A hold found by rest detection: frames [first, last) of one dp_static trial, after
// the margins.
struct RestHold {
  size_t first = 0;
  size_t last = 0;
  size_t frames() const { return last - first; }
};

// Step 1 on the rig states of one trial (sample_rate_hz > 0).
std::vector<RestHold> DetectRestHolds(const std::vector<RigState>& states,
                                      double sample_rate_hz,
                                      const DpOptions& options);

struct DpResult {
  // Per accelerometer channel (helmet order): S, n from step 2, position_mm and O from
  // step 3, each with std. Provenance: method, trials and frames, residual RMS (static
  // and dynamic), attitudes and frames kept per attitude, rest-detection thresholds,
  // filter, excitation, warnings.
  Calibration calibration;
  // One entry per hold, in trial then time order.
  std::vector<size_t> frames_kept_per_attitude;
  std::vector<Eigen::Vector3d> gravity_direction_per_attitude;  // unit g in {H}
  int distinct_attitudes = 0;
  double gravity_spread = 0.0;  // sqrt(λ_min(Cov u)), step 2
  // Per channel (helmet order), s⁻² (step 3).
  std::vector<double> position_excitation_s2;
};

// Steps 1–3 on the session's dp_static and dp_dynamic trials (several of a kind are
// pooled). Errors (one line, naming the file): a missing trial kind, a trial without
// rig or channel, too few attitudes or frames at rest, coplanar gravity directions, a
// dynamic trial too gentle to locate the positions, a rank-deficient design.
// `warnings` (may be null) receives the readers' warnings and the procedure's own.
StatusOr<DpResult> CalibrateDp(const SessionManifest& session,
                               const DpOptions& options,
                               Warnings* warnings);

// What `calibrate-dp` prints before the calibration table, one line: "static
// attitudes: 14 distinct, 14 holds; frames kept per hold: 419 437 ...".
std::string FormatDpHolds(const DpResult& r);

}  // namespace shct
