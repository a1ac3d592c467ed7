#pragma once
// Kinematics that checks itself (issue 19): the accelerometer array's redundancy, frame
// by frame, as a χ²; a detector over windows with a stated false-alarm rate per trial;
// and, when a trial is inconsistent, the channel fault that best explains it.
//
// ---- The per-frame statistic (the `consistency_chi2` column, io/kinematics_csv.h) ----
// With y = V − O (the accelerometers' voltages less the rest trial's offsets,
// kinematics/kinematics.h) the fit of a frame is linear in its unknowns θ:
//   pinv: y = A θ + e,  A = S M (N×12, M = [K Nᵀ] of eq. 23–24), θ = [w*; a₀ − g];
//   ml:   y − h(ω̂) = H φ + e,  A = H (N×6, kinematics_ml.h), φ = (ω̇, a₀ − g), with
//         the frame's ω̂ (the gyros fix it; the accelerometers' share of ω's
//         information, 1–3 % at |ω| ≈ 35 rad/s, costs < 0.1 dof and is neglected).
// Its residual whitened by the channels' variance D,
//   χ² = min_θ (y − Aθ)ᵀ D⁻¹ (y − Aθ)  ~  χ²(N − 12) (pinv) or χ²(N − 6) (ml),
// is the same number whatever linear estimate of θ the frame used (the pinv's
// unweighted P y included): any residual map L with L A = 0 of rank N − k gives
// (L y)ᵀ (L D Lᵀ)⁺ (L y) = the above. It is computed in a parity space: U ((N−k)×N,
// U Σb Uᵀ = I, U A = 0, built once per calibration by a column-pivoted QR of Σb^{-½} A),
// z = U y, and χ² = zᵀ (I + U V Uᵀ)⁻¹ z.
// D = Σb + V, per channel:
//   Σb = σᵢ² (1 + 1/N_rest): the channel's white noise (kinematics_ml.h ChannelNoise,
//        measured on the rest trial) and the error of its rest offset (the mean of
//        N_rest frames);
//   V  = the variance of the channel's predicted voltage from the calibration's
//        uncertainty (CalibrationUncertainty: S, axis, position per channel) at the
//        frame's kinematics — kinematics_ml.h's part (b), vᵢ = jᵢ Cᵢ jᵢᵀ with jᵢ linear
//        in x̃ = (W row-major, a₀ − g − (−g_rest)), so vᵢ = x̃ᵀ Tᵢ x̃ (Tᵢ 12×12, once).
//   V vanishes at rest and grows with ω², ω̇, a: a good calibration raises no alarm at
//   high ω² because its own error is in D.
// Cost per frame: z (N(N−k) flops) and c = Σᵢ vᵢ (Uᵀ U)ᵢᵢ = x̃ᵀ T̄ x̃ (144 flops, T̄ once),
// the calibration's share of E[zᵀz]. Then, as ‖Uᵀz‖-weighted corrections are bounded by
// c ‖z‖² (λmax(U V Uᵀ) ≤ its trace c):
//   c ≤ 1e-3:   χ² = zᵀz (relative error ≤ c ≤ 0.1 %);
//   c ≤ 0.02:   χ² = zᵀz − Σᵢ vᵢ (Uᵀz)ᵢ² (first order; error ≤ c² zᵀz ≤ 0.04 %);
//   otherwise:  exact: the weighted fit itself for ml when 6 < N − 6 (a fixed 6 × 6,
//               on the noise-weighted residual: no cancellation of large numbers),
//               else a (N−k)×(N−k) Cholesky in the parity space (pinv: 8 < 12).
// Frames are independent under white noise: each frame's χ² depends on that frame's
// noise only (the estimate is per frame), so a window's sum of n frames is χ²(n·dof)
// (the rest offsets' error, the same in every frame, is in Σb: its 1/N_rest share).
//
// ---- The detector ----
// Windows of ConsistencyOptions::window_frames (at least kMinConsistencyWindowFrames),
// K of them in a trial, and the trial itself. Inconsistent when
//   the trial's Σχ² > χ²-quantile(F·dof, 1 − α/2) + a·Σc + z δ F·dof,   or
//   any window's Σχ² > χ²-quantile(n·dof, 1 − α/(2K)) + a·Σc + z_w δ n·dof,
// δ = √(3/N_rest)/√N: each channel's σ is estimated on the rest (frame-to-frame
// differences of N_rest frames: its σ² to ≈ √(3/N_rest) relative), which scales every
// frame's χ² alike — over a long trial that scale, not the noise, is what the sum
// measures (500 k frames: the noise's 0.14 % against δ ≈ 0.6 %); z, z_w the normal
// quantiles of the two tests' levels;
// α = false_alarm per trial (Bonferroni: P(any alarm on a clean trial) ≤ α), a =
// calibration_allowance: the calibration's error is one draw, common to the frames, so
// its share does not average out as the noise's does; with a = 1 a window whose
// calibration part is twice its expectation passes (the part sums many independent
// parameter errors — S, axis, position of 20 channels — so its ratio to its
// expectation spreads little; benchmarks/consistency_detection_benchmark.cc measures
// the false alarms with calibrations drawn from their covariance). Quantiles:
// estimators/chi_square.h (Wilson–Hilferty, < 1 %).
// The span: from the first flagged window's first frame to the last flagged window's
// last (the whole trial when only the trial's test fired).
//
// ---- The calibration fit (CheckTrialConsistency: impacts, tests, benchmarks) ----
// The calibration's error is one draw ε (7N parameters: δ(S, n, r) of each channel,
// covariance C = the independent blocks + the cross-channel modes; and the N rest
// offsets' errors, variance σᵢ²/N_rest, G's column U eᵢ: after an impact's pulse x̃ is
// constant (ω constant, the head spinning), so their share of b is as coherent as the
// calibration's), the same in every frame: zₜ = Gₜ ε + nₜ, Gₜ = U diag(jᵢ(t)),
// jᵢ(t) = Jᵢ x̃(t), nₜ ~ N(0, I). The
// windows above carry its share per frame as variance (V), which at an impact's
// ~100 g (0.2 % of S ≈ 10σ of a channel's noise) drowns a 5 % gain; here it is fitted
// once: b = Σₜ Gₜᵀ zₜ ~ N(0, M + M C M) under a good calibration, M = Σₜ GₜᵀGₜ
// (from Σ x̃x̃ᵀ and Σ p x̃ᵀ, p = Uᵀz: 12N + 78 multiply-adds a frame), and the test is
//   χ²_cal = bᵀ (M + M C M)⁺ b  ~  χ²(rank)   (exactly, for Gaussian ε and noise),
// computed as u = Λ^-½ Vᵀ s b on the eigenvectors V (eigenvalues Λ > 1e-9 λmax, the
// rest unseen by the trial) of s M s (s = diag(M)^-½), χ²_cal = uᵀ (I + K)⁻¹ u,
// K = Λ^½ Vᵀ s⁻¹Cs⁻¹ V Λ^½. A gain error of 5 % is 25σ of a 0.2 % S: noncentrality
// ≈ 25² = 625 when the trial sees that channel's S well (M's S direction ≫ C⁻¹),
// against a threshold ~40 above a mean of ~100 dof. The noise scale's error δ and the
// gyros' calibration (ml's h(ω̂)) are not in this model (see the benchmark's clean
// rows for the false alarms they make).
// The false-alarm rate: CheckTrialConsistency gives the trial's sum and the windows
// 2/3 of α (each 1/3) and the calibration fit 1/3 (Bonferroni: ≤ α per trial). The
// streamed file path (kinematics/kinematics.h ComputeKinematicsFile) runs the windows
// only, at the full α.
// Isolation by the calibration fit: each channel's S freed (one parameter, direction
// g = Λ^½ Vᵀ eₖ in u), drop = (gᵀWu)² / gᵀWg, W = (I + K)⁻¹; and the same with the
// constant a sensor's gain change after the rest adds (the rest's specific force
// scaled: (k − 1) S n·f_rest in every frame, its projection on b from Σ x̃); the
// largest of the 2N names the channel and its factor 1 − ε̂_S/S (j = −∂prediction/∂S).
// Each channel's offset (a constant from the windows' span's first frame on; its
// signature from Σ x̃ of the blocks from there) is fitted too: in a quiet trial a gain
// changed after the rest is mostly the offset (k − 1) S n·f_rest, and an offset step
// projects on the fit's directions, so the fit names a gain only when its drop beats
// every offset's. It names the trial's fault
// "gain" when the fit fired and that gain explains ≥ 80 % of χ²_cal − dof (extra
// noise, which the fit sees too, explains ≤ ~67 % on the benchmark's impacts), unless
// the windows' isolation (over the whole trial when only the fit fired) found stuck
// (an exactly constant column), or the windows fired and it found a swap;
// `explained` is then the drop over χ²_cal − dof. Otherwise the windows' isolation
// stands.
//
// ---- Isolation: which hypothesis explains it ----
// Over the span's frames, with the noise-only metric (p = Uᵀ z = Q y, Q = UᵀU; for
// channel i the leave-one-out residual êᵢ = pᵢ/Qᵢᵢ — what channel i shows beyond what
// the others predict, ŝᵢ = yᵢ − êᵢ), each hypothesis is fitted and its χ² drop
// (−2 log likelihood ratio) compared; the largest wins:
//   gain of channel i: êᵢ = α ŝᵢ (the offset is the rest's; ×(1 + α)), offset: êᵢ =
//     β (V), no signal: yᵢ = β (êᵢ = −ŝᵢ + β), each one parameter, drop Qᵢᵢ·(the
//     explained sum of squares); no signal is taken only when the column is exactly
//     constant over the span's last quarter or more (≥ 10 frames), `stuck` (from the
//     first frame of that run: at rest every channel looks flat), and then it wins
//     over the channel's other hypotheses and every non-stuck hypothesis of any
//     channel (no noise or calibration error makes an exactly constant column; a
//     stuck column's "noise" drop can be as large, and at an impact the others'
//     calibration errors, in the noise-only metric, larger); a gain with α ≈ −1
//     (|α + 1| < 0.25) is `dead`;
//     a span whose ŝᵢ barely varies cannot tell a gain from an offset: gain unless
//     the offset's drop is larger by 9 (3σ of a 1-dof difference);
//   swapped pair i, j: the columns exchanged back (no parameter): with d = Vⱼ − Vᵢ,
//     Δχ² = 2d(pᵢ − pⱼ) + d²(Qᵢᵢ + Qⱼⱼ − 2Qᵢⱼ) per frame;
//   noisy channel i: its variance ×(1 + κ), κ fitted: drop = n (m − 1 − ln m),
//     m = Qᵢᵢ·mean(êᵢ²) (Var êᵢ = 1/Qᵢᵢ + κσb²: its σ ×√(1 + (m − 1)/(Qᵢᵢσb²))).
// A railed channel is health/channel_health.h's. Gyros are not in the accelerometer
// fit: a gyro fault shows only through ω̂ (ml) and is not isolated here.
// `explained` = the drop over the span's excess (Σχ² − n·dof, noise-only metric).
//
// Example usage:
//   StatusOr<ConsistencyModel> m = ConsistencyModel::Create(calibration, estimator);
//   ConsistencyScratch ws;
//   double c = 0.0;
//   double chi2 = m->Chi2(acc_v, sample, &ws, &c);        // per frame
//   ConsistencyWindows windows(m->dof(), rate_hz, ConsistencyOptions());
//   windows.Add(t, chi2, c);                               // in frame order
//   ConsistencyVerdict v = windows.Decide();
//   if (!v.consistent) { ConsistencyIsolation iso(*m); ... iso.Add(...); iso.Decide(&v);
//   }

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/kinematics.h"
#include "core/status.h"
#include "core/trial.h"
#include "kinematics/consistency_options.h"
#include "kinematics/kinematics_ml.h"

namespace shct {

// The fewest frames in a detector window.
constexpr size_t kMinConsistencyWindowFrames = 20;

// The per-thread scratch of ConsistencyModel (sized on first use).
struct ConsistencyScratch {
  Eigen::VectorXd y, r, z, p, v, xx, b;
  Eigen::MatrixXd cz;
  Eigen::LLT<Eigen::MatrixXd> llt;
};

class ConsistencyModel {
 public:
  // From the calibration and the estimator made from it (its method, offsets, noise,
  // uncertainty). With fewer accelerometers than unknowns + 1 the model has dof 0 and
  // Chi2 returns 0 (nothing to check; the verdict says so).
  static StatusOr<ConsistencyModel> Create(const Calibration& c,
                                           const KinematicsEstimator& e);

  int dof() const { return dof_; }
  KinematicsMethod method() const { return method_; }
  const std::vector<std::string>& channels() const { return channels_; }
  // The frame's χ² (header) from the accelerometers' voltages (calibration order) and
  // the frame's estimate `s` (at the origin, as Apply returned it). `calibration_part`
  // (may be null): c, the calibration's share of E[zᵀz].
  double Chi2(const double* acc_v,
              const KinematicsSample& s,
              ConsistencyScratch* ws,
              double* calibration_part = nullptr) const;
  // For isolation: ws->y = V − O, ws->p = Q (y − h) (noise-only metric, header);
  // returns zᵀz.
  double Residual(const double* acc_v,
                  const KinematicsSample& s,
                  ConsistencyScratch* ws) const;
  const Eigen::MatrixXd& Q() const { return q_; }
  const Eigen::VectorXd& offsets() const { return offsets_; }
  const Eigen::VectorXd& sigma_b() const { return sigma_b_; }  // √Σb, V
  // δ of the header's detector: the relative sd of the χ²'s scale from the rest's σ
  // estimates, √(3/N_rest)/√N.
  double noise_scale_sd() const { return noise_scale_sd_; }
  // The frame's χ² of a voltage change `delta_v` alone (no offsets, no h(ω)), in the
  // metric of Chi2 at the frame's estimate `s`: a fault's share of the frame's χ²
  // (its noncentrality; benchmarks, tests).
  double Chi2OfChange(const double* delta_v,
                      const KinematicsSample& s,
                      ConsistencyScratch* ws) const;
  // x̃ of the frame (header): W row-major and a₀ − g − (−g_rest).
  Eigen::Matrix<double, 12, 1> State(const KinematicsSample& s) const;
  // The calibration fit's (header): Jᵢ (7×12, ∂ of channel i's residual over its
  // δ(S, n, r) at x̃: jᵢ = Jᵢ x̃) and the parameters' covariance C (7N × 7N: the
  // independent blocks and the cross-channel modes).
  const std::vector<Eigen::Matrix<double, 7, 12>>& calibration_jacobians() const {
    return j_;
  }
  const Eigen::MatrixXd& calibration_covariance() const { return cal_cov_; }
  // The rest offsets' error variances σᵢ²/N_rest (V²): one draw common to the frames.
  const Eigen::VectorXd& offset_variances() const { return offset_var_; }
  const Eigen::MatrixXd& U() const { return u_; }
  const Eigen::VectorXd& sensitivities() const { return s_; }  // S, V per mm/s²
  const Eigen::MatrixXd& axes() const { return n_; }           // N × 3, unit
  // The rest trial's specific force in {H} (−g_rest, mm/s²).
  const Eigen::Vector3d& rest_specific_force() const { return minus_g_; }

 private:
  ConsistencyModel() = default;
  void Whitened(const double* acc_v,
                const KinematicsSample& s,
                ConsistencyScratch* ws) const;  // ws->y, ws->r, ws->z
  // Chi2 from ws->z (and ws->y for ml's exact branch) at the frame's estimate.
  double Chi2OfZ(const KinematicsSample& s,
                 ConsistencyScratch* ws,
                 double* calibration_part) const;
  KinematicsMethod method_ = KinematicsMethod::kPinv;
  int dof_ = 0, k_ = 0;  // N − k, k
  double noise_scale_sd_ = 0.0;
  std::vector<std::string> channels_;
  Eigen::Matrix<double, Eigen::Dynamic, 6> a6_;  // ml's A (N×6), unit columns
  Eigen::VectorXd sigma_b_;                      // √Σb (V)
  Eigen::VectorXd offsets_;                      // O (V)
  Eigen::MatrixXd u_;                            // (N−k)×N
  Eigen::MatrixXd q_;                            // UᵀU
  Eigen::MatrixXd t_all_;                        // N×78: vᵢ = t_all_.row(i)·xx
  Eigen::Matrix<double, 12, 12> t_bar_;          // Σ Qᵢᵢ Tᵢ
  Eigen::Vector3d minus_g_ = Eigen::Vector3d::Zero();
  // ml's h(ω): S, n, r, n·r per accelerometer.
  Eigen::VectorXd s_, nr_;
  Eigen::MatrixXd n_, rpos_;
  std::vector<Eigen::Matrix<double, 7, 12>> j_;  // Jᵢ
  Eigen::MatrixXd cal_cov_;                      // C
  Eigen::VectorXd offset_var_;                   // σᵢ²/N_rest
};

// The detector's and the isolation's result for one trial.
struct ConsistencyVerdict {
  bool checked = false;  // dof > 0 and at least one frame
  bool consistent = true;
  int dof = 0;
  KinematicsMethod method = KinematicsMethod::kPinv;
  size_t frames = 0, windows = 0, window_frames = 0, flagged_windows = 0;
  double false_alarm = 0.01;
  double chi2_sum = 0.0;         // Σχ² over the trial
  double trial_threshold = 0.0;  // the trial's test
  bool trial_flagged = false;
  // The calibration fit (header; CheckTrialConsistency runs it, the streamed
  // `kinematics` file path does not): its χ², dof, threshold, and whether it fired.
  bool calibration_checked = false, calibration_flagged = false;
  int calibration_dof = 0;
  double calibration_chi2 = 0.0, calibration_threshold = 0.0;
  // Its gain hypothesis (whether named or not): the channel ("" none), the factor, the
  // share of χ²_cal − dof it explains.
  std::string calibration_channel;
  double calibration_gain = 1.0, calibration_explained = 0.0;
  bool calibration_after_rest = false;  // the gain's signature with the rest's constant
  double calibration_gain_sigma = 0.0;  // the factor's σ
  // The span (inconsistent only): frames [first_frame, end_frame), t of both ends.
  size_t first_frame = 0, end_frame = 0;
  double t_start = 0.0, t_end = 0.0;
  // Isolation (inconsistent only): "gain", "offset", "stuck", "dead", "swap", "noise";
  // empty when not isolated.
  std::string kind;
  std::vector<std::string> channels;
  double value = 0.0;      // gain: the factor; offset: V; noise: the σ ratio
  double t_fault = 0.0;    // stuck: the first frame of the constant run (s)
  double explained = 0.0;  // fraction of the span's excess χ² the hypothesis explains
  // What the exclusion policy did (ComputeKinematicsFile): channels excluded, if any.
  std::vector<std::string> excluded;
  // A swap found in the rest trial (health/rest_attitude.h FindRestSwap), "rest: ...";
  // Summary starts with it. Empty: none.
  std::string rest_finding;
  // And what the check found without them (AfterExclusion of the re-estimate).
  std::string after_exclusion;
  // "consistent (mean χ² 7.98 for 7 dof)" or this verdict's Summary without its
  // "consistency: " prefix.
  std::string AfterExclusion() const;

  double mean_chi2() const { return frames > 0 ? chi2_sum / frames : 0.0; }
  // The one line of stderr and of the output's first comment, starting
  // "consistency: " (e.g. "consistency: inconsistent (...): acc_7 stuck from t = 5 s
  // over t 5–10 s, explains 99 % of the excess").
  std::string Summary() const;
  // The short form of impact's `consistency` column: "ok", "not checked", or e.g.
  // "acc_3+acc_4 swap 0.000-0.050s" (no comma).
  std::string Short() const;
};

// Window sums in frame order (streamed: O(windows) memory, 40 bytes a window).
class ConsistencyWindows {
 public:
  // `noise_scale_sd`: ConsistencyModel::noise_scale_sd (0: σ known exactly).
  ConsistencyWindows(int dof,
                     double rate_hz,
                     const ConsistencyOptions& options,
                     KinematicsMethod method = KinematicsMethod::kPinv,
                     double noise_scale_sd = 0.0);
  void Add(double t, double chi2, double calibration_part);
  ConsistencyVerdict Decide() const;
  size_t window_frames() const { return window_frames_; }

 private:
  struct Window {
    double t_first = 0.0, t_last = 0.0, chi2 = 0.0, cal = 0.0;
    size_t first = 0, n = 0;
  };
  int dof_;
  double noise_scale_sd_;
  ConsistencyOptions options_;
  KinematicsMethod method_;
  size_t window_frames_;
  size_t frames_ = 0;
  std::vector<Window> windows_;
};

// The hypotheses' sufficient statistics over the span's frames (header "Isolation").
class ConsistencyIsolation {
 public:
  explicit ConsistencyIsolation(const ConsistencyModel& m);
  // One frame of the span, in order: `acc_v` its voltages, `ws` after
  // m.Residual(acc_v, s, ws) with `chi2n` its return.
  void Add(double t, const double* acc_v, const ConsistencyScratch& ws, double chi2n);
  // Fills v's isolation fields.
  void Decide(ConsistencyVerdict* v) const;

 private:
  const ConsistencyModel* m_;
  size_t n_ = 0;
  double chi2n_ = 0.0;
  Eigen::VectorXd se_, see_, ss_, sss_, sse_;  // Σê, Σê², Σŝ, Σŝ², Σŝê per channel
  Eigen::MatrixXd swap_;                       // Σ Δχ² of unswapping i < j
  Eigen::VectorXd last_v_, run_t_, run_see_;  // the constant run of each column
  std::vector<size_t> run_n_;
};

// The calibration fit over a trial (header "The calibration fit"): Σ x̃ x̃ᵀ and Σ p x̃ᵀ
// (p = Uᵀz) over its frames (O(N·12) memory and 12 doubles a block of frames, 12N + 78
// multiply-adds a frame), and at
// the end the test of b = Σ Gᵀz against its covariance M + M C M.
class ConsistencyCalibrationFit {
 public:
  // `block_frames`: the blocks of Σ x̃ kept for the offset hypothesis (Decide).
  explicit ConsistencyCalibrationFit(const ConsistencyModel& m,
                                     size_t block_frames = 100);
  // One frame: `s` its estimate, `z` its parity residual (ConsistencyScratch::z after
  // ConsistencyModel::Chi2, Residual or Chi2OfChange).
  void Add(const KinematicsSample& s, const Eigen::VectorXd& z);
  struct Result {
    bool checked = false;  // any direction of the parameters seen
    double chi2 = 0.0, threshold = 0.0;
    int dof = 0;
    bool flagged = false;
    // The gain hypothesis: the channel (index, −1: none) whose S freed explains most,
    // its factor (×), the χ² drop and its share of chi2 − dof.
    int channel = -1;
    double gain = 1.0, drop = 0.0, explained = 0.0;
    bool after_rest = false;  // the signature with the rest's scaled constant won
    double gain_sigma = 0.0;  // the factor's σ (1/√(gᵀWg) / S)
    // The largest drop of one channel's offset (a constant in every frame).
    double offset_drop = 0.0;
  };
  // `alpha`: the test's level; `offset_from_frame`: where the offset hypothesis's
  // constant starts (rounded down to a block).
  Result Decide(double alpha, size_t offset_from_frame = 0) const;

 private:
  const ConsistencyModel* m_;
  size_t n_ = 0;
  Eigen::Matrix<double, 12, 12> xx_;
  Eigen::Matrix<double, 12, 1> sx_;  // Σ x̃
  size_t block_frames_;
  std::vector<Eigen::Matrix<double, 12, 1>> block_sx_;  // Σ x̃ per block
  std::vector<size_t> block_n_;                         // frames per block
  Eigen::VectorXd sp_;                                  // Σ p
  Eigen::MatrixXd px_;                                  // N × 12
  Eigen::VectorXd p_;                                   // scratch
};

// A trial in memory (impact, tests, benchmarks): every frame's estimate by `e`, its
// χ² (to `chi2` if not null), the windows, the calibration fit (header), and, when
// inconsistent, the isolation over the span. CHECK: `trial` holds the calibration's
// channels and `t`.
ConsistencyVerdict CheckTrialConsistency(const ConsistencyModel& m,
                                         const KinematicsEstimator& e,
                                         const Trial& trial,
                                         const ConsistencyOptions& options,
                                         std::vector<double>* chi2 = nullptr);

}  // namespace shct
