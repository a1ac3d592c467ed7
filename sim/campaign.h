#pragma once
// A complete simulated calibration campaign in the data contract (SPEC §5): the
// simulator is the independent witness of the physics (ARCHITECTURE.md) — it uses the
// geometry basics and the io/ writers, never estimators/, the procedures or
// models/rig_kinematics.
//
// SimulateCampaign(options, DIR) writes
//   DIR/helmet.yaml                       SPEC §5.2 (sites, channels, H1..H4)
//   DIR/mp_x.yaml, DIR/mp_y.yaml          MP, one horizontal joint (x of {0}) at
//                                         rig_axis_height_mm, {H} origin mp_length_mm
//                                         below it; mp_y: helmet remounted rotated 90°
//                                         about the vertical (R_mount = Rz(90°)); both
//                                         mountings are TruthOptions::mp_x_mount,
//                                         mp_y_mount (options.h MpMount)
//   DIR/dp.yaml                           DP: joint 1 about x of {0}; joint 2 about z of
//                                         link 1, dp_arm_mm below; {H} origin
//                                         dp_slider_mm off the second axis (x) and
//                                         dp_drop_mm lower; non-zero encoder zeros
//   DIR/session.yaml                      SPEC §5.7, trial files:
//     so_reference.csv   CROSS_O, CROSS_X, CROSS_Y (at (0,0,0), (150,0,0), (20,160,0)
//                        in {H}) and H1..H4; still helmet; markers only
//     wand_<site>.csv    WAND_1, WAND_2 and H1..H4: helmet held by hand (1 mm, 0.5°
//                        sway), the wand pivoting about its tip at the site centre
//                        (entries carry site and tip_mm)
//     so_motion.csv      H1..H4 + acc_* + gyro_* (acc_* only in an accelerometer-only
//                        session, below): quasi-static tumbling (motions.h)
//     mp_x.csv, mp_y.csv enc_1 + sensors (idem): driven θ = A sin(2π f t) (faded in/out),
//     or
//                        with mp_free_swing the exact free pendulum
//     dp_static.csv      enc_1, enc_2 + sensors: the attitudes held, smooth moves
//     dp_dynamic.csv     enc_1, enc_2 + sensors: multi-sine on both axes
//     rest.csv           sensors: helmet upright and still (gravity_in_helmet [0,0,−1])
//                        (with TruthOptions::rest_tilt_deg truly tilted from it)
//     dp_verify.csv      enc_1, enc_2 + sensors: another multi-sine
//     multipos.csv       acc_* + gyro_* (in every session), with CampaignOptions::
//                        multipos_trial (kind multipos, unit V; last in the manifest
//                        but for session 1's impacts):
//                        the helmet at rest, then held by hand in random attitudes
//                        (sim/multipos_trial.h)
//   DIR/dp_verify_truth.csv               true ω̇, a₀ − g, ω in {H} (SPEC §5.5)
//   with impact_trials = N > 0 (sim/impact.h), in session 1 only:
//     impact_1.csv … impact_N.csv  (kind impact, last in session 1's manifest):
//                        acc_* + gyro_* at ImpactOptions::rate_hz (20 kHz, 2000 frames)
//     impact_k_truth.csv true ω̇, a₀ − g, ω in {H} of impact_k (SPEC §5.5)
//     impacts_truth.json every impact's pulse, contact, axes, range rule and truth
//                        metrics (WriteImpactTruth)
//   DIR/truth.json                        the true calibration (SPEC §5.4)
// With so_format = kC3d the three SO kinds are .c3d files instead (markers at
// so_rate_hz, sensors as analog channels at so_analog_rate_hz, Vicon-like labels mapped
// by helmet.yaml; sim/motion_capture.h); kC3dTableCsv writes the same tables as .csv.
// With sessions = N > 1, session k ≥ 2 lives in DIR/session_k/ (session.yaml, trial
// files, dp_verify_truth.csv) and refers to ../helmet.yaml and the shared rigs
// ../mp_x.yaml, ...; sessions are named "session_1" … "session_N"; offsets drift by a
// random walk of offset_drift_v rms per session, everything else is the helmet's own.
//
// With accelerometer_only_sessions (options.h), the so_motion.csv, mp_x.csv and mp_y.csv
// of those sessions hold acc_* but no gyro_* columns (everything else unchanged, their
// accelerometer voltages included); truth.json lists them in its provenance
// "trials_without_gyro_columns" (and the options in "options").
//
// With session_trials (options.h), a session's trials are planned from its own
// TruthOptions (durations, rates, motions, attitudes); the helmet and rigs are shared.
//
// Durations are TruthOptions' times duration_scale, floored at: so_reference, so_wand,
// rest 1 s; mp 3 s; dp_dynamic 4 s; dp_verify 3 s; so_motion 12 s (a shorter tumble
// would not be quasi-static); dp_static holds 0.3 s (moves are not scaled: a faster
// move would be violent); multipos rest 5 s and holds 2.5 s (calibrate-static needs a
// 5 s rest and, with its 1 s window, holds of ≥ 1 s inside each; moves not scaled).
// Fades of the driven motions are at most a quarter of the trial.
//
// With sensitivity_change (options.h) one channel's sensitivity is changed in the
// helmet itself: every trial and truth.json have the changed value.
//
// With faults (options.h, sim/faults.h) the selected trials' sensor columns are faulted
// as they are simulated (Campaign::Simulate); truth.json's provenance "faults" lists
// every (fault, trial) record and impacts_truth.json each impact's own under "faults".
//
// Example usage:
//   CampaignOptions options;
//   CampaignSummary summary;
//   SHCT_RETURN_IF_ERROR(SimulateCampaign(options, "/tmp/campaign", &summary));
//
//   // In memory (tests of estimators that do not want files):
//   StatusOr<Campaign> campaign = Campaign::Create(options);
//   SimulatedTrial dp = campaign->Simulate(campaign->FindTrial(0, "dp_dynamic.csv"));

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/progress.h"
#include "core/rig.h"
#include "core/session.h"
#include "core/status.h"
#include "sim/helmet_truth.h"
#include "sim/impact.h"
#include "sim/multipos_trial.h"
#include "sim/options.h"
#include "sim/random.h"
#include "sim/trial_simulation.h"

namespace shct::sim {

// The rigs of the campaign as designed (nominal descriptions, without σ).
enum class MpMounting { kX, kY };  // kY: helmet rotated 90° about the vertical
RigDescription MakeMpRig(const TruthOptions& truth, MpMounting mounting);
RigDescription MakeDpRig(const TruthOptions& truth);

// Rig descriptions (issue 18). What a rig file states: the nominal rig (MakeMpRig,
// MakeDpRig), the 1-σ of NoiseOptions (rig_*_std, gravity_std_mm_s2) and, with
// state_encoder_resolution, resolution_deg = encoder_resolution_deg (when > 0). The
// rig simulated differs from it by one N(0, σ²) draw per parameter and rig file (each
// of the two tilts of every joint axis, about two directions ⟂ it; each coordinate of
// every joint point; every encoder zero, i.e. the true zero is the stated one plus the
// draw; the mount's rotation R ← Exp(φ) R, φ per component; each coordinate of its
// origin), from a stream of the campaign seed apart from the trials' noise; g₀ is one
// draw for the campaign (the gravity of every trial; the files state the nominal g₀
// and its σ), and so is the clock error ε (SensorSetup::clock_rate_scale = 1 + ε, every
// trial but the impacts; the manifests state sample_rate_std_ppm). truth.json's
// provenance records them: "rigs" (per rig file its true joints, mount and g₀),
// "gravity_mm_s2" (true; also the calibration's top-level gravity) and
// "sample_rate_error_ppm" (ε). With CampaignOptions::exact_descriptions the draws are
// made (the streams unchanged) but not applied: the rigs simulated are the stated
// ones, g₀ the nominal, ε = 0 and the wand tip its nominal length, the σ still stated.
RigDescription StatedRig(const RigDescription& nominal, const NoiseOptions& noise);
RigDescription DrawTrueRig(const RigDescription& stated, Rng* rng);

// Plans of single trials (truth only; noise is applied by SimulateTrial).
// A rig driven by one angle function per joint, sensors on, one encoder per joint.
TrialPlan RigTrialPlan(const RigDescription& rig,
                       std::vector<AngleFunction> angles,
                       double rate_hz,
                       double duration_s);
// A DP motion (SVVP presets or the campaign's multi-sines, options.h) on `rig`.
TrialPlan DpMotionPlan(const RigDescription& rig,
                       const std::pair<MultiSine, MultiSine>& motion,
                       double rate_hz,
                       double duration_s);
// The helmet still in `pose`, sensors only (rest trials).
TrialPlan StillPlan(const RigidTransform& pose, double rate_hz, double duration_s);

// One trial of a session: its manifest entry and its plan.
struct PlannedTrial {
  int session = 0;   // 0-based
  int index = 0;     // position in the manifest
  TrialEntry entry;  // kind, file, site/tip_mm, rig (relative), gravity_in_helmet
  TrialPlan plan;
  // > 1: a motion-capture table (sim/motion_capture.h), markers measured every this
  // many frames (so_motion with CampaignOptions::so_format ≠ kCsv).
  size_t analog_per_frame = 1;
};

struct TrialSummary {
  std::string file;  // path written
  std::string kind;  // so_reference, ...
  size_t frames = 0;
  double rate_hz = 0.0;
  size_t columns = 0;  // including t
};

struct CampaignSummary {
  std::vector<std::string> files_written;  // every file, in writing order
  std::vector<TrialSummary> trials;
  size_t values = 0;  // Σ frames × columns over all trial files
  // Impact trials (CampaignOptions::impact_trials): how many draws had been redrawn
  // and how many scaled down to fit the ADC range (sim/impact.h).
  int impacts = 0, impacts_redrawn = 0, impacts_scaled = 0;
};

// The truth of a campaign, built once from the options: helmet, rigs, session offsets,
// and the plan of every trial. Cheap to build; simulating a trial is the work.
class Campaign {
 public:
  // Fails (with the message of CampaignOptions::Check) on invalid options, and on a
  // fault whose channel the helmet or a selected trial lacks, whose TRIALS selects no
  // trial with sensor columns, or whose start time is beyond a selected trial's last
  // frame (sim/faults.h).
  static StatusOr<Campaign> Create(const CampaignOptions& options);

  const CampaignOptions& options() const { return options_; }
  const HelmetTruth& helmet() const { return helmet_; }
  // The rigs the trials were simulated with (true: DrawTrueRig of the stated ones).
  const RigDescription& mp_x_rig() const { return mp_x_; }
  const RigDescription& mp_y_rig() const { return mp_y_; }
  const RigDescription& dp_rig() const { return dp_; }
  // The rigs as their files state them (nominal values and σ): mp_x.yaml, ...
  const RigDescription& mp_x_rig_file() const { return mp_x_file_; }
  const RigDescription& mp_y_rig_file() const { return mp_y_file_; }
  const RigDescription& dp_rig_file() const { return dp_file_; }
  // True g₀ (mm/s²) and clock error ε (relative) of the campaign.
  double true_gravity_mm_s2() const { return gravity_mm_s2_; }
  double clock_error() const { return clock_error_; }
  const std::vector<SessionOffsetsTruth>& session_offsets() const { return offsets_; }
  const std::vector<std::string>& session_names() const { return session_names_; }
  // The true WAND_2 → tip distance of session s's wand (0-based), mm: the stated
  // TruthOptions::tip_mm plus its N(0, tip_std_mm²) draw (sim/options.h).
  double true_tip_mm(int session) const { return true_tip_mm_.at(session); }
  // Folder of session s (0-based) relative to DIR: "" for the first, "session_k/" else.
  std::string SessionFolder(int session) const;

  // What helmet.yaml holds: the helmet's channels, sites and markers, and with
  // so_format ≠ kCsv the labels of the motion-capture files (sim/motion_capture.h).
  HelmetDescription HelmetFile() const;
  // The manifest of session s (relative paths; rig descriptions attached).
  SessionManifest Manifest(int session) const;
  // Every trial of session s, in manifest order.
  std::vector<PlannedTrial> Plan(int session) const;
  // The trial of session s whose file is `file` (e.g. "dp_dynamic.csv"); CHECK-fails if
  // there is none.
  PlannedTrial FindTrial(int session, const std::string& file) const;
  // The faults of options().faults that apply to this trial (sim/faults.h), in order.
  std::vector<ChannelFault> FaultsOf(const PlannedTrial& planned) const;
  // Simulates one planned trial with the campaign's noise (or `noise` if given) and its
  // faults (FaultsOf).
  SimulatedTrial Simulate(const PlannedTrial& planned,
                          const std::optional<NoiseOptions>& noise = std::nullopt) const;
  // What truth.json holds (SPEC §5.4).
  Calibration TrueCalibration() const;
  // The true motion of session s's multipos trial (whether or not multipos_trial is
  // set): its holds and gravity directions, for tests.
  MultiposMotion Multipos(int session) const;

  // The impacts of session 1 (options().impact_trials of them; trial k is
  // "impact_<k+1>.csv"), each drawn by DrawImpactWithinRange with the session's helmet,
  // offsets and noise from its own stream of the campaign seed (so impact k does not
  // depend on N).
  const std::vector<ImpactSpec>& impacts() const { return impacts_; }
  // The entries of impacts_truth.json (metrics empty).
  std::vector<ImpactTruthEntry> ImpactTruth() const;

 private:
  Campaign() = default;
  Status CheckFaults() const;
  // Every (fault, trial) record of the campaign, in manifest order.
  nlohmann::ordered_json FaultRecords() const;
  CampaignOptions options_;
  HelmetTruth helmet_;
  RigDescription mp_x_, mp_y_, dp_;                 // true
  RigDescription mp_x_file_, mp_y_file_, dp_file_;  // stated
  double gravity_mm_s2_ = kDefaultGravityMmS2;      // true
  double clock_error_ = 0.0;                        // ε
  std::vector<SessionOffsetsTruth> offsets_;
  std::vector<std::string> session_names_;
  std::vector<double> true_tip_mm_;  // per session
  std::vector<ImpactSpec> impacts_;
};

// Writes the whole campaign into out_dir (created if missing, with the session_k/
// subfolders), file by file, each atomically. summary may be null. `progress` (may be
// null) counts the trials simulated and written ("simulate", trials).
// `impact_metrics` (may be empty) computes each impact's truth metrics from its truth
// kinematics for impacts_truth.json ("metrics"; {} without it).
Status SimulateCampaign(const CampaignOptions& options,
                        const std::string& out_dir,
                        CampaignSummary* summary,
                        ProgressMeter* progress = nullptr,
                        const ImpactMetricsFunction& impact_metrics = nullptr);

// What truth.json holds; CHECK-fails on invalid options (check them first).
Calibration TrueCalibration(const CampaignOptions& options);

// Only the multipos trial of the first session (multipos_trial forced on), for tests
// and benchmarks that need no other trial: out_dir/helmet.yaml, multipos.csv,
// session.yaml (listing that trial only) and truth.json, as SimulateCampaign writes
// them.
Status SimulateMultiposSession(const CampaignOptions& options,
                               const std::string& out_dir);

}  // namespace shct::sim
