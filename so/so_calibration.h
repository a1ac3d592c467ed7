#pragma once
// `shct calibrate-so` (seed script I, "Taratura SO"; SPEC §4 "SO positions" and "SO
// sensitivities"): accelerometer positions by wand pointing, and sensitivity, axis and
// offset from a slow tumble through gravity, all from motion capture.
//
// Frames and units (SPEC §2): {0} z up, g = (0, 0, −g₀) in {0}, g₀ =
// SessionManifest::gravity_mm_s2; {H} defined by the reference cross; mm, s, V.
//
// 1. Helmet markers in {H} (so_reference). Per frame, from the cross markers
//        x̂ = (X−O)/|X−O|, ẑ = x̂ × (Y−O) normalised, ŷ = ẑ × x̂,
//        world_from_helmet = ([x̂ ŷ ẑ], O)          (models/geometry.h FrameFromCross)
//    and each visible helmet marker m is mapped to m_H = R₀ₕᵀ (m − O). Per marker, the
//    samples farther than max_point_deviation_mm from their coordinate-wise median are
//    outliers (a jumped cross or helmet marker) and dropped; the rest are averaged.
// 2. Site positions (so_wand, one trial per site, several are pooled). Per frame the
//    helmet pose is the least-squares rigid fit (Kabsch, SVD) of the {H} marker model of
//    step 1 to the visible helmet markers; frames with fewer than 3 usable markers or
//    fit rms > max_fit_rms_mm are dropped (marker outliers, bad frames). The tip
//        tip₀ = W₂ + d (W₂ − W₁)/|W₂ − W₁|   (d = TrialEntry::tip_mm, SPEC §4)
//    is mapped into {H}, tip_H = R₀ₕᵀ (tip₀ − o₀ₕ); tip samples farther than
//    max_point_deviation_mm from their median are dropped, the rest averaged: that is
//    the site position r, given to every channel of the site.
//    Each channel's std.position_mm (per coordinate c of {H}) is the root sum of squares
//    of its uncertainty budget (core/uncertainty_budget.h; provenance
//    "uncertainty_budget", and the inputs taken as given in "uncertainty_inputs"):
//    - statistical: the standard error of the mean of the tip frames, computed
//      honestly for correlated frames: s / sqrt(N_eff), s the frame spread, N_eff =
//      N / τ with τ = 1 + 2 Σ_k ρ_k the integrated autocorrelation time of the
//      coordinate's frame series (ρ_k summed while positive, Geyer's initial positive
//      sequence), N_eff ∈ [1, N]: marker noise and frame-to-frame wobble;
//    - element_location: the helmet's element_location_tolerance_mm for the site
//      (core/helmet.h; its documented default when the file states none): where the
//      element sits relative to the point the wand touches, which no SO trial sees;
//    - tip_length: a tip error δd moves every tip sample along its wand direction u_H,
//      so the mean by δd·ū_H: σ_d·|ū_H[c]|, σ_d = TrialEntry::TipStdMm() (the so_wand
//      entry's tip_std_mm, or its default), ū_H the mean over the used frames; the
//      trials of one site are taken to share one wand (their terms add, weighted by
//      frames, rather than average);
//    - marker_model: the helmet-marker model of step 1 is common to every frame, so
//      its error does not average out; the std of each model marker (its standard error
//      over the so_reference frames, as above) is propagated to the site position by
//      the linearised rigid fit (so/so_poses.h MarkerModelPointCovariance: Fitzpatrick's
//      target registration error for isotropic equal σ), sqrt of its diagonal.
//    The components are independent of each other; the tip and marker-model errors are
//    common to every channel of a site (and the tip's to every site of one wand), the
//    element's is the channel's own. SoResult::site_position_std_mm is the touched
//    point's std: statistical, tip_length and marker_model (no element_location).
// 3. Sensitivity, axis, offset (so_motion; several are pooled). Per frame R₀ₕ, o₀ₕ
//    from the marker fit (frames dropped as in 2). The specific force of channel i in
//    {H} is
//        f_i(t) = R₀ₕᵀ(t) (p̈_i(t) − g),   p_i(t) = R₀ₕ(t) r_i + o₀ₕ(t)   (SPEC §3),
//    and the seed's quasi-static model takes p̈_i = 0, f = R₀ₕᵀ (0, 0, g₀) (SPEC §4,
//    seed SCD §1.1 eq. 2–4). With inertial_compensation (default) p̈_i is the
//    marker-derived acceleration of the site, p̈_i = R̈₀ₕ r_i + ö₀ₕ, with ö₀ₕ and R̈₀ₕ
//    from the pose differentiated twice with the zero-phase Butterworth filter and
//    central differences of models/filters.h (SPEC §4.1). This removes the bias a
//    hand-held tumble puts on S and n (centripetal and tangential accelerations of
//    10–100 mm/s², i.e. up to ~1 % of g₀). The frames are those of the SO-motion frame
//    pipeline (so/so_poses.h MotionFrames, which refine's so_motion input uses too):
//    pose gaps bridged linearly before filtering; the first/last ceil(f_s/f_c) frames,
//    where the filter's edge handling biases p̈, dropped whenever p̈ is read (the
//    compensation, or the bump test); and, in both modes, the bumps (the quasi-static
//    model does not hold there): frames in which a point within inertial_radius_mm of
//    the origin of {H} may accelerate by more than max_inertial_acceleration_mm_s2,
//    |ö₀ₕ| + ‖R̈₀ₕ‖₂ · inertial_radius_mm above it. Then per channel
//        [S_i n_iᵀ, O_i] = argmin Σ_t (V_i(t) − [S_i n_iᵀ, O_i]·[f_i(t); 1])²,
//        S_i = |S_i n_iᵀ|, n_i = S_i n_iᵀ / S_i,
//    by estimators/linear_least_squares.h (column scaling, QR + SVD; one factorisation
//    per site, or one for all channels in the quasi-static mode, where the design is
//    shared), with the regression's predicted std propagated to S, n, O
//    (estimators/channel_fit.h). The attitudes must excite every axis: with u(t) = f/|f|
//    the unit gravity direction in {H}, sqrt(λ_min(Cov u)) ≥ min_gravity_spread, else
//    the trial is refused ("not excited"); an ill-conditioned design is warned about.
//
// Gauge: {H} is fixed by the cross (step 1); nothing is estimated about it here.
//
// Example usage:
//   StatusOr<SessionManifest> session = ReadSessionYaml("session.yaml");
//   Warnings warnings;
//   StatusOr<SoResult> so = CalibrateSo(*session, SoOptions(), &warnings);
//   if (!so.ok()) return so.status();  // "so_motion.csv: sensitive axes not excited ..."
//   WriteCalibrationJson("A_so.json", so->calibration);

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "estimators/linear_least_squares.h"
#include "health/channel_health.h"
#include "models/filters.h"
#include "so/so_poses.h"

namespace shct {

struct SoOptions {
  // Frames whose helmet-marker rigid fit has an rms residual above this (mm) are dropped
  // and counted (a jumped marker, a mislabelled marker, a bad frame). With ~0.4 mm
  // marker noise a good fit has rms ≈ 0.4–0.5 mm.
  double max_fit_rms_mm = 3.0;
  // so_reference marker samples in {H} and wand tip samples in {H} farther than this
  // (mm) from their coordinate-wise median are dropped as outliers and counted.
  double max_point_deviation_mm = 5.0;
  // A trial (or the pooled wand trials of a site) needs at least this many good frames.
  int min_frames = 10;
  // so_motion: use the marker-derived inertial acceleration of each site in the
  // specific force (true), or the seed's quasi-static model f = R₀ₕᵀ(−g) (false).
  bool inertial_compensation = true;
  // Filter of the double differentiation of the site trajectories (SPEC §4.1).
  // Hand-held tumbling has its content below ~1 Hz; at f_c = 2 Hz, 200 Hz and ~0.3 mm
  // per-frame site position noise the filtered p̈ has a few mm/s² of noise.
  LowPassOptions differentiation{/*order=*/4, /*cutoff_hz=*/2.0};
  // so_motion frames in which a point within inertial_radius_mm of the origin of {H}
  // may have a marker-derived |p̈| above this (mm/s²) are dropped and counted (step 3).
  // Default ≈ 5 % of g₀: a bump, not a slow tumble.
  double max_inertial_acceleration_mm_s2 = 500.0;
  // Radius of the ball about the origin of {H} that holds every sensor, mm (the bump
  // test's, step 3; the simulated helmet's sites lie 100–120 mm from the origin).
  double inertial_radius_mm = 200.0;
  // Smallest accepted rms spread of the unit gravity direction in {H} along its least
  // excited direction, sqrt(λ_min) of its 3×3 covariance (dimensionless; a uniform
  // tumble over the sphere gives 1/√3 ≈ 0.58, the upper hemisphere only 0.29, a single
  // attitude ~0). Below it the axes cannot be told from the offset.
  double min_gravity_spread = 0.1;
  // Rank threshold and the condition number above which a warning is given.
  LinearLeastSquaresOptions least_squares;
  // Broken channels (health/channel_health.h), checked on every so_motion trial and on
  // the fit: named in the warnings and provenance "channel_health", marked "health"
  // in the output (estimate kept; a zero sensitivity is then not refused); the others
  // are calibrated as usual.
  ChannelHealthOptions health;

  // Not owned; null = silent. Shows the reading of each trial (core/progress.h).
  ProgressMeter* progress = nullptr;

  Status Check() const;
  // The rules of the SO-motion frame pipeline (step 3) these options set.
  so::MotionFrameRules MotionFrames() const;
};

struct SoResult {
  // Cluster A: per accelerometer channel (helmet order) S, n, O, position_mm (= its
  // site's position) with std; gravity; provenance (method, trials, frames used, frames
  // dropped and why, residual RMS per channel, warnings).
  Calibration calibration;
  // Per site (helmet order), {H}, mm; std per coordinate of the touched point as
  // described in step 2 (statistical, tip_length, marker_model; each channel's
  // std.position_mm adds its element_location).
  std::vector<std::pair<std::string, Eigen::Vector3d>> site_positions_mm;
  std::vector<std::pair<std::string, Eigen::Vector3d>> site_position_std_mm;
  // Helmet markers in {H} (mm), from so_reference (step 1), helmet order.
  std::vector<std::pair<std::string, Eigen::Vector3d>> markers_in_helmet_mm;
};

// Steps 1–3 above on the session's so_reference, so_wand and so_motion trials. Errors
// (one line, naming the file): a missing trial kind, a missing marker, a channel in no
// site, a site without an so_wand trial, too few good frames, attitudes that do not
// excite the axes, a rank-deficient design. `warnings` (may be null) receives the
// readers' warnings and the procedure's own (ill-conditioning, dropped frames), which
// also go to the provenance.
StatusOr<SoResult> CalibrateSo(const SessionManifest& session,
                               const SoOptions& options,
                               Warnings* warnings);

// Step 1 alone: the helmet markers in {H} (mm, helmet order: the columns of the
// result are SoResult::markers_in_helmet_mm) from the session's so_reference trial(s),
// for the procedures that fit the marker model to so_motion poses (refine/refine.h)
// without the rest of the SO calibration. Errors as CalibrateSo's for step 1 (no
// so_reference trial, fewer than 3 helmet markers, a missing marker, too few good
// frames); `warnings` (may be null) receives the readers' warnings.
StatusOr<Eigen::Matrix3Xd> HelmetMarkerModel(const SessionManifest& session,
                                             const SoOptions& options,
                                             Warnings* warnings);

namespace internal {
// N / τ for the frame series x (see step 2), in [1, N]; N for N < 3.
double EffectiveSampleSize(const std::vector<double>& x);
}  // namespace internal

}  // namespace shct
