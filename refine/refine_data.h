#pragma once
// The data of the refinement (refine/refine.h): every trial used, read once, turned into
// the kinematic input of the sensor models ("Kinematic input"), binned ("Binning") and
// given the whitening σ of its entries ("Whitening"). Binning and the gyro transfer
// function are in refine/refine_binning.cc, the noise model in refine/refine_noise.h.

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/session.h"
#include "core/status.h"
#include "health/channel_health.h"
#include "models/cost_functions.h"
#include "models/filters.h"
#include "refine/refine_options.h"
#include "refine/rig_parameters.h"

namespace shct {

class RigTrialCache;  // rig/rig_regression.h

// One trial's kinematic input and voltages (the data of the problem). After
// CollectRefineData every per-frame array holds one entry per BIN (refine/refine.h
// "Binning").
struct RefineTrial {
  int session = 0;                    // index into the sessions given
  const TrialEntry* entry = nullptr;  // into the caller's SessionManifest
  std::string file;
  TrialKind kind = TrialKind::kRest;
  double sample_rate_hz = 0.0;  // of the trial file, Hz
  int bin_frames = 1;           // file frames averaged per entry
  // Per-frame arrays (BinRefineTrial averages every one of them; a new per-frame array
  // must be added there too).
  std::vector<AccelerometerFrame> frames;    // accelerometer input per kept frame
  std::vector<double> t_s;                   // per kept frame: the trial's t, s
  std::vector<Eigen::Vector3d> omega_rad_s;  // per kept frame; empty: no gyro rows
  std::vector<std::vector<double>> acc_v;    // [accelerometer][frame]
  std::vector<std::vector<double>> gyro_v;   // [gyro][frame]; empty with omega, and
                                             //   for a gyro without a column here
  std::vector<size_t> source_frame;  // frame index in the file (first frame of a bin)
  // rest and so_motion: the world's up (−ĝ) in {H} per kept frame, the direction in
  // which a₀ − g moves when g₀ grows (refine/refine_modes.h); empty for rig trials.
  std::vector<Eigen::Vector3d> up_in_helmet;
  // Per channel, V: the whitening σ of one entry (the rest trials binned alike) and
  // the σ the entry's noise actually has (differs from the whitening σ only for the
  // filtered gyro voltages of rig trials; the unit of ResidualStats::rms_sigma).
  std::vector<double> acc_sigma_v, gyro_sigma_v, gyro_noise_sigma_v;
  bool gyro_filtered = false;  // gyro_v passed through MatchEncoderRateTransfer
  // Rig parameters (refine/refine.h): the index of the trial's rig in the RigParameters
  // given to CollectRefineData, or -1; with rig >= 0, ∂(a₀ − g, W)/∂δp per kept frame
  // and, with gyros, ∂ω/∂δp per kept frame (parallel to frames / omega_rad_s). Averaging
  // frames (e.g. over bins) extends to them exactly: the mean of f(p₀) + J δp is mean
  // f(p₀) + (mean J) δp.
  int rig = -1;
  std::vector<AccelerometerFrameJacobian> frame_jacobians;
  std::vector<GyroFrameJacobian> omega_jacobians;
};

// Automatic bin size (refine.h "Binning"): the largest m with f_s / m ≥ 20 f_c, f_c
// the cut-off of the low-pass that shaped the trial's kinematic input; 1 when that filter
// is disabled (the input then has content up to Nyquist).
int AutoBinFrames(double sample_rate_hz, const LowPassOptions& filter);

// The bins of m consecutive entries [first, last) of `t`: runs of consecutive
// source_frame are cut into floor(length / m) bins (the remainder of each run is
// dropped), so that no bin straddles a dropped frame, a hold boundary or a trial edge.
std::vector<std::pair<size_t, size_t>> BinRanges(const std::vector<size_t>& source_frame,
                                                 int m);
// `t` with every per-frame array averaged over BinRanges(t.source_frame, m) (exact for
// the models, which are linear in the per-frame input; header "Binning"); bin_frames
// multiplied by m. σ fields are left as they are.
RefineTrial BinRefineTrial(const RefineTrial& t, int m);

// The transfer function of the encoder rate (Derivative of LowPassZeroPhase, SPEC §4.1)
// applied to a signal that is ALREADY a rate (a gyro voltage): the same zero-phase
// low-pass, then the Simpson weights [1, 4, 1]/6 (the mean over ±1 sample that the
// central difference takes of the true rate; header "Gyro voltages of rig trials").
std::vector<double> MatchEncoderRateTransfer(const std::vector<double>& rate_signal,
                                             double sample_rate_hz,
                                             const LowPassOptions& lowpass);

struct RefineData {
  std::vector<std::string> sessions;        // names, in the order given
  std::vector<std::string> accelerometers;  // helmet order (same for all sessions)
  std::vector<std::string> gyroscopes;
  double gravity_mm_s2 = kDefaultGravityMmS2;
  std::vector<RefineTrial> trials;
  std::vector<double> acc_sigma_v, gyro_sigma_v;  // per-sample σ₁ per channel, V
  // Dead or railed channels of the trials read (health/channel_health.h), in reading
  // order: rest trials, rig trials (accelerometers and gyros), so_motion
  // (accelerometers).
  std::vector<ChannelFinding> channel_health;
};

// The data of the problem (refine/refine.h "Kinematic input", "Binning" and
// "Whitening"):
// trials read, turned into kinematic inputs and binned, with the σ of their entries.
// Errors: no session, channel lists differing between sessions, a session name or a
// trial file given twice (refine.h "Trials"), no rest trial, a trial that cannot be
// read or lacks a required channel, an so_motion trial without the SO reference needed
// for the marker model, bins so long that the rest trials hold fewer than 10 or a trial
// none.
StatusOr<RefineData> CollectRefineData(const std::vector<SessionManifest>& sessions,
                                       const RefineOptions& options,
                                       Warnings* warnings);
// The same with the rig trials' kinematics at the rigs' current parameters (rigs[k].p)
// and the Jacobians of their free slots (rigs null: the overload above).
StatusOr<RefineData> CollectRefineData(const std::vector<SessionManifest>& sessions,
                                       const RefineOptions& options,
                                       const std::vector<RigParameters>* rigs,
                                       Warnings* warnings);

// The rig trials of `data` (RefineTrial::rig >= 0) collected again at the rigs' current
// parameters rigs[k].p, with the Jacobians of their free slots (the re-linearisation of
// refine/rig_parameters.h; the other trials, the σ and the channel findings are the
// data's own). `data` must come from CollectRefineData of the same sessions, options
// and rigs.
Status RelineariseRigTrials(const std::vector<SessionManifest>& sessions,
                            const RefineOptions& options,
                            const std::vector<RigParameters>& rigs,
                            RefineData* data);

// The rig trial `old` of `data` collected again with the rig description `moved` in
// place of its entry's (the kinematic input only; its bins, σ, rig index and rig
// Jacobians are `old`'s): refine's modes (refine/refine_modes.h). `cache` (may be
// null; RigTrialCache::KeepRead): each file read once for all descriptions. Errors:
// those of reading the trial, or other frames kept than `old`'s.
StatusOr<RefineTrial> RecollectRigTrial(const std::vector<SessionManifest>& sessions,
                                        const RefineOptions& options,
                                        const RefineData& data,
                                        const RefineTrial& old,
                                        const RigDescription& moved,
                                        RigTrialCache* cache = nullptr);

namespace internal {
// CollectRefineData without RefineOptions::Check (for Refine, which checked them).
// `start_trials` (may be null): the rig trials it marks are kept in it as read, for
// the start values (refine/refine_init.h MarkStartTrials).
StatusOr<RefineData> CollectRefineDataChecked(
    const std::vector<SessionManifest>& sessions,
    const RefineOptions& options,
    const std::vector<RigParameters>* rigs,
    Warnings* warnings,
    RigTrialCache* start_trials = nullptr);
}  // namespace internal

}  // namespace shct
