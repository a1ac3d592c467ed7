#pragma once
// `shct calibrate-gyro` (seed script IV, "Taratura Giro"; SPEC §4 "Gyro"): sensitivity,
// axis and offset of every gyroscope from a dynamic trial on the double pendulum.
//
// Frames and units (SPEC §2, §3): {H} fixed by the rig mount; rad, s, V.
//
// Method. For every dp_dynamic trial, θ = rad(enc − zero), θ̇ by the zero-phase
// Butterworth low-pass rate_lowpass and the 5-point central difference (SPEC §4.1;
// models/filters.h RateDerivative: flat to < 5e-9 up to 3 Hz — the 3-point difference
// after the 4th-order 10 Hz low-pass lost 11 ppm of θ̇ at 1.3 Hz and 76 ppm at 2.7 Hz,
// which came out as S too large by as much, issue 18), and the absolute angular
// velocity in {H}, ω_H = R₀ₕᵀ Σₖ aₖ θ̇ₖ (models/rig_kinematics.h RigRatesFromTrial). The
// first and last edge_trim_s of each trial are dropped (filter edges). Then per gyro j,
// over the frames of every trial stacked,
//     [Sⱼ nⱼᵀ, Oⱼ] = argmin Σ_t (Vⱼ(t) − [Sⱼ nⱼᵀ, Oⱼ]·[ω_H(t); 1])²,
//     Sⱼ = |Sⱼ nⱼᵀ|, nⱼ = Sⱼ nⱼᵀ / Sⱼ,
// one factorisation for all gyros (the design is shared; estimators/
// linear_least_squares.h), with the regression's predicted std propagated
// (estimators/channel_fit.h).
//
// Uncertainty budget (issue 18, core/uncertainty_budget.h): the std reported is the
// root sum of squares of the regression's ("statistical") and the rig description's
// components (rig_geometry, encoder_zero, encoder_resolution, gravity, time_base), each
// channel's listed in provenance "uncertainty_budget": the rig files' and the session's
// stated σ re-fitted by rig/rig_regression.h AddRigBudget (options.budget).
//
// Excitation (rig/rig_regression.h): the centred ω_H(t) must vary by at least
// min_rate_excitation_deg_s rms along every direction of {H}, else the trial is refused
// naming the direction not excited (e.g. a motion about one DP axis only keeps ω along
// that axis); below warn_rate_excitation_deg_s a warning names the weak parameters.
//
// Broken gyros (health/channel_health.h): every trial is checked for dead and railed
// gyros, the fit for implausible ones (S or residual against the other gyros); a
// broken gyro is named in the warnings and in provenance "channel_health" and marked
// "health" in its entry (its estimate kept); the others are calibrated as usual.
//
// Example usage:
//   Warnings warnings;
//   StatusOr<GyroResult> gyro = CalibrateGyro(*session, GyroOptions(), &warnings);
//   if (!gyro.ok()) return gyro.status();
//   WriteCalibrationJson("G.json", gyro->calibration);

#include <cstddef>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "health/channel_health.h"
#include "models/filters.h"
#include "rig/rig_budget_options.h"

namespace shct {

class RigTrialCache;  // rig/rig_regression.h

struct GyroOptions {
  // Encoder differentiation (SPEC §4.1): as DpOptions (the DP moves below ~3 Hz; a
  // 4th-order 10 Hz cut-off passes it to within 3e-5 in amplitude).
  LowPassOptions lowpass{/*order=*/4, /*cutoff_hz=*/10.0};
  // The encoder rate regressed on (models/filters.h RateDerivative, models/
  // rig_kinematics.h RigRatesFromTrial): a low-pass flat in the DP's band (order 6,
  // 15 Hz: |H|² > 1 − 5e-9 up to 3 Hz, 1 − 2e-6 at 5 Hz; its edges are inside
  // edge_trim_s) and the 5-point difference, so that ω_H is the true rate to ~1e-8 and
  // the raw gyro voltages are regressed on it unfiltered (`lowpass` above is still the
  // filter the trials are read with, shared with refine's trial cache).
  LowPassOptions rate_lowpass{/*order=*/6, /*cutoff_hz=*/15.0};
  bool flat_rate = true;  // false: the old route (ω_H from Derivative with `lowpass`)
  // Dropped at each end of every trial, s (filter edges: three times 1/f_c).
  double edge_trim_s = 0.3;
  // Refusal: smallest rms variation of ω_H along any direction, deg/s.
  double min_rate_excitation_deg_s = 0.5;
  // Warning: below this rms variation along some direction, deg/s. At the default
  // 0.3 mV of noise on ~76 mV per rad/s, 10 deg/s over 10⁴ frames gives an axis std of
  // ≈ 0.02° along that direction.
  double warn_rate_excitation_deg_s = 10.0;
  // Frames needed after trimming, over all trials.
  size_t min_frames = 100;
  // Broken gyros (health/channel_health.h), checked on every trial and on the fit.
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
  // Not owned; may be null. Trials already read by the caller (refine's start
  // values: rig/rig_regression.h RigTrialCache).
  RigTrialCache* trial_cache = nullptr;

  Status Check() const;
};

struct GyroResult {
  // calibration.gyroscopes: per gyro (helmet order) S, n, O with std; no
  // accelerometers. Provenance: method, trials, frames, residual RMS, excitation.
  Calibration calibration;
  std::vector<size_t> frames_used_per_trial;  // manifest order of the dp_dynamic trials
  // Rms variation of ω_H along its principal directions, deg/s, descending.
  std::vector<double> rate_excitation_deg_s;
};

// Errors (one line, naming the file): no dp_dynamic trial, no gyroscope in the helmet,
// a trial without rig or channel, too short, a direction not excited, a rank-deficient
// design. `warnings` (may be null) receives the readers' warnings and the procedure's.
StatusOr<GyroResult> CalibrateGyro(const SessionManifest& session,
                                   const GyroOptions& options,
                                   Warnings* warnings);

}  // namespace shct
