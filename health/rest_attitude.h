#pragma once
// Is the rest trial in the attitude it is said to be in? (issue 18.) The rest gives the
// day's offsets O = mean(V) − S nᵀ(−g) (SPEC §4 "Kinematics", eq. 27, 29) with −g the
// specific force of the stated attitude; a rest 12° off it was accepted, and a₀ − g came
// out 8 % wrong. The calibration's own offsets say what the attitude was: the day's
// offsets differ from them only by their day-to-day drift, so the rest's mean voltages
// are explained by the calibration at one attitude, and that attitude is fitted.
//
// Model, accelerometer channel i of the calibration (S_i, n_i, reference offset O_i),
// every vector in {H}, in mm/s² of the channel:
//   y_i = (mean_t V_i(t) − O_i) / S_i = n_iᵀ f(u) + e_i,   f(u) = −g₀ u,
// u the unit direction of gravity in {H} during the rest (g₀ the calibration's). u has
// 2 degrees of freedom: the turns of the helmet about the two axes ⟂ gravity; a turn
// about gravity changes nothing at rest and is not seen. e_i is independent per channel
// with variance
//   σ_i² = τ² + (σ_n,i / S_i)² / N,
//   τ:      the day-to-day spread of an offset, as acceleration (below);
//   σ_n,i:  the channel's noise on the rest (RestChannelStats::noise_v), N its frames
//           (the rest check bounds how far from white the noise is).
// The calibration's own statistical error of S_i n_iᵀ f and O_i (its std) is left out:
// it is ≪ any τ worth stating (a few mm/s² against hundreds).
//
// τ and the reference offsets:
//   - the calibration holds the offsets of K ≥ 2 sessions (session_offsets, refine):
//     O_i = their mean; τ² the pooled spread, Σ_i Σ_k (O_ik − Ō_i)²/S_i² over
//     Σ_i (K_i − 1) degrees of freedom (over the channels, in acceleration: 20 channels
//     × (K − 1) days estimate one τ far better than each channel's own (K − 1)); today's
//     offset scatters about the mean by τ² (1 + 1/K);
//   - else O_i is the calibration's offset and τ = offset_tolerance_mm_s2, a stated
//     tolerance (--rest_offset_tolerance_mm_s2; default 500 mm/s² ≈ 0.05 g, the
//     day-to-day zero drift of a typical MEMS or piezoresistive head-impact
//     accelerometer over ±10 °C; state yours).
//
// The fit: weighted least squares over the channels, w_i = 1/σ_i². Start: the free
// 3-vector f of the linear fit, normalised; then Gauss–Newton on the sphere (tangent
// basis b₁, b₂ ⟂ u, u ← normalise(u + ε₁b₁ + ε₂b₂), ∂f/∂ε_k = −g₀ b_k) to |ε| < 1e-12
// rad. Covariance of the tilt, rad²: C = (JᵀWJ)⁻¹ in that basis at the solution û.
// Needs the axes n_i to span 3 dimensions (a helmet array does).
//
// The tilt: θ = ∠(u₀, û), u₀ the stated direction; the helmet is turned θ about
// a = û × u₀ / |û × u₀| of {H} (a helmet turned by +θ about a sees gravity in {H} turn
// by −θ about a). Its test (Wald): δ the tangent vector from û to u₀ (|δ| = θ),
//   T = δᵀ C⁻¹ δ ~ χ²₂ for a rest in its stated attitude,
// refused when T > −2 ln α (the exact χ²₂ quantile), α = false_alarm (default 1e-4:
// T > 18.4, 4.3σ in one direction). The smallest tilt it can tell from drift: a tilt
// of θ_min = √(−2 ln α · λ_max(C)) about the least-sensitive axis reaches the threshold
// (refused with probability ½; in a better-sensed direction less suffices). With the
// default τ and the 20-channel campaign helmet, θ_min ≈ 5.1° upright (4.7° in the
// best-sensed direction; tests/kinematics/kinematics_rest_attitude_test.cc).
//
// The residual check: R = Σ r_i²/σ_i² ~ χ²_{N−2} when the model holds. R above its
// 1 − α quantile means the channels do not agree on one attitude at the stated τ: a
// swapped, rescaled or drifted channel (it corrupts its offset, and so every output;
// issue 19 isolates it), or a τ stated too small. That is a warning, naming the
// channels of largest |r_i|/σ_i; the tilt's σ is then scaled by √(R/(N−2)) for the
// test (Birge), so that a tolerance stated too small does not refuse a good rest as
// tilted (the warning says so).
//
// Gyros are not used (at rest they read their offsets, whatever the attitude).
//
// Example usage:
//   std::vector<RestChannelStats> stats;
//   SHCT_RETURN_IF_ERROR(CheckRestTrial(rest, channels, options, &stats));
//   RestAttitudeFit fit;
//   SHCT_RETURN_IF_ERROR(CheckRestAttitude(c, rest, stats, {0, 0, -1},
//                                          options.attitude, &fit, &warnings));
//   std::cerr << fit.Summary() << "\n";

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/status.h"
#include "core/trial.h"

namespace shct {

struct RestChannelStats;

struct RestAttitudeOptions {
  // τ when the calibration holds fewer than 2 sessions' offsets: the rms difference of
  // a day's accelerometer offset from the calibration's, as the acceleration it reads,
  // mm/s² (header; --rest_offset_tolerance_mm_s2). > 0.
  double offset_tolerance_mm_s2 = 500.0;
  // Probability that a rest in its stated attitude is refused (the tilt test), and
  // that a consistent fit is called inconsistent (the residual test). In (0, 0.5].
  double false_alarm = 1e-4;
  // Off: no attitude check (tests and tools that judge the rest otherwise).
  bool enabled = true;

  Status Check() const;
  // −2 ln α: the χ²₂ threshold of the tilt test.
  double TiltThreshold() const;
};

// What the fit found (header); angles in degrees, axes unit vectors of {H}.
struct RestAttitudeFit {
  Eigen::Vector3d stated_gravity = Eigen::Vector3d(0, 0, -1);  // u₀
  Eigen::Vector3d fitted_gravity = Eigen::Vector3d(0, 0, -1);  // û
  double tilt_deg = 0.0;                                       // θ
  Eigen::Vector3d tilt_axis = Eigen::Vector3d::UnitX();  // a (meaningless at θ = 0)
  double tilt_sigma_deg = 0.0;  // 1-σ of θ along δ (the largest σ when θ = 0)
  // Tangent-space covariance of û, rad², in the basis (basis1, basis2) ⟂ û.
  Eigen::Matrix2d covariance_rad2 = Eigen::Matrix2d::Zero();
  Eigen::Vector3d basis1 = Eigen::Vector3d::UnitX(), basis2 = Eigen::Vector3d::UnitY();
  double chi2_tilt = 0.0;       // T (with the Birge scale when applied)
  double tilt_threshold = 0.0;  // −2 ln α
  double detectable_deg = 0.0;  // θ_min
  double chi2_residual = 0.0;   // R
  int dof = 0;                  // N − 2
  double residual_threshold = 0.0;
  bool residual_consistent = true;
  double birge_scale = 1.0;  // √(R/dof) when > 1 and inconsistent, else 1
  double tau_mm_s2 = 0.0;    // τ used
  int sessions = 0;          // K of τ from session_offsets; 0: the tolerance
  size_t channels = 0;       // N
  // Channels by decreasing |r_i|/σ_i (all of them), and those z's.
  std::vector<std::string> worst_channels;
  std::vector<double> worst_z;
  bool refused = false;  // T > threshold

  // One line: "rest attitude: 0.41° ± 1.1° from the stated one (χ² 0.6 of 2, refused
  // above 18.4); detects ≥ 5.1°; offsets' day-to-day σ 500 mm/s² (stated tolerance)".
  std::string Summary() const;
};

// The fit of the header on `rest` (which must hold every accelerometer of `c`; `stats`
// from MeasureRestTrial/CheckRestTrial of at least those channels, for their noise) at
// the stated `gravity_direction_in_helmet` (normalised here; must be non-zero). Errors:
// a channel missing from the rest or from `stats`, a non-finite mean, fewer than 3
// accelerometers or axes that do not span 3 dimensions, invalid options.
StatusOr<RestAttitudeFit> FitRestAttitude(
    const Calibration& c,
    const Trial& rest,
    const std::vector<RestChannelStats>& stats,
    const Eigen::Vector3d& gravity_direction_in_helmet,
    const RestAttitudeOptions& options);

// FitRestAttitude, then the verdicts: an error when the tilt test refuses ("rest.csv:
// the rest's offsets put the helmet 12.0° ± 1.0° from its stated attitude (gravity in
// {H} [0, 0, -1]), turned about [1.00, 0.00, 0.00] of {H}: gravity in {H} was
// [0.00, 0.21, -0.98]; ... a rest in its stated attitude stays below ..."), a warning in
// `warnings` (may be null) when the residual test does. `fit` (may be null) receives
// the fit, also when refused. With options.enabled false: OK, `fit` untouched.
Status CheckRestAttitude(const Calibration& c,
                         const Trial& rest,
                         const std::vector<RestChannelStats>& stats,
                         const Eigen::Vector3d& gravity_direction_in_helmet,
                         const RestAttitudeOptions& options,
                         RestAttitudeFit* fit,
                         Warnings* warnings);

// A swap in the rest (issue 19): when the residual test fails, the pair among the
// `candidates` worst accelerometers of `fit` (worst_channels) whose columns, exchanged
// in the rest, make the channels agree on one attitude (the residual test passes) with
// the smallest residual χ²; nullopt when no pair does. A gain or an offset of one
// channel in the rest cannot be told apart at one attitude: the residual test names it
// as its worst channel. Errors: FitRestAttitude's.
struct RestSwap {
  std::vector<std::string> channels;  // the two, as named in `c`
  double chi2_before = 0.0, chi2_after = 0.0, threshold = 0.0;
  // "acc_3, acc_4 swapped in rest.csv (exchanged back, the channels agree on one
  // attitude: residual χ² 4512 → 15.2, threshold 18.0)".
  std::string Summary(const std::string& rest_name) const;
};
StatusOr<std::optional<RestSwap>> FindRestSwap(
    const Calibration& c,
    const Trial& rest,
    const std::vector<RestChannelStats>& stats,
    const Eigen::Vector3d& gravity_direction_in_helmet,
    const RestAttitudeOptions& options,
    const RestAttitudeFit& fit,
    size_t candidates = 4);

}  // namespace shct
