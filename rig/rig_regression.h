#pragma once
// Pieces shared by the rig calibrations (seed scripts II–IV: MP, DP, gyro; SPEC §4):
// a session's rig trial with its encoder kinematics, the trimming of the filter edges,
// and the excitation of a regression design measured in physical units.
//
// Why an excitation measure of our own. estimators/linear_least_squares.h scales every
// column of a design to unit norm before judging its rank. That makes the verdict
// independent of units, but it also blows a column that is zero up to rounding (e.g.
// the specific force along the axis of a single pendulum, 1e-13 mm/s² from the
// trigonometry of a 90° mount) into a unit column of noise, and it hides a design that
// is merely weak in absolute terms (a free pendulum swing). So the rig procedures first
// look at the regressors themselves, in their physical unit:
//     X (m × k), one row per frame,   X̄ = its column means,
//     excitation σⱼ = j-th singular value of (X − 1 X̄ᵀ) / √m,
// i.e. the rms variation of the regressors along their j-th principal direction
// (centred, because a constant part is absorbed by the channel offset). A parameter
// combination along a direction with σ = 0 is not excited at all (refused); a small σ
// makes its estimate noisy: for white output noise of σ_V volts and regressor rows
// multiplied by the fitted row p, the predicted std along that direction is ≈
// σ_V / (σ √m) (the regression's own std is reported too).

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/calibration.h"
#include "core/format.h"
#include "core/progress.h"
#include "core/session.h"
#include "core/status.h"
#include "core/trial.h"
#include "estimators/channel_fit.h"
#include "health/channel_health.h"
#include "models/filters.h"
#include "models/rig_kinematics.h"
#include "rig/rig_budget_options.h"
#include "session/provenance.h"

namespace shct {

// One mp / dp_* trial of a session with the encoder kinematics of every frame.
struct RigTrial {
  const TrialEntry* entry = nullptr;
  Trial trial;
  std::vector<RigState> states;  // one per frame (models/rig_kinematics.h)
};

// Rig trials kept for a second reader, so that one procedure reads each file once:
// refine collects the first session's dp trials, then its linear start values
// (calibrate-dp, calibrate-gyro) need the same trials again. A file marked with Keep
// is kept as LoadRigTrial read it (the trial, its encoder kinematics and the reader's
// warnings); a later LoadRigTrial of the same file with the same filter is served from
// memory, with the same warnings. Only the manifest's own rig description is cached:
// pass no cache where the entry carries other rig parameters (a re-linearised trial).
class RigTrialCache {
 public:
  void Keep(const std::string& file_path) { keep_.insert(file_path); }
  bool Keeps(const std::string& file_path) const { return keep_.count(file_path) > 0; }
  // Frees the kept trials (the marks stay).
  void Clear() { kept_.clear(); }

  struct Kept {
    RigTrial trial;
    LowPassOptions lowpass;
    Warnings warnings;  // the reader's, given again to each later reader
  };
  // The trial kept for `file_path` read with `lowpass`, or null.
  const Kept* Find(const std::string& file_path, const LowPassOptions& lowpass) const;
  void Store(const std::string& file_path, Kept kept) {
    kept_[file_path] = std::move(kept);
  }
  // Files read again with other rig descriptions (refine/refine_modes.h): with
  // KeepRead, LoadRigTrial keeps every file it reads as read (the Trial, no kinematics)
  // and serves it again for any description, computing the kinematics anew (the
  // reader's warnings are not given again).
  void KeepRead() { keep_read_ = true; }
  bool KeepsRead() const { return keep_read_; }
  const Trial* FindRead(const std::string& file_path) const {
    auto it = read_.find(file_path);
    return it == read_.end() ? nullptr : &it->second;
  }
  void StoreRead(const std::string& file_path, Trial trial) {
    read_[file_path] = std::move(trial);
  }

 private:
  std::set<std::string> keep_;
  std::map<std::string, Kept> kept_;
  bool keep_read_ = false;
  std::map<std::string, Trial> read_;
};

// Reads `entry` (session/session_trials.h LoadSessionTrial), checks that it names a rig
// and holds the session's channels `channels`, and computes RigStatesFromTrial with
// `lowpass`. Errors name the trial file. `progress` (may be null) shows the reading.
// `cache` (may be null): served from it when it holds the file, kept in it when it
// marks the file (RigTrialCache).
StatusOr<RigTrial> LoadRigTrial(const SessionManifest& session,
                                const TrialEntry& entry,
                                const std::vector<std::string>& channels,
                                const LowPassOptions& lowpass,
                                Warnings* warnings,
                                ProgressMeter* progress = nullptr,
                                RigTrialCache* cache = nullptr);

// Frames [first, last) left after dropping round(trim_s · f_s) frames at each end of
// `trial`. Error naming the trial when fewer than `min_frames` remain.
StatusOr<std::pair<size_t, size_t>> TrimmedRange(const Trial& trial,
                                                 double trim_s,
                                                 size_t min_frames);

// The load–trim–count loop of the rig-trial procedures (MP, DP step 3, gyro): every
// entry read (LoadRigTrial with `channels` required), its `checked` channels examined
// for dead and railed ones (health/channel_health.h, into `health`), `check` (may be
// empty) run on it, and the frames left after trimming edge_trim_s at each end
// counted. Errors: those of the reads and checks, and fewer than min_frames frames in
// all ("<files>: only N frames after trimming the filter edges; need M"). `cache` as
// for LoadRigTrial.
struct TrimmedRigTrials {
  std::vector<RigTrial> trials;                   // in the entries' order
  std::vector<std::pair<size_t, size_t>> ranges;  // kept frames [first, last)
  size_t total = 0;                               // Σ kept frames
};
StatusOr<TrimmedRigTrials> LoadTrimmedRigTrials(
    const SessionManifest& session,
    const std::vector<const TrialEntry*>& entries,
    const std::vector<std::string>& channels,
    const std::vector<std::string>& checked,
    const LowPassOptions& lowpass,
    double edge_trim_s,
    size_t min_frames,
    const ChannelHealthOptions& health_options,
    ChannelHealthLog* health,
    Warnings* warnings,
    ProgressMeter* progress,
    const std::function<Status(const TrialEntry&, const Trial&)>& check = {},
    RigTrialCache* cache = nullptr);

// The options every rig-trial procedure (MP, DP, gyro) shares: the encoder filter, the
// edge trim (s) and the frames needed for four parameters per channel. Returns what is
// wrong, or an empty string.
std::string RigTrialOptionsProblem(const LowPassOptions& lowpass,
                                   double edge_trim_s,
                                   size_t min_frames);

// Per kept frame of `trials` (frames [ranges[k].first, ranges[k].second) of trial k, in
// order): (a₀ − g) in {H} and W = F(ω̇) + F(ω)² (SPEC §3), the kinematics every
// accelerometer channel of MP and DP shares.
struct StackedKinematics {
  std::vector<Eigen::Vector3d> a0_minus_g;  // mm/s²
  std::vector<Eigen::Matrix3d> W;           // s⁻²
};
StackedKinematics StackKinematics(const std::vector<RigTrial>& trials,
                                  const std::vector<std::pair<size_t, size_t>>& ranges);

// The voltages (V) of `channel` at the same kept frames in the same order: the
// regression's left-hand side, one entry per row of StackKinematics.
Eigen::VectorXd StackColumn(const std::vector<RigTrial>& trials,
                            const std::vector<std::pair<size_t, size_t>>& ranges,
                            const std::string& channel);

// The excitation of X described above: `rms` descending (the unit of X), `directions`
// the matching unit right singular vectors (columns, k × k).
struct Excitation {
  Eigen::VectorXd rms;
  Eigen::MatrixXd directions;
  double min() const { return rms[rms.size() - 1]; }
};
Excitation CentredExcitation(const Eigen::MatrixXd& X);

// "0.99·Sn_x + 0.12·Sn_y": the terms of v with |weight| ≥ 0.1·max|v|, the largest
// reading positive.
std::string DirectionText(const Eigen::VectorXd& v,
                          const std::vector<std::string>& names);
// The directions of `ex` whose rms (times `scale`) is below `level`, weakest last, each
// as DirectionText of `names` followed by its rms in `unit` when a unit is given, "; "
// between them: "Sn_x (0.12 deg/s); 0.98·Sn_y + 0.20·Sn_z (3.4 deg/s)". The text of the
// rig procedures' refusals and ill-conditioning warnings (MP, DP, gyro).
std::string DirectionsBelow(const Excitation& ex,
                            double level,
                            const std::vector<std::string>& names,
                            const std::string& unit = "",
                            double scale = 1.0);
// The options check of the rig regressions with a refusal and a warning level of
// excitation (MP, gyro): RigTrialOptionsProblem, `min_level` finite and > 0,
// `warn_level` finite and ≥ `min_level` (named min_name, warn_name), and `health`.
// Errors read "<procedure> options: <what is wrong>".
Status CheckRigRegressionOptions(const std::string& procedure,
                                 const LowPassOptions& lowpass,
                                 double edge_trim_s,
                                 size_t min_frames,
                                 double min_level,
                                 double warn_level,
                                 const std::string& min_name,
                                 const std::string& warn_name,
                                 const ChannelHealthOptions& health);
// The columns of the regression V = [xᵀ 1] [S n; O] (MP, DP static, gyro).
extern const std::vector<std::string> kAxisOffsetNames;  // Sn_x, Sn_y, Sn_z, O
// "(0.99, 0.12, 0.00)".
std::string VectorText(const Eigen::Vector3d& v, int decimals = 2);
// A computed value in the rig procedures' messages: 3 significant digits (%.3g).
inline std::string Number(double v) { return internal::FormatG(v, 3); }

// Comma-separated files of the trials, for messages: "mp_x.csv, mp_y.csv".
std::string TrialFiles(const std::vector<const TrialEntry*>& entries);

// ---- The rig description's part of the uncertainty budget (issue 18) ----------------
//
// What the rig procedures (MP, DP, gyro) regress on is computed from the rig
// description (core/rig.h: joint axes and points, encoder zeros, mount, g₀) and from
// the trials' encoders and time base; none of that is exact. The rig file states the
// 1-σ of each parameter (records/rig_yaml.h; 0 = exact as described), the session the
// 1-σ of the sample rate (core/session.h sample_rate_std_ppm). AddRigBudget turns them
// into components of every channel's budget (core/uncertainty_budget.h), by re-fitting:
//
//  • Deterministic parameters (rig_geometry: axis tilts ×2, point ×3 per joint, mount
//    rotation ×3 and origin ×3; encoder_zero: each joint's zero; gravity: g₀, one
//    parameter for every rig of the call, σ the largest stated — the rigs are in one
//    lab; time_base: one relative rate error for every trial). Each is moved by ±σ,
//    the procedure's own re-fit (`refit`: the rig kinematics from the moved
//    description, then the same regression) is run, and the central difference
//    (E₊ − E₋)/2 is that parameter's effect on S, O and each position coordinate; on
//    the axis its angle ∠(n₊, n₋)/2. The effects of one component are added in
//    quadrature (independent parameters; each rig file is its own). Central
//    differences: the even (nonlinear) part of the response cancels, so a large stated
//    σ is still propagated to first order with an error O(σ³) instead of O(σ²). The
//    hold frames of DP's static fit and every trimmed range stay those of the nominal
//    fit: a σ moves the estimate, not the choice of data.
//  • Encoder quantisation (encoder_resolution): random, not a bias (its error depends
//    on where the true angle falls between codes). A Monte Carlo of dither draws: with
//    s the encoder column low-passed (`smoothing`, a proxy for the true angle, within a
//    fraction of a step), each draw m re-quantises s + uₘ on the encoder's grid and
//    subtracts uₘ, uₘ ~ U(−q/2, q/2) per trial and encoder, which is a new realisation
//    of the quantisation error with its real structure (constant over a hold, a
//    staircase at the turning points, where the linearised white-noise model q/√12
//    falls 20 % short on the gyros' S); the component is the rms over the draws of
//    E(draw) − E(s). Precision: with M draws the σ found is within ≈ 1/√(2M) of the
//    true one (M = 32: 12.5 %); the draws come from a fixed seed, so the output is
//    reproducible. q: the rig file's resolution_deg, else EncoderResolutionFromColumn
//    of the encoder's columns in the trials (the smallest step found; 0 = no grid seen:
//    no component).
//
// Cost: 2 re-fits per parameter with a σ > 0 (MP: 2 rigs × 12 + g₀ + time base = 26;
// DP: 20; gyro: 11, its ω_H not depending on points, origin or g₀) and M + 1 for the
// quantisation; a re-fit is the procedure's regression without its checks (the rig
// kinematics and the least squares). Measured: rig/README.md.

// One channel's estimate of a re-fit (the quantities its budget covers).
struct RigChannelEstimate {
  std::string channel;
  double sensitivity = 0.0;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double offset = 0.0;
  bool has_position = false;  // DP: positions fitted
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
};

// What a re-fit gets: per trial of the procedure, in the order given to AddRigBudget,
// the rig description and the encoder columns (a Trial with only the rig's enc_*
// columns, sample_rate_hz and path), either of them moved.
struct RigRefitInput {
  std::vector<RigDescription> rigs;
  std::vector<Trial> encoders;
};
// The procedure's regression on moved inputs: the estimate of every channel it fits
// (a channel absent from a result is left out of the budget).
using RigRefit =
    std::function<StatusOr<std::vector<RigChannelEstimate>>(const RigRefitInput&)>;

// The options: rig/rig_budget_options.h RigBudgetOptions.

// The encoder's step, deg per count, from a column of encoder angles: the smallest
// |difference| of consecutive values above 1e-9 deg, divided by the smallest d in 1..4
// such that ≥ 99 % of the non-zero differences lie within 1e-3 step of a whole multiple
// of it (a fast motion may never move by one count); 0 when no difference or no such
// grid is seen (an unquantised or noisy encoder, or one that never moved).
double EncoderResolutionFromColumn(const std::vector<double>& deg);

// Computes the rig components (above) of every channel of `cal` that `refit` estimates
// and adds them to its budget: the budget already in provenance->extra()
// ["uncertainty_budget"] when there is one (core/uncertainty_budget.h BudgetFromJson),
// else one made of the calibration's std as its "statistical" component (sensitivity,
// axis_deg, offset, and the position coordinates of a channel whose estimate has them).
// Each deterministic parameter also becomes a cross-channel mode of `cal`
// (core/calibration.h CalibrationMode, named by its label, e.g. "<rig file> joint 2
// point x", "g0", "sample rate (ppm) of <session>"): the central difference of every
// channel's S, n, O and fitted r, so that `kinematics` and `impact` draw it ONCE for all
// the channels (the budget's component is √Σ of the same differences, the axis' as the
// angle); a channel it does not move at all (every difference exactly 0: the time base
// on DP's static S and axis, g₀ on a gyro) is not listed in it, and a mode that moves
// no channel is not written. The quantisation stays per channel (its effect is random,
// not a common bias, and it is small: taken as independent between channels). The
// channel's std is then set to the budget's totals, and the provenance gets the budget
// ("uncertainty_budget") and what it was made of ("rig_uncertainty": per rig file the σ
// used, per encoder its resolution and where it came from, the sample-rate σ, the draws).
// `trials`: the procedure's rig trials (entry with its rig description, the trial read).
// A re-fit that fails (a moved description the design refuses) leaves that parameter out
// with a warning (also in the provenance). `rates_only`: the re-fit sees ω_H only
// (calibrate-gyro), which the joint points, the mount origin and g₀ do not move (ω = Σ aₖ
// θ̇ₖ): those parameters are skipped (their effect is exactly 0). options.skip_*: the
// encoder zeros / mount rotations / mount origins are skipped too (a caller that
// estimates them itself: refine's start values, refine/refine.h "Uncertainty budget");
// options.lengths_only: only the joint points and mount origins.
Status AddRigBudget(const SessionManifest& session,
                    const std::vector<const RigTrial*>& trials,
                    const RigRefit& refit,
                    const RigBudgetOptions& options,
                    Calibration* cal,
                    Provenance* provenance,
                    Warnings* warnings,
                    bool rates_only = false);

// The rig file of a trial entry, as AddRigBudget names its modes: the resolved path,
// else as the manifest names it, else the description's own path, else the trial.
std::string RigFileKey(const TrialEntry& entry);

// The deterministic parameters of ONE rig file with a stated σ > 0, as AddRigBudget
// moves them (same labels, components and steps; g₀, which is one parameter for every
// rig, and the time base, a property of the trials, are not included): for a caller that
// propagates them through its own estimate (refine/refine_modes.h). `key`: RigFileKey.
struct RigDescriptionParameter {
  std::string component;  // budget::k*
  std::string label;      // "<key> joint 2 point x", as the mode is named
  double sigma = 0.0;     // in the parameter's unit (deg, mm)
  bool zero = false, mount_rotation = false, mount_origin = false;  // its kind
  std::function<void(RigDescription*, double)> move;  // by a signed step (its unit)
};
std::vector<RigDescriptionParameter> RigDescriptionParameters(const std::string& key,
                                                              const RigDescription& rig);

}  // namespace shct
