#pragma once
// Options of the simulator, split as in COLMAP's synthetic data: what is TRUE (helmet,
// rigs, motions, durations, rates: TruthOptions) and how it is MEASURED (noise,
// quantisation, gaps, outliers: NoiseOptions), plus the campaign (seed, sessions).
//
// Units are in the field names or comments: mm, s, deg (angles of motion specs and
// misalignments; the physics itself runs in rad), V, Hz. Every default is inline.
//
// Example usage:
//   CampaignOptions options;                   // the default campaign
//   options.duration_scale = 0.1;              // short trials for a test
//   options.noise = NoiseOptions::NoiseFree();
//   SHCT_RETURN_IF_ERROR(options.Check());

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/units.h"
#include "sim/faults.h"

namespace shct::sim {

// One accelerometer site of the helmet: a location on the shell holding one
// (single-axis site) or three (triaxial site) elements. The wand of an so_wand trial
// touches `centre_mm`; each element sits a few mm from it (TruthOptions::
// element_offset_mm), a real, small SO position error.
struct SiteSpec {
  std::string name;                           // "s1", ...
  Eigen::Vector3d centre_mm;                  // {H}
  std::vector<Eigen::Vector3d> nominal_axes;  // one per element (normalised when used)
};

struct MarkerSpec {
  std::string name;             // "H1", ...
  Eigen::Vector3d position_mm;  // {H}
};

// θ(t) = offset + Σ amplitude·sin(2π f t + phase), with the sinusoidal part faded in and
// out smoothly (C³ septic smoothstep over fade_s at each end) so that a trial starts and
// ends at rest.
struct Sinusoid {
  double amplitude_deg = 0.0;
  double frequency_hz = 1.0;
  double phase_rad = 0.0;
};
struct MultiSine {
  double offset_deg = 0.0;
  std::vector<Sinusoid> components;
  double fade_s = 1.0;  // smooth fade-in/out duration at each end, s (0 = none)
};

// A held DP attitude (joint angles, deg, before the encoder zero offsets).
struct DpAttitude {
  double theta1_deg = 0.0;
  double theta2_deg = 0.0;
};

// How the helmet is mounted on the MP's link (issue 22, the plans' MP mountings): the
// mount rotation R_mount = Rz(yaw) Ry(pitch) Rx(roll) (columns: the axes of {H} in the
// link's frame, which is {0}'s at θ = 0; the joint turns about x of {0}), deg. Upright
// (all 0) swings the helmet about its own x; yaw 90 about its y; pitch or roll tilt it
// on the link. Angles that are whole multiples of 90° give an exact rotation.
struct MpMount {
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};
bool operator==(const MpMount& a, const MpMount& b);
// R_mount of `m` (exact 0 / ±1 entries for multiples of 90°).
Eigen::Matrix3d MpMountRotation(const MpMount& m);

// The SVVP (seed's verification plan) motions of the DP, and the two of the campaign.
enum class DpMotionPreset {
  kSvvpSingleAxis,  // axis 1: 30° sin(2π·0.8 t), axis 2 still at 0
  kSvvpSame,        // both axes 30° sin(2π·0.8 t)
  kSvvpDifferent,   // axis 1: 30° at 0.8 Hz, axis 2: 45° at 0.5 Hz
  kCalibration,     // dp_dynamic default: multi-sine on both axes
  kVerification,    // dp_verify default: another multi-sine on both axes
};
// The pair (axis 1, axis 2) of a preset. SVVP presets have no fade (start in motion).
std::pair<MultiSine, MultiSine> DpMotion(DpMotionPreset preset);

std::vector<SiteSpec> DefaultHelmetSites();      // 4 triaxial + 8 single-axis sites
std::vector<MarkerSpec> DefaultHelmetMarkers();  // H1..H4, non-coplanar
std::vector<DpAttitude> DefaultDpAttitudes();    // 14, spread over the sphere

struct TruthOptions {
  // Seed of the helmet's manufacturing spread (sensitivities, offsets, misalignments,
  // element positions); 0 = use CampaignOptions::seed.
  uint64_t seed = 0;
  double gravity_mm_s2 = kDefaultGravityMmS2;  // g₀, mm/s²; g = (0, 0, −g₀) in {0}

  // ---- Helmet (SPEC §3).
  std::vector<SiteSpec> sites = DefaultHelmetSites();
  std::vector<MarkerSpec> markers = DefaultHelmetMarkers();
  double acc_sensitivity = 2.04e-6;       // V/(mm/s²), nominal
  double acc_sensitivity_spread = 0.02;   // relative, uniform ±
  double acc_offset_v = 2.5;              // V, nominal
  double acc_offset_spread_v = 0.05;      // V, uniform ±
  double acc_misalignment_min_deg = 1.0;  // angle of n from its nominal axis, uniform
  double acc_misalignment_max_deg = 2.0;  //   in [min, max], random direction
  double element_offset_mm = 2.0;  // element position − site centre, rms per axis
                                   //   (N(0, σ²) per coordinate; helmet.yaml states
                                   //   element_location_tolerance_mm = σ per axis)
  // Gyros: nominal axes x, y, z of {H}.
  int gyroscopes = 3;
  double gyro_sensitivity = 0.076;        // V/(rad/s), nominal
  double gyro_sensitivity_spread = 0.02;  // relative, uniform ±
  double gyro_offset_v = 2.5;             // V
  double gyro_offset_spread_v = 0.05;     // V, uniform ±
  double gyro_misalignment_min_deg = 0.3;
  double gyro_misalignment_max_deg = 1.0;

  // ---- Rigs (SPEC §4.2, §5.3). {0}: z up; the first axis of MP and DP is the x axis
  // of {0} at height rig_axis_height_mm.
  double rig_axis_height_mm = 1500.0;  // height of the MP / DP first axis, mm
  double mp_length_mm = 700.0;         // MP axis → {H} origin (straight below), mm
  double mp_zero_deg = -2.0;           // MP encoder zero offset, deg
  double dp_arm_mm = 600.0;            // DP first axis → point of the second axis, mm
  double dp_drop_mm = 100.0;           // second-axis point → level of {H} origin, mm
  double dp_slider_mm = 80.0;          // {H} origin off the second axis (along x), mm
  double dp_zero1_deg = 3.2;           // DP encoder zero offsets, deg (non-zero on
  double dp_zero2_deg = -1.7;          //   purpose: the rig YAML must carry them)

  // ---- Sample rates, Hz.
  double so_rate_hz = 200.0;  // so_reference, so_wand, so_motion
  // DAQ rate of the SO trials' sensors when they are written as C3D (CampaignOptions::
  // so_format): analog channels at this rate, markers at so_rate_hz; an integer
  // multiple of so_rate_hz (C3D stores whole analog samples per point frame).
  double so_analog_rate_hz = 1000.0;
  double rig_rate_hz = 1000.0;  // mp, dp_*, rest

  // ---- Durations, s (multiplied by CampaignOptions::duration_scale, then floored at
  // the minimum stated in campaign.h so that every trial stays usable).
  double so_reference_s = 5.0;
  double so_wand_s = 4.0;
  double so_motion_s = 30.0;
  double mp_s = 10.0;
  double dp_dynamic_s = 16.0;
  double dp_verify_s = 10.0;
  double rest_s = 4.0;
  // The rest trial's true attitude off the one its manifest entry states
  // (gravity_in_helmet [0, 0, −1], upright): the helmet is turned by rest_tilt_deg about
  // rest_tilt_axis (a direction in {H}, normalised; must not be parallel to z of {H},
  // about which a turn leaves gravity in {H} unchanged). 0 (default): upright, as
  // stated. For the attitude check of rest trials (health/rest_attitude.h).
  double rest_tilt_deg = 0.0;
  Eigen::Vector3d rest_tilt_axis = Eigen::Vector3d::UnitX();
  double dp_static_hold_s = 1.0;  // each attitude held this long (scaled)
  double dp_static_move_s = 0.8;  // smooth move between attitudes (NOT scaled)

  // ---- Motions.
  double tip_mm = 100.0;  // WAND_2 → tip distance as stated, mm
  // 1-σ of the stated tip_mm, mm: each session's wand truly measures tip_mm + N(0,
  // tip_std_mm²) (one draw per session, its own stream of the campaign seed; truth.json
  // provenance "wand_tip_mm"), and the session's so_wand entries state tip_mm and
  // tip_std_mm. 0.5 = core/session.h kDefaultTipStdMm, the documented default.
  double tip_std_mm = 0.5;
  double wand_length_mm = 250.0;    // WAND_1 → WAND_2, mm
  double wand_cone_deg = 25.0;      // half-angle of the wand's pivoting cone about the
                                    //   site's outward normal, deg
  double wand_precession_hz = 0.4;  // turns of the wand about the normal per second
  double so_motion_yaw_rate_deg_s = 27.0;  // so_motion: spin about {H} z, deg/s
  double so_motion_sway_mm = 2.0;          // so_motion: hand sway of the origin, mm
  double mp_amplitude_deg = 35.0;          // driven MP: θ = A sin(2π f t), faded in/out
  double mp_frequency_hz = 0.9;            //   (≠ sqrt(g₀/L)/2π ≈ 0.60 Hz)
  double mp_free_swing_amplitude_deg = 30.0;  // free swing (CampaignOptions::
                                              //   mp_free_swing), released from rest
  // The mountings of the two MP trials, mp_x then mp_y (the names are kept whatever
  // the mountings): default upright, and rotated 90° about the vertical (R_mount =
  // Rz(90°)), i.e. swings about x and about y of {H}.
  MpMount mp_x_mount;
  MpMount mp_y_mount{90.0, 0.0, 0.0};
  std::vector<DpAttitude> dp_static_attitudes = DefaultDpAttitudes();
  std::pair<MultiSine, MultiSine> dp_dynamic = DpMotion(DpMotionPreset::kCalibration);
  std::pair<MultiSine, MultiSine> dp_verify = DpMotion(DpMotionPreset::kVerification);

  // Step h of the central-difference stencils that differentiate the true trajectories
  // (see sim/differentiation.h for the error bound), s.
  double diff_step_s = 1e-3;

  // ---- The multipos trial (issue 11, sim/multipos_trial.h; written only with
  // CampaignOptions::multipos_trial). The helmet rests on a table (exactly still), is
  // picked up and held by hand in multipos_attitudes random attitudes, each reached by
  // a smooth move. Rest and hold durations are scaled by duration_scale and floored
  // (campaign.h); moves are not scaled.
  double multipos_rate_hz = 100.0;  // Hz, a field unit's rate (the Xsens example's)
  int multipos_attitudes = 16;      // hand-placed attitudes after the rest period
  double multipos_rest_s = 6.0;     // first rest period, s (calibrate-static takes its
                                    //   noise from the first 2 s and needs ≥ 5 s)
  double multipos_hold_s = 4.0;     // each attitude held, s
  double multipos_move_s = 1.5;     // SmoothStep move between attitudes, s
  // Gravity directions in {H}: uniform on the sphere, consecutive ones at least
  // min_turn and at most max_turn apart (a hand turns the helmet by a clear angle, but
  // rarely flips it over in one move).
  double multipos_min_turn_deg = 45.0;
  double multipos_max_turn_deg = 150.0;
  double multipos_yaw_deg = 30.0;  // each move also turns about the vertical, U(±), deg
  double multipos_translation_mm = 30.0;  // hold positions: U(±) per coordinate, mm
  // A hand's slight sway during the holds (and moves; not during the rest on the
  // table): the origin by at most sway_mm, the attitude by at most sway_deg about a
  // fixed axis, at 0.19–0.41 Hz. The defaults move gravity in {H} by 5 mm/s² and the
  // origin by ≤ 2 mm/s², ≪ the 200 mm/s² accelerometer noise, so the holds are found by
  // the default HoldOptions (multipos/multipos_calibration.h).
  double multipos_sway_mm = 0.3;
  double multipos_sway_deg = 0.03;
};

// The σ of the rig lengths drawn by default (NoiseOptions::rig_point_std_mm,
// rig_mount_origin_std_mm), mm.
constexpr double kRigLengthStdMm = 0.05;

struct NoiseOptions {
  double acc_noise_v = 0.4e-3;   // accelerometer white noise, V rms
  double gyro_noise_v = 0.3e-3;  // gyro white noise, V rms
  int adc_bits = 16;             // ADC resolution, bits; 0 = no quantisation
  double adc_min_v = 0.0;        // ADC range, V: outputs clip at the rails
  double adc_max_v = 5.0;
  double marker_noise_mm = 0.4;          // per coordinate, mm rms
  int marker_gaps_per_trial = 2;         // occlusions per marker per SO trial
  int marker_gap_min_frames = 2;         // length of an occlusion, frames, uniform
  int marker_gap_max_frames = 15;        //   in [min, max]
  double encoder_resolution_deg = 0.01;  // encoder quantisation, deg; 0 = none
  // The rig descriptions' errors (issue 18; sim/campaign.h "Rig descriptions"): each
  // rig file states the nominal value and these 1-σ, the rig simulated differs from it
  // by N(0, σ²) per parameter (one draw per rig file and campaign), truth.json records
  // the true values. Small by default (each below the statistical σ it adds to) but not
  // zero, so that Monte Carlo sees every component; 0 = the description is exact.
  // The lengths (joint points, mount origin) are common to every channel's position (a
  // DP mount origin 0.13 mm off shifts all 20 positions by 0.13 mm): the calibrations
  // carry that as cross-channel modes (core/calibration.h CalibrationMode), which
  // `kinematics` and `impact` draw once for all channels (issue 18).
  double rig_axis_std_deg = 0.005;            // each tilt of each joint axis, deg
  double rig_point_std_mm = kRigLengthStdMm;  // each coordinate of each joint point
  double rig_zero_std_deg = 0.005;            // each encoder zero, deg
  double rig_mount_rotation_std_deg = 0.005;  // about each axis of the last link, deg
  double rig_mount_origin_std_mm = kRigLengthStdMm;  // each coordinate of the origin, mm
  double gravity_std_mm_s2 = 0.5;  // g₀: one true value for the campaign, mm/s²
  // The DAQ clock: every trial but the impacts is sampled at rate (1 + ε), ε ~ N(0,
  // σ²) once per campaign, while its `t` column states the nominal rate; the session
  // files state the σ (sample_rate_std_ppm), ppm.
  double sample_rate_std_ppm = 2.0;
  bool state_encoder_resolution = true;  // rig files state resolution_deg (when > 0)
  // Outliers (default off).
  double marker_outlier_fraction = 0.0;  // fraction of SO frames with one marker jumped
  double marker_outlier_mm = 30.0;       //   by this distance (random direction), mm
  double acc_spike_fraction = 0.0;       // fraction of accelerometer samples spiked
  double acc_spike_v = 0.5;              //   by ± this, V

  // Everything off: no noise, gaps, outliers or quantisation (clipping stays: it only
  // acts beyond the rails).
  static NoiseOptions NoiseFree();
  // ADC quantisation step, V (0 when adc_bits == 0).
  double AdcStepV() const;
};

// Standard gravity g_n = 9.80665 m/s² in mm/s²: the "g" of impact peaks (FMVSS 208 /
// SAE J211 report accelerations in g_n), distinct from the campaign's g₀ (gravity).
constexpr double kStandardGravityMmS2 = 9806.65;

// Impact trials (sim/impact.h): one contact pulse on the helmet of a free head. Every
// range is [min, max], drawn uniformly per trial; the defaults are the ranges.
struct ImpactOptions {
  double peak_g_min = 50.0;  // peak linear acceleration of the head's CG, g (g_n)
  double peak_g_max = 150.0;
  double peak_wdot_krad_s2_min = 2.0;  // peak angular acceleration, krad/s²
  double peak_wdot_krad_s2_max = 8.0;
  double duration_ms_min = 5.0;  // contact pulse duration, ms
  double duration_ms_max = 15.0;
  double pre_s = 0.02;       // contact onset time in the trial, s (the head at rest
                             //   before: a pre-trigger as impact DAQs record)
  double rate_hz = 20000.0;  // sample rate, Hz (SAE J211 CFC 1000 needs ≥ 10 kHz)
  double duration_s = 0.1;   // trial length, s: rate_hz·duration_s frames (2000)
  // The head (assumptions of a 50th-percentile adult head, Hybrid III-like: mass
  // ≈ 4.5 kg, moment of inertia ≈ 0.02 kg·m² about a horizontal axis through the CG,
  // i.e. radius of gyration sqrt(I/m) ≈ 67 mm; isotropic in this model).
  Eigen::Vector3d head_cg_mm = Eigen::Vector3d(5.0, 0.0, -15.0);  // CG in {H}, mm
  double radius_of_gyration_mm = 67.0;
  // Contact points on a sphere of this radius about the CG (the outer helmet shell:
  // the default sites sit 100–120 mm from the {H} origin), at elevations (angle above
  // the CG's horizontal plane of {H}) in [min, max] deg, any azimuth.
  double shell_radius_mm = 140.0;
  double contact_elevation_min_deg = -10.0;
  double contact_elevation_max_deg = 70.0;
  // Head orientation before the impact: upright, yaw uniform in [0, 360) deg, pitch
  // and roll uniform in ± this, deg; the CG at start_position_mm in {0}.
  double tilt_max_deg = 15.0;
  Eigen::Vector3d start_position_mm = Eigen::Vector3d(0.0, 0.0, 1200.0);
  // Range rule (sim/impact.h DrawImpactWithinRange): a draw that would take a channel
  // beyond the ADC rails minus a margin is redrawn, up to max_redraws times, then the
  // last draw is scaled down.
  int max_redraws = 50;
  // Step of the differentiation stencils for impact trials, s: 1e-3 (the campaign's)
  // would span a 5 ms pulse; 5e-6 bounds the truncation at the pulse's kinks by
  // ≈ 30 mm/s² (150 g over 5 ms: jump of the position's 4th derivative 1.2e12 mm/s⁴
  // × h²; measured ≤ 4 mm/s² at the elements, 0.03 at the origin, tests/sim) and the
  // rounding by ≈ 0.1 mm/s² (5.3 ε·2500 mm / h²), both ≪ the sensors' noise (≥ 200
  // mm/s²).
  double diff_step_s = 5e-6;

  Status Check() const;
  nlohmann::ordered_json ToJson() const;
};

// How the SO trials (so_reference, so_wand, so_motion) are written.
enum class SoTrialFormat {
  kCsv,          // SPEC CSV, everything at so_rate_hz (the default campaign)
  kC3d,          // C3D as a motion-capture system writes them (sim/motion_capture.h)
  kC3dTableCsv,  // the very tables of kC3d as CSV: the same data, to compare formats
};

struct CampaignOptions {
  TruthOptions truth;
  NoiseOptions noise;
  uint64_t seed = 1;             // seed of every random draw of the campaign
  int sessions = 1;              // sessions (days); 1 at DIR/, k ≥ 2 at DIR/session_k/
  double offset_drift_v = 0.02;  // rms random-walk step of every offset per session, V
  bool mp_free_swing = false;    // MP trials swing freely at sqrt(g₀/L)/2π (the
                                 //   ill-conditioned case) instead of being driven
  double duration_scale = 1.0;   // multiplies every trial duration (tests: ≪ 1)
  // Sessions (1-based numbers, each in [1, sessions], no repeats) whose mp and
  // so_motion trials hold the accelerometer columns only, no gyro_* (SPEC §5.1: "a
  // trial holds only the columns its rig produced"; many labs record the single
  // pendulum and motion capture without the gyros). Every other trial with sensors, and
  // every trial of the other sessions, has both. Empty (default): gyros everywhere.
  std::vector<int> accelerometer_only_sessions;
  // True when session s (0-based) is one of accelerometer_only_sessions.
  bool AccelerometerOnly(int session) const;
  // Sessions that record other trials (issue 22, the plans' session_trials):
  // session_trials[s] (0-based session s), when set, replaces `truth` for the TRIALS of
  // that session only — durations, rates, the SO tumble, the wand's cone and
  // precession, the MP's drive, the DP static attitudes, hold and move, the DP motions,
  // the rest's tilt. Everything else of it is ignored: the helmet, the rigs (and so the
  // MP mountings, which the shared rig files state: Check refuses a session's mountings
  // that differ), the wand's tip and the multipos trial are `truth`'s. Empty or unset
  // (default): every session records `truth`'s trials.
  std::vector<std::optional<TruthOptions>> session_trials;
  // The TruthOptions of session s's trials (0-based): session_trials[s] or `truth`.
  const TruthOptions& SessionTruth(int session) const;
  SoTrialFormat so_format = SoTrialFormat::kCsv;  // `simulate --c3d`: kC3d
  // Writes a multipos trial (multipos.csv, kind multipos, unit V) at the end of every
  // session (`simulate --multipos`). Off by default: the default campaign is unchanged.
  bool multipos_trial = false;
  // One channel's sensitivity changed by `fraction` (0.01 = +1 %) from the helmet's
  // drawn value, in every trial and in truth.json (`simulate --sensitivity_change`):
  // a drifted sensor for the drift verdict of calibrate-static. Empty channel: none.
  struct SensitivityChange {
    std::string channel;  // acc_k or gyro_k
    double fraction = 0.0;
  };
  SensitivityChange sensitivity_change;
  // Impact trials impact_1.csv … impact_N.csv in session 1 (sim/impact.h), each with
  // impact_k_truth.csv, and impacts_truth.json; 0 (default): none, and every other
  // file is byte-identical to a campaign without this field.
  int impact_trials = 0;
  // The descriptions exact (issue 22, `shct plan`'s prediction of the linear commands):
  // the rigs simulated are the rig files' nominal ones, g₀ the nominal truth.gravity,
  // the DAQ clock exact, the wand tip truth.tip_mm and the elements at their site
  // centres, while the files still state their σ (NoiseOptions rig_*,
  // gravity_std_mm_s2, sample_rate_std_ppm, tip_std_mm, and the helmet file's
  // element_location_tolerance_mm = truth.element_offset_mm),
  // so the commands' budgets see the stated σ and no error is drawn. false (default):
  // drawn, as always (and the random streams are unchanged either way).
  bool exact_descriptions = false;
  ImpactOptions impact;
  // Channel faults injected into the selected trials (sim/faults.h, `simulate
  // --fault`), recorded in truth.json's provenance "faults" and in impacts_truth.json;
  // empty (default): none, and every file is byte-identical to a campaign without this
  // field. Check() checks each one's fields; the channels and times are checked against
  // the helmet and the trials by Campaign::Create.
  std::vector<ChannelFault> faults;

  Status Check() const;
  // The options as JSON (provenance of truth.json); impact_trials and impact only when
  // impact_trials > 0.
  nlohmann::ordered_json ToJson() const;

  // The default campaign with an impact-grade helmet (same geometry): accelerometers
  // 2.5 mV/g (±1000 g about the 2.5 V offset on the 0–5 V ADC), gyros 0.01 V/(rad/s)
  // (±250 rad/s), and their noise (see options.cc for the assumptions). Its impacts
  // reach the full ranges of ImpactOptions without clipping.
  static CampaignOptions ImpactHelmet();
};

}  // namespace shct::sim
