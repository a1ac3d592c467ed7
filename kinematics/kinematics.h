#pragma once
// Head kinematics from the calibrated helmet (seed script VI "Cinematica Casco";
// SPEC §3, §4 "Kinematics", seed eq. 19–29).
//
// Model (SPEC §3), every vector in the helmet frame {H}, mm, s, rad, V:
//   accelerometer i:  Vᵢ = Sᵢ nᵢᵀ (a₀ − g) + Sᵢ nᵢᵀ W rᵢ + Oᵢ,   W = F(ω̇) + F(ω)²
//   gyroscope j:      Vⱼ = Sⱼ nⱼᵀ ω + Oⱼ.
// Linear in the 12 unknowns of a frame (seed eq. 20–24): nᵢᵀ W rᵢ = k*ᵢ · w*, with
// k*ᵢ = row-major vec(nᵢ rᵢᵀ) (1×9) and w* the row-major entries of W, so that
//   S⁻¹ (V − O) = M [w*; a₀ − g],   M = [K Nᵀ] (N×12), K the stacked k*ᵢ   (eq. 23–24),
//   [w*; a₀ − g] = M⁺ S⁻¹ (V − O) = P (V − O)                              (eq. 25),
//   ω̇ = axial(W)                                                           (eq. 26),
//   ω = (S_g N_gᵀ)⁺ (V_g − O_g) = G (V_g − O_g)                            (eq. 28).
// P (12×N) and G (3×N_g) are computed once per calibration: M⁺ by the column-scaled
// QR + SVD of estimators/linear_least_squares.h (never normal equations), which also
// refuses rank(M) < 12 — fewer than 12 accelerometers, or positions/axes that do not
// separate the 12 unknowns (e.g. all positions on one line) — naming the weak
// combination. Per frame, Apply is then one 12×N and one 3×N_g product.
//
// Offsets (eq. 27, 29) are re-measured from a rest trial, because they drift between
// days (SPEC §4): the helmet is still (a₀ = 0, W = 0) in a known attitude, g = g₀ d in
// {H} with d the unit direction of gravity (default upright, d = (0, 0, −1), so
// −g = (0, 0, g₀)):
//   Oᵢ = mean_t Vᵢ(t) − Sᵢ nᵢᵀ (−g),       Oⱼ = mean_t Vⱼ(t).
// The calibration's own offsets are not used.
//
// Consistency check (not needed for the outputs): only W's antisymmetric part is F(ω̇);
// its symmetric part is F(ω)² = ω ωᵀ − |ω|² I, so the accelerometers alone also give ω
// up to sign. ApplyWithW returns W for such checks (tests/kinematics/kinematics_test.cc).
//
// Example usage:
//   StatusOr<HelmetKinematics> kin = HelmetKinematics::Create(calibration, rest, {0, 0,
//   -1}); if (!kin.ok()) return kin.status(); KinematicsSample s = kin->Apply(t,
//   acc_volts, gyro_volts);   // channel order of
//                                                                // the calibration

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/kinematics.h"
#include "core/progress.h"
#include "core/status.h"
#include "core/trial.h"
#include "health/rest_check.h"
#include "kinematics/consistency_options.h"

namespace shct {

struct ConsistencyVerdict;  // kinematics/consistency.h

// The rank of M the kinematics needs: 9 entries of W and 3 of a₀ − g.
constexpr int kKinematicsUnknowns = 12;
// Largest accepted | |d| − 1 | of the rest trial's gravity direction (it is then
// normalised); the session reader checks the same direction to this tolerance.
constexpr double kGravityDirectionTolerance = 1e-3;

class HelmetKinematics {
 public:
  // Builds P and G from `c` (accelerometer sensitivities, axes, positions; gyro
  // sensitivities, axes) and the offsets from `rest` (a trial holding every channel of
  // `c`; `gravity_direction_in_helmet` the unit direction of g in {H} during it).
  // Errors (messages name the rest trial's file where it concerns it): a channel of `c`
  // marked unusable by a calibration command (health/channel_health.h
  // RefuseMarkedChannels: "helmet.json: acc_7 is marked dead (calibrate-dp,
  // dp_static.csv); exclude it with --exclude_channels=acc_7" — checked on the channels
  // of `c`, so a channel excluded before the call is not refused), no
  // accelerometers, fewer than 12 of them, rank(M) < 12, no gyroscopes or rank(S_g N_gᵀ)
  // < 3, a channel missing from the rest trial, a gravity direction not of unit norm.
  static StatusOr<HelmetKinematics> Create(
      const Calibration& c,
      const Trial& rest,
      const Eigen::Vector3d& gravity_direction_in_helmet = Eigen::Vector3d(0, 0, -1));

  // One frame: acc_v[i] the voltage of accelerometer i, gyro_v[j] of gyro j, in the
  // order of the calibration (accelerometer_channels(), gyroscope_channels()).
  KinematicsSample Apply(double t, const double* acc_v, const double* gyro_v) const;
  // Same, and W (row-major w*) for consistency checks.
  KinematicsSample ApplyWithW(double t,
                              const double* acc_v,
                              const double* gyro_v,
                              Eigen::Matrix3d* W) const;

  const std::vector<std::string>& accelerometer_channels() const { return acc_channels_; }
  const std::vector<std::string>& gyroscope_channels() const { return gyro_channels_; }
  // The offsets measured on the rest trial, V, calibration order.
  const Eigen::VectorXd& accelerometer_offsets() const { return acc_offsets_; }
  const Eigen::VectorXd& gyroscope_offsets() const { return gyro_offsets_; }
  // P = M⁺ S⁻¹ (12×N: rows w*₁..w*₉ in s⁻²/V, then a₀ − g in (mm/s²)/V) and
  // G = (S_g N_gᵀ)⁺ (3×N_g, (rad/s)/V).
  const Eigen::Matrix<double, kKinematicsUnknowns, Eigen::Dynamic>& P() const {
    return p_;
  }
  const Eigen::Matrix<double, 3, Eigen::Dynamic>& G() const { return g_; }
  // Condition numbers of the column-scaled M and S_g N_gᵀ (estimators/
  // linear_least_squares.h); large values amplify the sensors' noise.
  double accelerometer_condition_number() const { return acc_condition_; }
  double gyroscope_condition_number() const { return gyro_condition_; }
  bool ill_conditioned() const { return ill_conditioned_; }

 private:
  HelmetKinematics() = default;

  std::vector<std::string> acc_channels_, gyro_channels_;
  Eigen::Matrix<double, kKinematicsUnknowns, Eigen::Dynamic> p_;
  Eigen::Matrix<double, 3, Eigen::Dynamic> g_;
  Eigen::VectorXd acc_offsets_, gyro_offsets_;
  Eigen::Matrix<double, kKinematicsUnknowns, 1> p_offsets_;  // P O
  Eigen::Vector3d g_offsets_;                                // G O_g
  double acc_condition_ = 0.0, gyro_condition_ = 0.0;
  bool ill_conditioned_ = false;
};

// Frames per chunk of ComputeKinematicsFile: ~1.6 MB of columns for 24 channels (and
// ~1 MB of rows), so that the pipeline's slots stay a few MB each and the last chunk,
// which no other thread can share, is a small part of a long trial.
constexpr size_t kKinematicsChunkFrames = size_t{1} << 13;

// The most threads KinematicsFileOptions::threads = 0 takes: the chunks in flight
// (threads + 2 slots of ~4 MB: kKinematicsChunkFrames frames of columns and of rows)
// then keep the peak memory under 50 MB on any machine. The read bounds pinv beyond 2
// threads; ml (~2 µs a frame against the read's ~0.25 µs) would use ~8.
constexpr int kKinematicsDefaultMaxThreads = 4;

// The estimators of `shct kinematics --method` (kinematics/kinematics_ml.h documents ml).
enum class KinematicsMethod {
  kPinv,  // the seed's 12-unknown pseudo-inverse (HelmetKinematics, eq. 25–28)
  kMl,    // gyro-aided maximum likelihood (kinematics/kinematics_ml.h)
};

// What ComputeKinematicsFile writes beyond the seed's output (issue 12). The default
// (pinv, no σ, the origin) writes exactly what it always wrote.
struct KinematicsFileOptions {
  KinematicsMethod method = KinematicsMethod::kPinv;
  // Append the σ columns: the 9 totals and their 27 split columns (calibration part,
  // noise part, the calibration part's correlations; io/kinematics_csv.h;
  // kinematics/kinematics_ml.h "Per-frame uncertainty").
  bool sigma = false;
  // Outputs at this point of {H} (mm) instead of the origin: a_* = a_p − g.
  std::optional<Eigen::Vector3d> point_mm;
  // Threads of the streamed trial (io/trial_pipeline.h: all parse a CSV trial's blocks
  // of rows, check, estimate and format): 0 = one per core
  // (std::thread::hardware_concurrency), at most
  // kKinematicsDefaultMaxThreads; 1 = everything on the calling thread. The output
  // does not depend on it, byte for byte. Each thread keeps ~4 MB of chunks in flight.
  int threads = 0;
  // The consistency check (issue 19, kinematics/consistency.h): always on; its
  // detector's settings, and what an inconsistent trial does (`--on_inconsistent`).
  ConsistencyOptions consistency;
  InconsistencyPolicy on_inconsistent = InconsistencyPolicy::kWarn;
};

// Seed script VI on files: the rest trial (read whole; `rest_gravity_in_helmet` as in
// Create), then the test trial streamed chunk by chunk (CSV through TrialCsvStream; a
// .mat of uncompressed doubles through MatTrialStream, io/trial_mat.h; another .mat is
// read whole) and every frame written to `out_path` (SPEC §5.5) through the atomic
// KinematicsCsvWriter: memory does not depend on the trial's length for CSV, C3D and a
// streamed .mat, and nothing is written on any error. `warnings` (may be
// null) receives the readers' warnings (saturation, ...) and an ill-conditioning
// warning for M. `progress` (may be null) shows the reading of the rest trial (bytes)
// and then "kinematics" in frames written / frames in the trial (for CSV estimated from
// the bytes read so far, exact at the end; a .mat trial read whole: its reading is
// shown first).
// On several threads (output.threads) a CSV trial is cut into blocks of rows that every
// thread parses (io/trial_block.h: the checks across rows in file order, the first
// error of the file as the row-by-row reader names it), then checks the channels,
// estimates and formats; other formats are read in chunks on one thread at a time
// (io/trial_pipeline.h). The rows are written in order, the same bytes whatever the
// thread count. Memory: a few chunks (~1 MB blocks of text, or kKinematicsChunkFrames
// frames) in flight, independent of the trial's length.
// `max_time_jitter`: the readers' timestamp tolerance (TrialReadOptions, both trials).
// The rest trial is refused, before anything is written, if it moves or is too short
// for the offsets (CheckRestTrial with `rest_check`, health/rest_check.h), or if its
// voltages put the helmet in another attitude than `rest_gravity_in_helmet` beyond what
// the offsets' drift explains (CheckRestAttitude with `rest_check.attitude`,
// health/rest_attitude.h: the implied angle and axis named; a residual inconsistency
// is a warning). `rest_attitude` (may be null) receives that fit, for the summary.
// Broken channels (health/channel_health.h) among those used: a calibration mark
// (Create), a dead or railed channel in the rest trial, or in the test trial (detected
// while streaming, O(1) per channel) refuse with one line naming the trial, the
// channels and --exclude_channels; nothing is written. The output has the SPEC §5.5
// columns and `saturated` (io/kinematics_csv.h): per frame, the number of channels
// used that are at an ADC rail (rails of TrialReadOptions), 0 = none. `output`: the
// method, the σ columns after `saturated` (the nine totals, then their calibration
// and noise parts apart: io/kinematics_csv.h, kinematics_ml.h SigmaParts), the point
// (KinematicsFileOptions); with σ, the warnings of SigmaWarnings (channels without
// any calibration uncertainty, assumed noise) go to `warnings` and into the file's
// leading comment lines.
// Consistency (issue 19, kinematics/consistency.h): every frame's χ² is the last column,
// `consistency_chi2`; the verdict (ConsistencyVerdict::Summary, "consistency: ...") is
// the file's first comment line, "# kinematics: consistency: ...", fixed-width,
// written in place before the rename, and goes to `verdict` (may be null). An
// inconsistent trial is isolated on a second read of the span's frames, then
// output.on_inconsistent: warn writes as usual; refuse writes nothing and fails with
// one line naming the trial, the channel(s), the kind and the span; exclude writes the
// kinematics re-estimated without the isolated channel(s), exactly as
// --exclude_channels would (health/channel_selection.h), the line saying so and what
// the check finds without them (`verdict`: the first run's, with `excluded` set);
// nothing isolated, exclude writes as warn.
Status ComputeKinematicsFile(
    const Calibration& c,
    const std::string& rest_path,
    const Eigen::Vector3d& rest_gravity_in_helmet,
    const std::string& trial_path,
    const std::string& out_path,
    Warnings* warnings,
    ProgressMeter* progress = nullptr,
    double max_time_jitter = kDefaultMaxTimeJitter,
    const RestCheckOptions& rest_check = RestCheckOptions(),
    const KinematicsFileOptions& output = KinematicsFileOptions(),
    RestAttitudeFit* rest_attitude = nullptr,
    ConsistencyVerdict* verdict = nullptr);

// The width of the reserved first comment line of a kinematics output, bytes.
constexpr size_t kConsistencyCommentBytes = 640;

// The columns ComputeKinematicsFile writes, in order: SPEC §5.5's ten, `saturated`,
// then with `sigma` the nine sigma_* and the 27 split columns, then the consistency
// χ² (`consistency_chi2`; io/kinematics_csv.h).
std::vector<std::string> KinematicsColumnNames(bool sigma);

// A trial for ComputeKinematics: a file (`path`, read as ComputeKinematicsFile reads
// it) or a trial already in memory (`trial`, not owned; checked by the reader that made
// it; it must hold the calibration's channels). `trial` wins when both are set.
struct KinematicsTrialInput {
  std::string path;
  const Trial* trial = nullptr;
};

// ComputeKinematicsFile in memory (the Python module's shct.kinematics): the same
// checks, errors, warnings and progress, the same values frame by frame (one pipeline:
// the file's numbers are these, formatted), returned as a Trial whose names are
// KinematicsColumnNames(output.sigma) and whose columns hold the values (saturated as
// a count in a double). Nothing of the trial is copied whole beyond the result. The
// consistency verdict and policy are ComputeKinematicsFile's (`verdict`, may be null;
// with exclude, the result is the run without the isolated channel(s)).
StatusOr<Trial> ComputeKinematics(
    const Calibration& c,
    const KinematicsTrialInput& rest,
    const Eigen::Vector3d& rest_gravity_in_helmet,
    const KinematicsTrialInput& trial,
    Warnings* warnings,
    ProgressMeter* progress = nullptr,
    double max_time_jitter = kDefaultMaxTimeJitter,
    const RestCheckOptions& rest_check = RestCheckOptions(),
    const KinematicsFileOptions& output = KinematicsFileOptions(),
    RestAttitudeFit* rest_attitude = nullptr,
    ConsistencyVerdict* verdict = nullptr);

// ---- Channels left out (issue 9: --exclude_channels, health/channel_selection.h) ----
//
// Kinematics run on the channels that remain when the geometry allows it: rank(M) = 12
// with the remaining accelerometers and rank(S_g N_gᵀ) = 3 with the remaining gyros
// (HelmetKinematics::Create refuses otherwise). What it costs is the growth of the
// outputs' noise. For independent white channel noise Σ = diag(σᵢ²) the per-frame
// covariance of the outputs is (eq. 25, 26, 28)
//   Cov[w*; a₀ − g] = P Σ Pᵀ,   Cov ω̇ = A P Σ Pᵀ Aᵀ (A: axial(W) of w*),
//   Cov ω = G Σ_g Gᵀ,
// and their diagonals' square roots are the 1-σ per axis below.

// Per-frame 1-σ of each output axis, in its unit.
struct KinematicsNoise {
  Eigen::Vector3d wdot_rad_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_mm_s2 = Eigen::Vector3d::Zero();  // a₀ − g
  Eigen::Vector3d w_rad_s = Eigen::Vector3d::Zero();
};

// The noise of `k`'s outputs for channel noise σ (V rms, the calibration's order).
KinematicsNoise PredictKinematicsNoise(const HelmetKinematics& k,
                                       const Eigen::VectorXd& acc_sigma_v,
                                       const Eigen::VectorXd& gyro_sigma_v);

// The noise with every channel of a calibration vs without the excluded ones.
struct ExclusionNoiseGrowth {
  std::vector<std::string> excluded;          // the calibration's channels left out
  size_t accelerometers = 0, gyroscopes = 0;  // remaining
  size_t all_accelerometers = 0, all_gyroscopes = 0;  // of the calibration
  KinematicsNoise all, remaining;
  // The rest trial showed no noise on any remaining channel of a kind (noise-free
  // data): a common σ of 1 mV is assumed for it, so only the ratios mean something.
  bool assumed_sigma = false;
  // The table printed by `shct kinematics` (one line per output axis: all channels,
  // without the excluded ones, ratio), lines ending in "\n".
  std::string Format() const;
};

// Σ: σ_n of each remaining channel measured on `rest` (health/rest_check.h, the
// sample-to-sample noise); an excluded channel (broken: its own noise says nothing of a
// working one) and a remaining one that shows none get the median σ of the remaining
// channels of their kind. `excluded` are channels of `full` (channel_selection.h
// validates names). Errors: the remaining channels do not determine the kinematics,
// with the reason ("kinematics: without acc_1, …, 11 of 20 accelerometers and 3 of 3
// gyroscopes remain, too few for the kinematics: …", then the count, or the rank and
// the weak combination of M or of the gyros); `rest` lacks a remaining channel.
StatusOr<ExclusionNoiseGrowth> PredictExclusionNoiseGrowth(
    const Calibration& full, const std::vector<std::string>& excluded, const Trial& rest);

// On files: reads `rest_path` (the excluded channels' columns may be absent), checks it
// (CheckRestTrial on the remaining channels; timestamps within `max_time_jitter`, as
// TrialReadOptions) and predicts as above.
StatusOr<ExclusionNoiseGrowth> PredictExclusionNoiseGrowthFile(
    const Calibration& full,
    const std::vector<std::string>& excluded,
    const std::string& rest_path,
    const RestCheckOptions& rest_check,
    Warnings* warnings,
    double max_time_jitter = kDefaultMaxTimeJitter);

// What `shct kinematics --exclude_channels` does before the kinematics (and
// shct.kinematics(exclude_channels=...)): the calibration without `excluded`
// (health/channel_selection.h ExcludeChannels: names checked, "excluded_channels" in
// the provenance) and the note printed with the result: the noise growth table
// (ExclusionNoiseGrowth::Format, on the rest trial: `rest` a file read as
// PredictExclusionNoiseGrowthFile reads it, or a trial in memory) when channels were
// left out, else, for a calibration made without some channels, "the calibration was
// made without acc_7 (provenance excluded_channels)\n"; empty otherwise.
struct KinematicsExclusion {
  Calibration remaining;
  std::string note;  // lines ending in "\n"
};
StatusOr<KinematicsExclusion> ExcludeKinematicsChannels(
    const Calibration& c,
    const std::vector<std::string>& excluded,
    const KinematicsTrialInput& rest,
    const RestCheckOptions& rest_check,
    Warnings* warnings,
    double max_time_jitter = kDefaultMaxTimeJitter);

}  // namespace shct
