#pragma once
// Kinematics at the noise bound (issue 12): the gyro-aided maximum-likelihood estimator,
// its Cramér–Rao bound, the per-frame 1-σ of every output (sensor noise and calibration
// covariance), the move to another point of the head, and random draws of a trial's
// kinematics for Monte Carlo. The seed's 12-unknown pseudo-inverse stays in
// kinematics/kinematics.h (HelmetKinematics, `--method=pinv`, the default).
//
// ---- Model (SPEC §3), per frame, every vector in {H}; outputs x = (ω̇, a₀ − g, ω) ----
// With the offsets O of the rest trial (kinematics/kinematics.h, eq. 27, 29), y = V − O:
//   accelerometer i:  yᵢ = Hᵢ φ + hᵢ(ω) + eᵢ,    φ = (ω̇, a₀ − g)  (6 unknowns, linear)
//                     Hᵢ = Sᵢ [ (rᵢ × nᵢ)ᵀ, nᵢᵀ ]        (nᵢᵀ(ω̇ × rᵢ) = ω̇ᵀ(rᵢ × nᵢ))
//                     hᵢ(ω) = Sᵢ nᵢᵀ F(ω)² rᵢ = Sᵢ [(nᵢ·ω)(rᵢ·ω) − |ω|² (nᵢ·rᵢ)]
//   gyroscope j:      yⱼ = Gⱼ ω + eⱼ,              Gⱼ = Sⱼ nⱼᵀ,
// e independent, zero-mean Gaussian, Σ = diag(σ²) per channel (σ: ChannelNoise below,
// measured on the rest trial).
//
// ---- ML estimator (Skog, Nilsson, Händel, Nehorai, "Inertial sensor arrays, maximum
// likelihood, and Cramér–Rao bound", IEEE Trans. Signal Process. 64(16), 2016) ----
// The negative log-likelihood is ½‖y_a − Hφ − h(ω)‖²_{Σa⁻¹} + ½‖y_g − Gω‖²_{Σg⁻¹}. For a
// given ω the minimising φ is a weighted linear least-squares solution,
//   φ̂(ω) = B (y_a − h(ω)),      B = (Hᵀ Σa⁻¹ H)⁻¹ Hᵀ Σa⁻¹   (6×N, one per calibration),
// and the concentrated likelihood is a 3-unknown nonlinear least squares in ω,
//   c(ω) = (y_a − h(ω))ᵀ Q (y_a − h(ω)) + ‖y_g − Gω‖²_{Σg⁻¹},
//   Q = Σa⁻¹ − Σa⁻¹ H (Hᵀ Σa⁻¹ H)⁻¹ Hᵀ Σa⁻¹ = Σa^{-½} Π⊥ Σa^{-½}  (N×N, constant:
//   H does not depend on ω, so the projection is exact, not Kaufman's approximation).
// The gyro term is the prior that fixes the sign of ω (the accelerometers see only ω ωᵀ).
// Per frame: ω⁽⁰⁾ = (Gᵀ Σg⁻¹ G)⁻¹ Gᵀ Σg⁻¹ y_g (the gyros alone), then Gauss–Newton steps
//   (Dᵀ Q D + Gᵀ Σg⁻¹ G) δ = Dᵀ Q (y_a − h(ω)) + Gᵀ Σg⁻¹ (y_g − G ω),   ω ← ω + δ,
//   Dᵢ = ∂hᵢ/∂ω = Sᵢ [ (rᵢ·ω) nᵢᵀ + (nᵢ·ω) rᵢᵀ − 2 (nᵢ·rᵢ) ωᵀ ],
// and φ̂ = B (y_a − h(ω̂)). The accelerometers' information on ω grows with the square
// of the array's size and of |ω| (Skog et al.): on this helmet (|r| ≈ 100 mm, 3 gyros
// of 0.3 mV) it is small even at impacts — the CRB of ω at |ω| ≈ 35 rad/s is 1–3 % below
// the gyros' own σ — but the steps cost little. Two steps by default: at |ω| ≈ 35 rad/s
// further steps move the estimate by < 1e-8 σ, while the gyros' ω (0 steps) is up to
// 0.5 σ from the likelihood's maximum (tests/kinematics/kinematics_ml_test.cc).
// Cost per frame: ~2·(3N² + 30N) flops (measured 2.3 µs per frame against
// the pinv's 0.1 µs, benchmarks/kinematics_estimator_benchmark.cc); streaming as the
// pinv.
//
// ---- Cramér–Rao bound ----
// With J = ∂(model)/∂x = [[H, D(ω)], [0, G]] ((N + N_g) × 9, columns ω̇, a₀ − g, ω) the
// Fisher information is I(ω) = Jᵀ Σ⁻¹ J and CRB = I(ω)⁻¹ (depends on the frame only
// through the true ω). The ML estimate's first-order covariance is the same I⁻¹ taken at
// ω̂; the pinv's is L Σ Lᵀ with its constant L (below), ≥ CRB: it estimates 12 unknowns
// (the symmetric part of W too) unweighted and takes ω from the gyros alone.
//
// ---- Per-frame uncertainty (`--sigma`) ----
// Each estimator is, to first order about its output, linear in the voltage errors:
//   δx = L δy,  pinv: L = [[A P, 0], [P_a, 0], [0, G⁺]] (constant; A = axial, eq. 26),
//               ML:   L = I(ω̂)⁻¹ J(ω̂)ᵀ Σ⁻¹ (per frame).
// (a) Sensor noise: Cov = L Σ Lᵀ (pinv: PredictKinematicsNoise's P Σ Pᵀ; ML: I(ω̂)⁻¹).
// (b) Calibration: an error δc of a channel's parameters acts as a voltage error (the
// offsets being re-measured on the rest trial WITH the calibration used):
//   accelerometer: δyᵢ = −δ(Sᵢnᵢ)ᵀ (fᵢ − f_rest) − Sᵢ nᵢᵀ W δrᵢ,   fᵢ = a₀ − g + W rᵢ,
//                  f_rest = −g of the rest trial, W = F(ω̇) + F(ω)² (of the frame);
//   gyroscope:     δyⱼ = −δ(Sⱼnⱼ)ᵀ ω;
// with the channel's parameter covariance Cᵢ (S, n_x, n_y, n_z, r_x, r_y, r_z; gyro S, n)
// from the calibration (CalibrationUncertainty), plus the rest offsets' own error σᵢ²/N
// (mean of N rest frames): v = diag(Jcᵢ Cᵢ Jcᵢᵀ) + σ²/N, and the cross-channel modes
// (issue 18: a stated rig parameter moves every channel at once), Eₘ = (Jcᵢ dₘ,ᵢ)ᵢ per
// mode m: Cov = L (diag(v) + Σₘ Eₘ Eₘᵀ) Lᵀ. Cᵢ is the part independent between
// channels; besides the modes, channels are taken as uncorrelated (a "joint" block,
// present when rig parameters were refined, is not used — its cross-channel terms are
// left out, and CalibrationUncertainty says so). Both estimators (pinv and ML) take
// the same calibration part through their own L.
// The σ columns are the per-frame marginal √(noise² + calibration²) per axis. The
// calibration part is the SAME error in every frame of a trial (fully correlated across
// frames, and across trials of a day): it does not average out by filtering or by
// averaging frames — only the noise part does.
// The two parts apart (SigmaParts, issue 18; the σ file's sigma_cal_*, corr_cal_*,
// sigma_noise_* columns, io/kinematics_csv.h):
//   noise (independent frame to frame):   Cov_n = L Σ Lᵀ,
//   calibration (common to the frames):   Cov_c = L (diag(v) + Σₘ Eₘ Eₘᵀ) Lᵀ as in
//     (b) — the calibration's parameters (modes included) AND the rest offsets' error
//     σ²/N (one rest trial, one mean, the same in every frame).
// Of Cov_c the file keeps, per frame, each axis' σ and the correlations within each
// output (ω̇, a₀ − g, ω: xy, xz, yz), what a metric of one output's components (|a|,
// HIC, |ω|, BrIC) needs; the correlations between outputs are left out.
//
// ---- Another point of the head (`--point_mm`, SPEC §3) ----
//   a_p − g = (a₀ − g) + W p,   W = F(ω̇) + F(ω)²,
// its σ through ∂a_p/∂ω̇ = −F(p), ∂a_p/∂a₀ = I, ∂a_p/∂ω = (ω·p) I + ω pᵀ − 2 p ωᵀ.
//
// Example usage:
//   StatusOr<KinematicsEstimator> est = KinematicsEstimator::Create(c, rest, {0, 0, -1},
//                                                                   KinematicsMethod::kMl);
//   KinematicsWorkspace ws;                 // one per thread (Apply writes only here)
//   KinematicsLinearisation lin;
//   KinematicsSample s = est->Apply(t, acc_v, gyro_v, &ws, &lin);
//   KinematicsVector sigma = est->Sigma(s, lin, point_mm);   // before MoveToPoint
//   s = MoveToPoint(s, *point_mm);

#include <Eigen/Core>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/kinematics.h"
#include "core/status.h"
#include "core/trial.h"
#include "kinematics/kinematics.h"

namespace shct {

// "pinv" or "ml"; else "--method=x: expected pinv (the seed's 12-unknown
// pseudo-inverse) or ml (gyro-aided maximum likelihood)".
StatusOr<KinematicsMethod> ParseKinematicsMethod(const std::string& s);
const char* KinematicsMethodName(KinematicsMethod m);

// (ω̇ rad/s², a₀ − g mm/s², ω rad/s), in this order.
constexpr int kKinematicsOutputs = 9;
using KinematicsVector = Eigen::Matrix<double, kKinematicsOutputs, 1>;
using KinematicsCovariance =
    Eigen::Matrix<double, kKinematicsOutputs, kKinematicsOutputs>;
KinematicsVector ToVector(const KinematicsSample& s);

// Per-channel white-noise σ, V, in the calibration's channel order: σ_n of each
// channel on the rest trial (health/rest_check.h MeasureRestTrial: the frame-to-frame
// noise, ADC step included — the same statistic as PredictExclusionNoiseGrowth); a
// channel that shows none gets the median of its kind, and if none of a kind shows any,
// a common 1 mV (`assumed`: only ratios then mean something). The calibration's own
// noise records (refine's provenance "noise_sigma_v") are NOT used: the rest trial is
// the day's noise, measured on the same trial as the offsets.
struct ChannelNoise {
  Eigen::VectorXd acc_v, gyro_v;
  size_t rest_frames = 0;  // N of the rest trial (offsets' error σ²/N)
  bool assumed = false;
};
StatusOr<ChannelNoise> MeasureChannelNoise(const Calibration& c, const Trial& rest);

// The CRB of (ω̇, a₀ − g, ω) for one frame of true angular velocity `w` (rad/s), the
// calibration's geometry and the channel noise (header). CHECK: sizes match `c`.
// Errors: the geometry does not determine the 9 outputs (Fisher information singular).
StatusOr<KinematicsCovariance> KinematicsCrb(const Calibration& c,
                                             const ChannelNoise& noise,
                                             const Eigen::Vector3d& w);

// The calibration's parameter covariance per channel, in physical units, for the
// σ's part (b): accelerometers 7×7 over (S, n_x, n_y, n_z, r_x, r_y, r_z), gyros 4×4
// over (S, n_x, n_y, n_z). Source per channel, in this order of preference: the
// "covariance" JSON's block of the channel (SPEC §5.4, "shct-covariance/1": refine,
// calibrate-static, calibrate-dp, save-cluster's copy of them; parameters named S, n_x,
// …, r_z are taken, offsets O* left out since the kinematics re-measure them); then the
// channel's `std` (S², axis_deg as an isotropic tangent variance (rad(axis_deg))²/2 in
// each of the 2 directions ⟂ n, position_mm² per coordinate); else zero (listed in
// `missing`). A parameter that is in neither (e.g. positions in calibrate-static's
// covariance) takes its `std` if any. With cross-channel modes (core/calibration.h
// CalibrationMode, issue 18): a block is the part independent between channels as written
// (refine writes its H⁻¹ there); a parameter taken from `std` gets std² less Σ_m d² of
// the modes (S and each position coordinate; the axis' isotropic tangent variance from
// axis_rad² less Σ_m |δn|²; never below 0), so that block + Σ_m d dᵀ holds the std's
// variances. The modes themselves are in `modes`, per channel in the calibration's order
// (zero where a mode does not list the channel); the σ adds Σ_m (J d_m)(J d_m)ᵀ (header
// (b)), a draw one z per mode shared by every channel. A channel without std that a mode
// moves is not `missing`.
struct CalibrationUncertainty {
  std::vector<Eigen::Matrix<double, 7, 7>> acc;  // independent part, per channel
  std::vector<Eigen::Matrix4d> gyro;
  struct Mode {
    std::string name;
    std::vector<Eigen::Matrix<double, 7, 1>> acc;  // δ(S, n_x, n_y, n_z, r_x, r_y, r_z)
    std::vector<Eigen::Vector4d> gyro;             // δ(S, n_x, n_y, n_z)
  };
  std::vector<Mode> modes;
  std::vector<std::string> missing;  // channels without any uncertainty
  bool joint_ignored = false;        // a "joint" block was present and not used
  // Errors: a malformed block ("helmet.json: covariance of acc_3: expected a 7×7
  // matrix of numbers").
  static StatusOr<CalibrationUncertainty> FromCalibration(const Calibration& c);
};

// What Apply linearises, for Sigma: L (9 × (N + N_g)) of the header. Its storage is
// kept between frames (sized once).
struct KinematicsLinearisation {
  Eigen::Matrix<double, kKinematicsOutputs, Eigen::Dynamic> L;
};

// The per-frame scratch of the ML solve (residuals, h(ω), D(ω), QD, J), owned by the
// caller: one per thread. A KinematicsEstimator is immutable after Create, so any number
// of threads may call Apply on one estimator at the same time, each with its own
// workspace (issue 23: the scratch used to be `mutable` members of the estimator, and
// the impact batch's workers wrote into it at once). Default-constructed is fine: Apply
// sizes it on first use (a no-op afterwards), so a workspace carried from frame to frame
// allocates nothing.
struct KinematicsWorkspace {
  Eigen::VectorXd ya, yg, h, r;
  Eigen::Matrix<double, Eigen::Dynamic, 3> D, QD;
  Eigen::MatrixXd J;
};

struct KinematicsEstimatorOptions {
  KinematicsMethod method = KinematicsMethod::kPinv;
  int gauss_newton_steps = 2;         // ML only (header)
  std::optional<ChannelNoise> noise;  // absent: MeasureChannelNoise(c, rest)
};

class KinematicsEstimator {
 public:
  // As HelmetKinematics::Create (same checks and messages, same offsets), plus the
  // noise (options.noise or measured on `rest`) and the calibration's uncertainty.
  static StatusOr<KinematicsEstimator> Create(
      const Calibration& c,
      const Trial& rest,
      const Eigen::Vector3d& gravity_direction_in_helmet = Eigen::Vector3d(0, 0, -1),
      const KinematicsEstimatorOptions& options = KinematicsEstimatorOptions());

  // One frame (voltages in the calibration's order). pinv: exactly
  // HelmetKinematics::Apply. `ws`: the caller's scratch (KinematicsWorkspace; CHECK
  // non-null); `lin` (may be null): L for Sigma. Thread-safe: reads the estimator only.
  KinematicsSample Apply(double t,
                         const double* acc_v,
                         const double* gyro_v,
                         KinematicsWorkspace* ws,
                         KinematicsLinearisation* lin = nullptr) const;
  // Per-axis 1-σ of the outputs of `s` (as Apply returned it, at the origin), moved to
  // `point_mm` if given: √(noise² + calibration²) (header). `lin` from the same Apply.
  KinematicsVector Sigma(const KinematicsSample& s,
                         const KinematicsLinearisation& lin,
                         const std::optional<Eigen::Vector3d>& point_mm) const;
  // The two parts separately (full 9×9, at the origin).
  KinematicsCovariance NoiseCovariance(const KinematicsLinearisation& lin) const;
  KinematicsCovariance CalibrationCovariance(const KinematicsSample& s,
                                             const KinematicsLinearisation& lin) const;
  // Both parts (full 9×9), moved to `point_mm` if given: Sigma's two terms
  // (√diag(calibration + noise) = Sigma to rounding). `lin` from the same Apply.
  struct SigmaPartsResult {
    KinematicsCovariance calibration;  // common to every frame of the trial (header)
    KinematicsCovariance noise;        // independent frame to frame
  };
  SigmaPartsResult SigmaParts(const KinematicsSample& s,
                              const KinematicsLinearisation& lin,
                              const std::optional<Eigen::Vector3d>& point_mm) const;

  KinematicsMethod method() const { return method_; }
  const HelmetKinematics& pinv() const { return pinv_; }
  const ChannelNoise& noise() const { return noise_; }
  const CalibrationUncertainty& uncertainty() const { return uncertainty_; }
  const Eigen::Vector3d& rest_specific_force() const { return minus_g_; }

 private:
  explicit KinematicsEstimator(HelmetKinematics pinv) : pinv_(std::move(pinv)) {}
  // h(ω) and D(ω) = ∂h/∂ω.
  void Model(const Eigen::Vector3d& w,
             Eigen::VectorXd* h,
             Eigen::Matrix<double, Eigen::Dynamic, 3>* D) const;
  // For the frame `s` (header (b)): `v` the per-channel variance of the
  // voltage-equivalent error of the calibration's independent part and the rest
  // offsets; `E` ((N + N_g) × modes) each mode's voltage-equivalent error per channel.
  void CalibrationErrors(const KinematicsSample& s,
                         Eigen::VectorXd* v,
                         Eigen::MatrixXd* E) const;

  HelmetKinematics pinv_;
  KinematicsMethod method_ = KinematicsMethod::kPinv;
  int steps_ = 2;
  ChannelNoise noise_;
  CalibrationUncertainty uncertainty_;
  Eigen::Vector3d minus_g_ = Eigen::Vector3d::Zero();  // −g of the rest trial, {H}
  // Geometry: S, n (rows), r (rows) of the accelerometers; G rows Sⱼ nⱼᵀ.
  Eigen::VectorXd s_, sg_;
  Eigen::MatrixXd n_, r_, ng_;
  Eigen::VectorXd nr_;  // nᵢ·rᵢ
  Eigen::MatrixXd H_;   // N×6
  Eigen::MatrixXd G_;   // N_g×3
  // ML constants (header).
  Eigen::Matrix<double, 6, Eigen::Dynamic> B_;        // 6×N
  Eigen::MatrixXd Q_;                                 // N×N
  Eigen::Matrix<double, 3, Eigen::Dynamic> gyro_ls_;  // (Gᵀ Σg⁻¹ G)⁻¹ Gᵀ Σg⁻¹
  Eigen::Matrix<double, 3, Eigen::Dynamic> gt_w_;     // Gᵀ Σg⁻¹
  Eigen::Matrix3d gt_w_g_;                            // Gᵀ Σg⁻¹ G
  Eigen::Matrix<double, kKinematicsOutputs, Eigen::Dynamic> pinv_l_;  // pinv's L
  // No per-frame scratch here: it is the caller's (KinematicsWorkspace).
};

// One frame's σ columns from SigmaParts, in the σ file's order (io/kinematics_csv.h):
// `total` (9) the sigma_* columns √diag(calibration + noise); `split` (27)
// sigma_cal_* (9, √diag(calibration)), sigma_noise_* (9, √diag(noise)), corr_cal_* (9:
// per output ω̇, a₀ − g, ω the calibration part's correlations xy, xz, yz; 0 where an
// axis' calibration σ is 0).
void SigmaColumns(const KinematicsEstimator::SigmaPartsResult& parts,
                  double* total,
                  double* split);

// The warnings of a σ that leaves something out or assumes it (`who`: "kinematics",
// "impact"), one per case: channels without any covariance or std in the calibration
// (named; the calibration part is 0 for them), a "joint" covariance block not used,
// a kind of channel without noise on the rest trial (a common 1 mV assumed). Empty
// when none applies. `kinematics --sigma` prints them and writes them into the σ file
// (io/kinematics_csv.h, comment lines), `impact` repeats them (both routes).
std::vector<std::string> SigmaWarnings(const KinematicsEstimator& e,
                                       const Calibration& c,
                                       const std::string& who);

// The sample moved to point p of {H} (mm): a ← a + W p (header); ω̇, ω unchanged.
KinematicsSample MoveToPoint(const KinematicsSample& s, const Eigen::Vector3d& p_mm);

// "x,y,z" in mm → p; else "--point_mm=…: expected three numbers x,y,z (mm, {H})".
StatusOr<Eigen::Vector3d> ParsePointMm(const std::string& s);

// Random kinematics series of a trial for Monte Carlo of derived metrics (the impact
// room): each Draw perturbs the calibration ONCE (every channel's parameters drawn from
// N(c, Cᵢ) of CalibrationUncertainty, axes renormalised, then every mode m added with
// one zₘ ~ N(0, 1) for all channels), re-measures the offsets on the
// rest trial with it and adds N(0, σᵢ²/N_rest) to them (the rest mean's error), then
// runs the estimator on every frame of `trial` with fresh white noise N(0, σᵢ²) added
// to each channel's voltage (ChannelNoise). The spread of many draws about the
// nominal series is what Sigma predicts (tests/kinematics/kinematics_sigma_test.cc);
// its mean is the nominal series (the voltages already carry one noise realisation:
// this is a parametric bootstrap about the measurement). Output at `point_mm` if given.
class KinematicsPerturbation {
 public:
  static StatusOr<KinematicsPerturbation> Create(
      const Calibration& c,
      const Trial& rest,
      const Eigen::Vector3d& gravity_direction_in_helmet,
      KinematicsMethod method,
      const std::optional<Eigen::Vector3d>& point_mm = std::nullopt);
  // Errors: `trial` lacks a channel of the calibration ("T.csv: no column 'acc_3'").
  Status CheckTrial(const Trial& trial) const;
  // One draw (CHECK: CheckTrial(trial) is ok).
  KinematicsSeries Draw(const Trial& trial, std::mt19937_64& rng) const;
  // The unperturbed series (the estimator on the trial as it is).
  KinematicsSeries Nominal(const Trial& trial) const;
  const KinematicsEstimator& estimator() const { return *nominal_; }

 private:
  KinematicsPerturbation() = default;
  KinematicsSeries Run(const KinematicsEstimator& est,
                       const Trial& trial,
                       const Eigen::VectorXd* extra_acc,
                       const Eigen::VectorXd* extra_gyro,
                       std::mt19937_64* rng) const;
  Calibration c_;
  Trial rest_;
  Eigen::Vector3d gravity_ = Eigen::Vector3d(0, 0, -1);
  KinematicsMethod method_ = KinematicsMethod::kPinv;
  std::optional<Eigen::Vector3d> point_;
  std::optional<KinematicsEstimator> nominal_;
  // Factors F (C = F Fᵀ) of each channel's covariance.
  std::vector<Eigen::Matrix<double, 7, 7>> acc_factor_;
  std::vector<Eigen::Matrix4d> gyro_factor_;
};

}  // namespace shct
