#pragma once
// `shct refine` (SPEC §1 "Beyond the seed"; issue #4): joint nonlinear refinement of
// every accelerometer and gyro across the SO, MP, DP and rest trials of one or more
// sessions, with a robust loss and the covariance of every parameter.
//
// Models (SPEC §3; models/cost_functions.h), all vectors in {H}:
//     accelerometer i:  Vᵢ = Sᵢ nᵢᵀ ((a₀ − g) + W rᵢ) + Oᵢₖ,   W = F(ω̇) + F(ω)²,
//     gyroscope j:      Vⱼ = Sⱼ nⱼᵀ ω + Oⱼₖ,
// k the session. Sᵢ, nᵢ, rᵢ, Sⱼ, nⱼ are the helmet's own and shared by all sessions;
// the offsets Oᵢₖ, Oⱼₖ are per session (SPEC §5.7: offsets drift between days).
//
// Kinematic input per frame, by trial kind (computed once, before the solve):
//   rest        known attitude: (a₀ − g) = −g₀ u (u = gravity_in_helmet), W = 0, ω = 0;
//               every frame.
//   dp_static   encoder kinematics (models/rig_kinematics.h) on the frames of the holds
//               found by the DP rest detection (rig/dp_calibration.h DetectRestHolds
//               with RefineOptions::dp): the static attitudes of the linear method.
//   dp_dynamic, mp
//               encoder kinematics, (a₀ − g), W, ω from θ, θ̇, θ̈ (filtered
//               differentiation, SPEC §4.1), edge_trim_s dropped at each end
//               (rig/rig_regression.h TrimmedRange).
//   so_motion   (accelerometers only) the helmet pose R₀ₕ(t), o₀ₕ(t) from the rigid fit
//               of the so_reference marker model (so/so_calibration.h, step 1) to the
//               helmet markers, and
//                   (a₀ − g) = R₀ₕᵀ (ö₀ₕ − g),   W = R₀ₕᵀ R̈₀ₕ
//               with ö, R̈ by the filtered second derivative (so.differentiation). (W =
//               RᵀR̈ is exact: Ṙ = R F(ω), R̈ = R(F(ω̇) + F(ω)²).) This is the
//               quasi-static gravity of the linear SO method plus its inertial
//               compensation, in the form of the rig model. The frames are calibrate-so's
//               (the SO-motion frame pipeline, so/so_poses.h MotionFrames, with the
//               so options): frames without a fit or with fit rms > so.max_fit_rms_mm
//               dropped (marker outliers), the pose bridged over them linearly, the
//               first/last ceil(f_s/f_c) frames dropped, and the bumps: frames with
//               |ö| + ‖R̈‖₂ · so.inertial_radius_mm above
//               so.max_inertial_acceleration_mm_s2. Gyros are not fitted on SO trials
//               (ω from marker poses is far noisier than the gyro).
//   so_reference, so_wand, dp_verify: not used (no sensor model; dp_verify is kept for
//               verification). Wand positions are not a prior on rᵢ: the wand touches
//               the site, not the element (so/so_calibration.h step 2).
//
// Trials (SPEC §5.1: "a trial holds only the columns its rig produced"). Every trial
// must hold the helmet's accelerometers; gyro columns are optional in mp, dp_static,
// dp_dynamic and so_motion trials (many labs record the single pendulum and motion
// capture without the gyros) and required in rest (their noise σ and offsets). A gyro
// gets rows only from the trials that have its column. Its S and n are informed only
// by the mp and dp_dynamic trials (rest has ω = 0, the dp_static holds |ω| ≤ 0.5
// deg/s; the dp_static rows are used, but S and n are not asked of them): a gyro whose
// column is in none of the mp and dp_dynamic trials used has its S and n held at their
// start values (`init`'s, else the linear gyro calibration's), its offsets solved, and
// is reported UNOBSERVABLE naming the trials looked at (RefineResult::unobservable, no
// std); with no start value either (no `init` of it, and no session whose dp_dynamic
// trials give the linear calibration) it is refused, naming it and those trials. Never
// a silent number. The linear gyro start is the first session's for which it succeeds.
//   The same recording may not be given twice: a file (same st_dev/st_ino, else the
// same normalised absolute path) under two entries of the sessions given, of the kinds
// used, is refused naming both entries (manifest:line, session, kind, file): its
// frames would count twice and every σ would come out √2 too small.
//
// Binning (bin_frames; `shct refine --bin_frames`). Both models are LINEAR in the
// per-frame input for fixed parameters: V = S nᵀ((a₀ − g) + W r) + O is linear in
// ((a₀ − g), W), V = S nᵀ ω + O in ω. So the mean of the model over m frames equals the
// model at the mean input, exactly, and one residual per bin of m consecutive kept
// frames — inputs and voltages averaged (BinRefineTrial, generic over every per-frame
// array of RefineTrial) — is the same model, with noise σ/√m for white noise. Bins
// never straddle a dropped frame (so_motion gaps and bumps), a hold boundary
// (dp_static) or a trial edge (BinRanges: runs of consecutive file frames, each run's
// remainder of < m frames dropped). What is lost is only the within-bin variation of
// the regressors: a component of frequency f over a bin of T = m/f_s holds a fraction
// ≈ (2π f T)²/6 of its information inside the bin (variance of a ramp over T). The
// kinematic input of every trial is low-passed (cut-off f_c: the encoder filter
// `lowpass`, 10 Hz, for rig trials; so.differentiation, 2 Hz, for so_motion; rest is
// constant), so the automatic m (bin_frames = 0, AutoBinFrames) is the largest with
// f_s/m ≥ 20 f_c: ≤ (2π/20)²/6 = 1.6 % at f_c itself, 1.5e-4 for the ≤ 3 Hz rig
// motions (5 frames = 5 ms at 1 kHz; 5 frames = 25 ms for SO at 200 Hz). That cuts the
// residual blocks (and the memory and time of the problem and its covariance) by m.
//
// Whitening. Every residual is divided by its channel's noise σ for ONE BIN, measured by
// the one rest-noise estimator (estimators/noise_statistics.h RestNoiseSigma): the
// robust std of a set of deviations is the plain std of those within 5 σ₀, σ₀ = 1.4826
// · median absolute deviation (so spikes do not inflate it). σ₁, per sample: the robust
// std of the channel's voltages over the rest trials of all sessions (each trial about
// its own median), floored at min_sigma_v. For bins of m: the rest deviations binned by
// the same m (so that noise correlated over < m samples is counted as it is), their
// robust std σ_m, and κ = m σ_m²/σ₁² (1 for white noise) POOLED (mean) over the
// channels of one sensor type; the bin's σ is σ₁ sqrt(κ/m). (Per channel, σ_m alone
// would come from m times fewer values: ±5 % instead of ±2.2 % from a 1 s rest trial
// binned by 5; the colouring of the noise is the ADC chain's, shared by the channels
// of a type, while its level is per channel.) σ₁ is reported per channel (RefineResult,
// provenance "noise_sigma_v"). A rest trial is therefore required.
// With `init` (or RefineOptions::rest_attitude_reference) each rest trial is first
// checked to be in its stated attitude against that calibration's offsets
// (health/rest_attitude.h; refused naming the angle); without either it cannot be.
//
// Gyro rows of rig trials (flat_gyro_rate, issue 18). The gyro measures the true ω_H;
// its rows compare the RAW voltages with ω_H = Rᵀ Σ aₖ(θ) θ̇ₖ at the encoders' θ, θ̇ by
// RateDerivative (models/filters.h: the rate low-pass rate_lowpass, order 6 at 15 Hz,
// then the 5-point difference), whose loss 1 − |H|²(8 sin ωh − sin 2ωh)/(6ωh) is
// < 5e-9 up to 3 Hz (models/rig_kinematics.h RigRatesFromTrial). Nothing is filtered
// after the map, so the voltages need no matching and their noise is white: the rows
// are whitened by σ_bin like every other row. (The accelerometer rows keep the
// kinematics of `lowpass`.)
// Why not the transfer function on the voltages (match_gyro_transfer, the route before
// issue 18, kept for measurements with flat_gyro_rate = false): the encoder rate of
// that route is D H θ (central difference D after the low-pass H, gain |H(f)|²
// sin(2πf/f_s)/(2πf/f_s): −11 ppm at 1.3 Hz, −76 ppm at 2.7 Hz), and H, then Simpson
// [1,4,1]/6, applied to the voltages gives them the same response only where ω_H is
// LINEAR in θ (an MP, the last DP joint: ω_z = θ̇₂). ω_x = θ̇₁ cos θ₂ and ω_y = −θ̇₁ sin θ₂
// are not: the filter acts on θ̇ before the map on the encoder side, and on the product
// after it on the voltage side, where cos θ₂ puts the motion's harmonics (2f₂ ± f₁,
// 4f₂ ± f₁, …: up to ~5 Hz for θ₂ = 110° at 1.3 Hz) that H and Simpson attenuate
// (1 − (f/f_c)⁸ and (2πf/f_s)²/6). Measured against the simulator's truth, noise-free,
// loss none: −108.5, −51.0, 0.0 ppm for the x, y, z gyros on 35° at 0.55 Hz / 110° at
// 1.3 Hz (σ there 2–40 ppm); −0.58 % and −0.24 % on a 2 Hz swing of 90°.
// (The encoders' quantisation, 0.01° in the simulation, leaves a random error in the
// rate (~3e-4 rad/s in a 10 Hz band): on S it is 6.0, 2.6, 0.3 ppm rms for the x, y, z
// gyros of that motion, over random phases; not yet in σ.)
// On the legacy route the filtered voltages' noise is coloured; those rows are whitened
// by the same σ_bin (HX ≈ X for regressors in H's pass band) and their ResidualStats::
// rms_sigma is in units of the filtered noise's own σ (RefineTrial::gyro_noise_sigma_v).
//
// Robust loss (loss, loss_scale_sigma): ρ applied to each whitened residual (one per
// bin and channel): Huber (default), Cauchy or none, with scale a in units of σ. A
// residual is counted as down-weighted when |e| > a (Huber turns linear there; the
// Cauchy weight is below ½). The residual blocks hold many residuals each and apply ρ
// to every residual themselves (refine/refine_costs.h): the cost is ½ Σ ρ(e²) as with
// one residual per block.
//
// Gauge. {H} is fixed by the rigs' mounts and the cross (the rig descriptions and the
// marker model are inputs, not parameters), so nothing is held constant: every S, n, r,
// O is a free parameter. The only symmetry, (S, n) → (−S, −n), is discrete; the solve
// starts from S > 0 and stays there when the channel is excited (a barely excited one
// that crosses S = 0 is reported as (−S, −n), with a warning). A direction the trials
// do not excite is a rank problem and is reported (RefineResult::unobservable), never
// hidden.
//
// Structure and solver. Without rig parameters channels share no parameter (the
// kinematics are inputs), so the problem is block-diagonal: one block per channel of
// 1 + 2 (tangent of n) + 3 (r, accelerometers only) + sessions parameters, ~20 × 8 in
// all, against 10⁵–10⁶ residuals (2.6e5 for the default campaign binned by 5, 1.3e6
// unbinned). It is solved as ONE ceres::Problem, so that the optional rig parameters
// (refine/rig_parameters.h) are shared by every channel of their rig's trials, with
// residual blocks of up to kRefineChunkBins consecutive bins of one channel and trial
// (analytic Jacobians; Ceres' cost per block is paid once per chunk, not per
// residual), with SPARSE_NORMAL_CHOLESKY: the Jacobian is stored block-sparse (8
// non-zeros per row, memory O(rows)), and JᵀJ is block-diagonal (bordered by the few rig
// columns when they are on), so its Cholesky factor has (almost) no fill-in. DENSE_QR /
// DENSE_NORMAL_CHOLESKY would store the Jacobian densely (rows × 160 doubles: ~0.3 GB
// binned, ~1.6 GB unbinned); DENSE_SCHUR needs an elimination structure this problem
// does not have. num_threads Jacobian evaluation threads.
//
// Covariance on a usable solution only (Summary::IsSolutionUsable()), the inverse of
// the Gauss–Newton normal matrix with the loss applied as ceres::Covariance applies it,
// computed from the structure (estimators/block_covariance.h, refine_covariance.h):
// the normal matrix is block-diagonal per channel, so each channel's block is inverted
// alone — and with rig parameters, which border it, by the Schur complement onto the
// rigs' δp. Per channel the full covariance of its parameters, in
// this order (ambient coordinates, physical units):
//     accelerometer: [S (V/(mm/s²)), n_x, n_y, n_z, r_x, r_y, r_z (mm), O_1 … O_K (V)]
//     gyroscope:     [S (V/(rad/s)), n_x, n_y, n_z, O_1 … O_K (V)]
// (the 3×3 block of n is the tangent covariance lifted by the sphere's Plus Jacobian:
// rank 2, zero along n; sessions in the order given). Different channels are
// uncorrelated exactly (no shared parameter), so these blocks ARE the full covariance.
// Written to Calibration::covariance as
//     {"format": "shct-covariance/1", "ordering": "per channel: ...",
//      "cross_channel": "zero (channels share no parameter)", "sessions": [...],
//      "channels": {"acc_1": {"parameters": ["S", "n_x", ...], "matrix": [[...]]}, ...}}
// and per parameter as std (SPEC §5.4): std.sensitivity, std.axis_deg = the rms angle,
// sqrt(trace of the 2×2 tangent covariance of n in angle units) in degrees (computed
// from the ambient 3×3 block: Ceres' SphereManifold<3> tangent coordinate turns the
// axis by HALF its norm, so its raw tangent covariance is 4× the angle's),
// std.position_mm, and std.offset / session_offsets[k].std. The top-level offset is the
// last session's.
//
// Uncertainty budget (core/uncertainty_budget.h; provenance "uncertainty_budget"): the
// covariance treats the rig descriptions as exact except the parameters refined
// (RefineOptions::rig). The simulator draws the rigs within their stated σ (over 100
// campaigns the covariance alone gave the gyro axes a z² 15× too large). So every
// channel's std is the root sum of squares of the covariance's σ ("statistical") and of
// refine's OWN cross-channel modes (refine/refine_modes.h): per stated rig parameter
// it does not refine (and g₀), the linearised change δθ = −C Δg of its solution for a
// 1-σ move (every channel's δS, δn, δO and the accelerometers' δr; core/calibration.h
// CalibrationMode), written to the calibration's covariance.modes. The sessions' time
// base is the linear gyro start's mode (refine/refine_init.h: the gyros' S scales with
// the sample rate alike), and the encoders' quantisation the linear gyro start's σ per
// gyro (random: not a mode). No time base or quantisation with an init holding gyros.
// Calibration::covariance: every block is the part independent between channels, the
// statistical covariance (the gyros' also the quantisation's σ: S's variance + σ², the
// axis' ambient block + (α²/2)(I − n nᵀ)); `kinematics` and `impact` add the modes to it
// (kinematics/kinematics_ml.h CalibrationUncertainty) and draw one z per mode for the
// three gyros together (a rig's error turns the triad, which leaves |ω| unchanged).
//
// Rank: a channel whose column-scaled whitened normal matrix has a
// reciprocal condition below min_reciprocal_condition (eigen-decomposition) is
// reported with every parameter combination below it, held constant, and the
// covariance of the others computed; so is a gyro no trial turns. A held
// channel keeps its solved values but gets no std and no covariance block.
//
// Provenance (besides the calibration's): the bin size per trial and the rule
// ("binning"), the gyro voltage treatment, and the wall time of each phase
// ("timing_s": collect, init, build, solve, covariance, total; also in
// FormatRefineReport; measured figures per campaign size: benchmarks/README.md).
//
// Rig parameters (RefineOptions::rig; off by default; refine/rig_parameters.h documents
// the parameters, the linearisation, the outer re-linearisation loop and the gauge).
// With any selected, each rig file used by an mp / dp_static / dp_dynamic trial gets a
// block δp shared by all sessions; the rig frames' inputs become f(p₀) + J_f δp (J_f per
// frame in RefineTrial::frame_jacobians / omega_jacobians), and the channels share δp:
// they are then correlated, and the covariance JSON says so and holds, besides the
// per-channel blocks (the marginals, ordering as above),
//     "rig_parameters": {"<rig>": {"parameters": ["zero_1_deg", ...], "matrix": ...}},
//     "joint": {"parameters": ["acc_1.S", "acc_1.n_x", ..., "<rig>.zero_1_deg", ...],
//               "matrix": [[...]]}
// "joint" being the full covariance of every free parameter: the channels in helmet
// order (accelerometers, then gyros) with their blocks in the per-channel order, then
// the rigs in order of first use with their free slots. Unobservable rig slots are held
// and reported (RefineResult::unobservable). With no flag, the output is unchanged.
//
// Initial values (`init` absent): the linear DP calibration (rig/dp_calibration.h) of
// the first session for S, n, r, the linear gyro calibration (rig/gyro_calibration.h)
// for the gyros, and each session's offsets from its rest trials,
// O = median(V) − S nᵀ(−g₀u) (SPEC §4 "Kinematics"). With `init`: its S, n, r (every
// accelerometer must have a position); its session_offsets for sessions of the same name,
// else the rest trials; its gyros if present, else the linear gyro calibration. The
// linear calibrations get the trials they share with the refinement from its
// collection: every file is read once per Refine (rig/rig_regression.h RigTrialCache).
//
// Example usage:
//   std::vector<SessionManifest> sessions = {*ReadSessionYaml("S1.yaml"), ...};
//   Warnings warnings;
//   StatusOr<RefineResult> r =
//       Refine(sessions, std::nullopt, RefineOptions(), &warnings);
//   if (!r.ok()) return r.status();
//   WriteCalibrationJson("helmet.json", r->calibration);
//   std::cout << FormatRefineReport(*r);

#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/session.h"
#include "core/status.h"
#include "refine/refine_data.h"
#include "refine/refine_options.h"
#include "refine/refine_result.h"
#include "refine/rig_parameters.h"

namespace shct {

// The refinement of the header. Errors (one line): invalid options, the errors of
// CollectRefineData, a gyro in no mp or dp_dynamic trial and without a start value
// (header "Trials"), an init without some channel or position, a failed linear
// initialisation, a solver failure (no usable solution).
StatusOr<RefineResult> Refine(const std::vector<SessionManifest>& sessions,
                              const std::optional<Calibration>& init,
                              const RefineOptions& options,
                              Warnings* warnings);

// Human-readable summary: solver line, time per phase, frames per residual per trial
// kind, σ per channel, per-trial residual table (rms in σ units, down-weighted count),
// unobservable parameters.
std::string FormatRefineReport(const RefineResult& result);

// The trials a channel has residuals in, per session: "S1: mp_x.csv, dp_static.csv;
// S2: none" (the sessions of the provenance, in order).
std::string TrialsWithRows(const RefineResult& result, const std::string& channel);

}  // namespace shct
