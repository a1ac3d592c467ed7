#pragma once
// The campaign plan (issue 22; docs/data-contract.md §15 "Campaign plan"): what a lab
// decides before it records — the helmet's nominal geometry, the rigs and their stated
// range, the trials of every session with their durations, rates and motions, and the
// noise of the channels and encoders. `shct plan` predicts from it the σ every
// parameter will have (plan/plan_prediction.h).
//
// A plan is the simulator's campaign (sim/options.h CampaignOptions) as a lab writes
// it: every key maps onto one field there, and every key left out keeps the default
// campaign's value, so an empty plan ({format: shct-plan/1}) is the default campaign.
// The trials are those of the simulator's campaign (sim/campaign.h), recorded in every
// session (with `session_trials`, a session's own durations, motions and attitudes):
// rest, so_reference, so_wand (one per site), so_motion, mp_x and mp_y (the two
// mountings), dp_static, dp_dynamic, dp_verify.
//
// YAML (units in the key names; every key optional but `format`):
//   format: shct-plan/1
//   sessions: 1                  # days; offsets are per session
//   seed: 1                      # the random parts of the motions (the SO tumble, the
//                                #   wand's sway): the prediction is for this draw
//   duration_scale: 1            # multiplies every duration below (then floored)
//   helmet:
//     acc_sensitivity_v_per_mm_s2: 2.04e-6
//     acc_offset_v: 2.5
//     gyroscopes: 3              # 0..3, nominal axes x, y, z of {H}
//     gyro_sensitivity_v_per_rad_s: 0.076
//     gyro_offset_v: 2.5
//     sites:                     # the nominal geometry (default: the simulator's)
//       - {name: s1, centre_mm: [x, y, z], axes: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
//     markers:
//       - {name: H1, position_mm: [x, y, z]}
//   rigs:                        # sim/options.h TruthOptions "Rigs"
//     axis_height_mm: 1500
//     mp_length_mm: 700
//     mp_zero_deg: -2
//     dp_arm_mm: 600
//     dp_drop_mm: 100
//     dp_slider_mm: 80
//     dp_zero1_deg: 3.2
//     dp_zero2_deg: -1.7
//     range:                     # what the rigs can do (RigRange below)
//       mp_max_deg: 60
//       mp_mount_max_tilt_deg: 180  # {H} z off the vertical a mounting may put it
//       dp_axis1_max_deg: 120
//       dp_axis2_max_deg: 360
//       max_rate_deg_s: 360
//   noise:
//     acc_noise_v: 0.4e-3        # white, V rms per sample
//     gyro_noise_v: 0.3e-3
//     adc_bits: 16               # 0 = no quantisation
//     adc_min_v: 0
//     adc_max_v: 5
//     marker_noise_mm: 0.4
//     encoder_resolution_deg: 0.01
//   trials:
//     rig_rate_hz: 1000          # rest, mp, dp_*
//     so_rate_hz: 200            # so_reference, so_wand, so_motion
//     rest: {duration_s: 4}
//     so_reference: {duration_s: 5}
//     so_wand: {duration_s: 4, cone_deg: 25, precession_hz: 0.4}
//     so_motion: {duration_s: 30, yaw_rate_deg_s: 27, sway_mm: 2}
//     mp: {duration_s: 10, amplitude_deg: 35, frequency_hz: 0.9,   # each mounting
//          free_swing: false,
//          mountings: [{yaw_deg: 0, pitch_deg: 0, roll_deg: 0},     # mp_x
//                      {yaw_deg: 90, pitch_deg: 0, roll_deg: 0}]}   # mp_y
//       mountings: exactly two (the trials mp_x, mp_y), each R_mount = Rz(yaw) Ry(pitch)
//       Rx(roll) of the helmet on the link (sim/options.h MpMount); a key left out is
//       0; default (section left out): upright and Rz(90°), the swings about x and y
//       of {H}.
//     dp_static: {hold_s: 1, move_s: 0.8, attitudes: [[θ₁, θ₂], ...]}   # deg
//     dp_dynamic: {duration_s: 16, axis1: MOTION, axis2: MOTION}
//     dp_verify: {duration_s: 10, axis1: MOTION, axis2: MOTION}
//       MOTION: {offset_deg: 0, fade_s: 1.5,
//                components: [{amplitude_deg: 25, frequency_hz: 0.7, phase_rad: 0}]}
//   session_trials:              # sessions that record other trials (sessions >= 2)
//     - session: 2               # 2..sessions: session 1 records `trials`
//       trials: {mp: {duration_s: 20}, dp_static: {attitudes: [[0, 0], [90, 0]]}}
//       # the keys of `trials`; a key left out is the plan's `trials` value; the MP's
//       # mountings and free_swing cannot differ (the rig files are shared)
//   reference_motion:            # the kinematics σ is predicted at this frame
//     omega_rad_s: [0, 0, 0]
//     omegadot_rad_s2: [0, 0, 0]
//     a0_minus_g_mm_s2: [0, 0, 9806.65]
//     point_mm: [0, 0, 0]        # optional: the σ moved to this point of the head
// Durations are floored as the simulator floors them (sim/campaign.h).
//
// Errors (one line, "file:line:col: path: what was expected"): malformed YAML, a wrong
// type or value, an unknown trial kind, a motion beyond the rig's range
// (CheckPlanMotions: names the trial — "trial dp_dynamic (session 2)" for a session's
// own — and the plan's line).
//
// Example usage:
//   StatusOr<Plan> plan = ReadPlanYaml("plan.yaml");
//   SHCT_RETURN_IF_ERROR(WritePlanYaml(*plan, "copy.yaml"));

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>

#include "core/status.h"
#include "sim/options.h"

namespace shct::plan {

constexpr const char* kPlanFormat = "shct-plan/1";

// What the rigs can do (the plan's `rigs.range`): a planned motion beyond it is refused.
// Defaults: a pendulum swings below the horizontal (|θ| < 90°), the DP's first joint
// turns the helmet over within ±180°, the second all round (±360°); joint rates ≤ 360
// deg/s.
struct RigRange {
  double mp_max_deg = 89.0;  // |θ| of the MP, deg
  // The largest angle between {H} z and the vertical of a mounting (at θ = 0): how far
  // the MP's mount can tilt the helmet, deg. Default 180: any mounting (helmet on its
  // side or upside down).
  double mp_mount_max_tilt_deg = 180.0;
  double dp_axis1_max_deg = 180.0;  // |θ₁| of the DP, deg
  double dp_axis2_max_deg = 360.0;  // |θ₂| of the DP, deg
  double max_rate_deg_s = 360.0;    // |θ̇| of any joint, deg/s
};

// The frame at which the kinematics σ is predicted (the plan's `reference_motion`).
struct ReferenceMotion {
  Eigen::Vector3d omega_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d omegadot_rad_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d a0_minus_g_mm_s2 = Eigen::Vector3d(0.0, 0.0, kDefaultGravityMmS2);
  std::optional<Eigen::Vector3d> point_mm;
};

struct Plan {
  std::string path;  // the file it was read from ("" in memory)
  sim::CampaignOptions campaign;
  RigRange range;
  ReferenceMotion reference;
  // Where each trial's section was in the file ("plan.yaml:12:3"), for the messages of
  // CheckPlanMotions; empty for a section not in the file.
  std::map<std::string, std::string> locations;
};

// The default campaign's plan (sim/options.h defaults).
Plan DefaultPlan();

// Reads and checks (CampaignOptions::Check, CheckPlanMotions) a plan file.
StatusOr<Plan> ReadPlanYaml(const std::string& path);
// Parses a plan from text (`path` only names it in messages).
StatusOr<Plan> ParsePlanYaml(const std::string& text, const std::string& path);

// Every key of the format, so that ReadPlanYaml reads the same plan back. Atomic.
Status WritePlanYaml(const Plan& plan, const std::string& path);
std::string PlanYamlText(const Plan& plan);

// The planned motions against the rig's range (RigRange): "plan.yaml:30:5: trial
// dp_dynamic: axis 2 reaches 190 deg, beyond the rig's dp_axis2_max_deg 180"; a rate
// bound is the sum of the components' 2π f A.
Status CheckPlanMotions(const Plan& plan);

// The angle between {H} z and the vertical of an MP mounting at θ = 0, deg.
double MountTiltDeg(const sim::MpMount& m);

// Planned recording time of one session (0-based; default session 1, which records the
// plan's `trials`), s: every trial's duration as simulated (floors applied; dp_static:
// holds and moves).
double SessionRecordingSeconds(const Plan& plan, int session = 0);

}  // namespace shct::plan
