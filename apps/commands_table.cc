// The subcommands of `shct` (SPEC §6) and the flags each accepts.

#include "apps/command.h"

namespace shct::apps {

int RunInspect();
int RunSimulate();
int RunCalibrateSo();
int RunCalibrateMp();
int RunCalibrateDp();
int RunCalibrateGyro();
int RunCalibrateStatic();
int RunSaveCluster();
int RunKinematics();
int RunDpReference();
int RunVerify();
int RunRefine();
int RunReport();
int RunDemo();
int RunConvert();
int RunImpact();
int RunPlan();

namespace {

// What the rig commands' std is (issue 18; docs/data-contract.md §5, §6, §7).
#define SHCT_RIG_BUDGET_HELP                                                          \
  " The std written is the uncertainty budget: the regression's own plus the rig "    \
  "description's components, each channel's in provenance uncertainty_budget. They "  \
  "come from the rig files' optional 1-sigma (joints: axis_std_deg, point_std_mm, "   \
  "zero_std_deg, resolution_deg; mount: rotation_std_deg, origin_std_mm; "            \
  "gravity_std_mm_s2) and the session's sample_rate_std_ppm; absent = exact as "      \
  "described, the encoder resolution then read from the trial (its smallest step). "  \
  "Each stated parameter is also written as a cross-channel mode (covariance.modes: " \
  "every channel's change for a 1-sigma move), drawn once for all channels by "       \
  "kinematics and impact."

// The calibration procedures (seed scripts I–V) and the field check.
std::vector<Command> CalibrationCommands() {
  return {
      {"calibrate-so",
       "I: positions (wand) + sensitivity, axis, offset from SO",
       "shct calibrate-so --session=S.yaml --out=A_so.json\n\n"
       "Site positions from the so_wand trials (helmet pose from the markers by an "
       "optimal rigid fit, wand tip mapped into {H}, averaged) and per-channel "
       "sensitivity, axis and offset from the quasi-static so_motion trial. Each "
       "std.position_mm is the root sum of squares of its uncertainty budget "
       "(provenance uncertainty_budget, mm per coordinate): statistical (the tip "
       "frames' mean), element_location (helmet.yaml element_location_tolerance_mm, "
       "default 2 mm per axis when absent), tip_length (the so_wand entry's "
       "tip_std_mm, default 0.5 mm, along the mean wand direction) and marker_model "
       "(the so_reference marker model, common to every frame).",
       {"session", "out", "max_fit_rms_mm", "max_time_jitter", "exclude_channels",
        "quiet"},
       RunCalibrateSo,
       true},
      {"calibrate-mp",
       "II: sensitivity, axis, offset from the single pendulum",
       "shct calibrate-mp --session=S.yaml --positions=A_so.json --out=A_mp.json\n\n"
       "Regresses each accelerometer on the specific force at its position (positions "
       "from --positions) over both mp trials (the two mountings). The positions' "
       "std.position_mm is propagated into S, n, O (C += G C_r G^T, C_r diagonal): "
       "provenance uncertainty_budget gives each channel's statistical and "
       "so_positions components; a position without std is warned about and not "
       "propagated." SHCT_RIG_BUDGET_HELP,
       {"session", "positions", "out", "encoder_cutoff_hz", "encoder_filter_order",
        "max_time_jitter", "exclude_channels", "quiet"},
       RunCalibrateMp,
       true},
      {"calibrate-dp",
       "III: sensitivity, axis (static) + positions, offset (dynamic) on DP",
       "shct calibrate-dp --session=S.yaml --out=A_dp.json\n\n"
       "Sensitivity and axis from the frames at rest of the dp_static trial, then "
       "positions and offsets from the dp_dynamic trial (seed eq. "
       "15). Each channel's covariance of S, axis and position (covariance.channels: "
       "the positions are fitted at the static S n, so their errors are correlated) "
       "is what kinematics and impact draw it from." SHCT_RIG_BUDGET_HELP,
       {"session", "out", "encoder_cutoff_hz", "encoder_filter_order", "max_time_jitter",
        "exclude_channels", "quiet"},
       RunCalibrateDp,
       true},
      {"calibrate-gyro",
       "IV: gyro sensitivity, axis, offset from the DP dynamic trial",
       "shct calibrate-gyro --session=S.yaml --out=G.json\n\n"
       "Per gyro, S n and O by least squares of the raw voltages on the DP's angular "
       "velocity in {H} from the encoders. That rate is differentiated with a known, "
       "flat response (a 6th-order 15 Hz zero-phase low-pass, then the 5-point "
       "difference: < 5e-9 of gain lost up to 3 Hz), not with --encoder_cutoff_hz / "
       "--encoder_filter_order, which set the trials' kinematics filter and the edges "
       "trimmed." SHCT_RIG_BUDGET_HELP,
       {"session", "out", "encoder_cutoff_hz", "encoder_filter_order", "max_time_jitter",
        "exclude_channels", "quiet"},
       RunCalibrateGyro,
       true},
      {"calibrate-static",
       "field check without a rig: multi-position calibration from gravity and rotation",
       "shct calibrate-static --session=S.yaml --out=C.json [--reference=C0.json]\n\n"
       "The session's `multipos` trial: a rest period, then the helmet held by hand in a "
       "dozen or more static attitudes. Holds are detected, every accelerometer's "
       "sensitivity, axis and offset fitted to gravity (|g| = the session's "
       "gravity_mm_s2), every gyro's to the rotations between the holds. --reference "
       "fixes the frame by the best rotation onto its axes and prints the drift of every "
       "channel in units of the combined sigma.",
       {"session", "out", "reference", "max_time_jitter", "exclude_channels",
        "drift_sigmas", "quiet"},
       RunCalibrateStatic,
       true},
      {"save-cluster",
       "V: merge accelerometer cluster A and gyro cluster G",
       "shct save-cluster --accel=A_dp.json --gyro=G.json --out=helmet.json "
       "[--mat=helmet.mat]\n\n"
       "--mat also writes structs A (S, Svers, Smod, pacc1, O) and G (S, Svers, Smod, "
       "O) for the original MATLAB scripts. The cross-channel modes of A and G "
       "(covariance.modes) are merged by name: one rig parameter that moved both is one "
       "mode. Each channel's covariance block (covariance.channels, e.g. calibrate-dp's) "
       "is copied from its cluster.",
       {"accel", "gyro", "out", "mat", "exclude_channels", "quiet"},
       RunSaveCluster},
  };
}

// Kinematics and what is computed from it (seed scripts VI–VIII, impacts).
std::vector<Command> KinematicsCommands() {
  return {
      {"kinematics",
       "VI: calibration + rest + trial → ω̇, a₀ − g, ω in {H}",
       "shct kinematics --calibration=helmet.json --rest=REST.csv --trial=T.csv "
       "--out=K.csv\n\n"
       "Offsets are re-measured from the rest trial; the trial is streamed (memory "
       "does not grow with its length; a .mat trial too when its columns are "
       "uncompressed doubles, else it is read whole). Output columns t, wdot_* (rad/s²), "
       "a_* "
       "(mm/s²), w_* (rad/s).\n\n"
       "The rest trial is refused if it is shorter than 100 frames (the offsets' "
       "standard error σ/√N must be ≤ 0.1 σ) or moves (a channel's std about its mean "
       "above --rest_max_noise_ratio times its frame-to-frame noise), or if it is not "
       "in its stated attitude: the accelerometers' rest voltages, with the "
       "calibration's S, n and offsets, give the direction of gravity in {H} (2 "
       "angles fitted over the channels, weighted by the offsets' day-to-day drift "
       "--rest_offset_tolerance_mm_s2, default 500 mm/s², or the spread of the "
       "calibration's sessions' offsets); a tilt from --rest_gravity_in_helmet beyond "
       "that drift (χ²₂ above −2 ln --rest_attitude_false_alarm) is refused naming "
       "the angle and axis; the smallest tilt it can detect (≈ 5° at the default "
       "drift with the 20-channel helmet) is printed with the fitted tilt and the result "
       "(stdout), "
       "and channels that disagree on one attitude are warned about. "
       "--exclude_channels runs on the remaining channels if they still determine the "
       "kinematics (rank 12 of M = [K Nᵀ], 3 non-coplanar gyros; refused with the "
       "reason otherwise) and prints on stderr the predicted per-frame noise of ω̇, "
       "a₀ − g and ω with all channels and without the excluded ones.\n\n"
       "--method=ml: the gyro-aided maximum-likelihood estimator (at the Cramér–Rao "
       "bound; default pinv, the seed's). --sigma appends sigma_wdot_x … sigma_w_z: "
       "per frame the marginal √(noise² + calibration²); the calibration part is "
       "common to all frames of the trial, so it does not average over frames. "
       "--point_mm=x,y,z moves a_* to that point of {H}. The trial is read on one "
       "thread while the others check, estimate and format it (--threads, default one "
       "per core); the output does not depend on their number.\n\n"
       "Consistency (kinematics/consistency.h): every frame's χ² of the accelerometer "
       "fit (noise from the rest trial, plus the calibration's uncertainty at the "
       "frame's kinematics; N − 12 dof for pinv, N − 6 for ml) is the last column, "
       "consistency_chi2; windows of --consistency_window_frames are tested at a "
       "false-alarm "
       "rate of --consistency_false_alarm per trial, and an inconsistent trial's fault "
       "is isolated (gain, offset, stuck, dead, swap, noise: channels and span). The "
       "verdict goes to stderr and is the output's first line ('# kinematics: "
       "consistency: ...'); --on_inconsistent=warn|refuse|exclude says what an "
       "inconsistent trial does.",
       {"calibration", "rest", "rest_gravity_in_helmet", "trial", "out",
        "max_time_jitter", "exclude_channels", "rest_max_noise_ratio",
        "rest_offset_tolerance_mm_s2", "rest_attitude_false_alarm", "method", "sigma",
        "point_mm", "threads", "on_inconsistent", "consistency_false_alarm",
        "consistency_window_frames", "quiet"},
       RunKinematics,
       true},
      {"impact",
       "HIC15/36, peaks, dwell, BrIC of impact trials, with their σ",
       "shct impact --calibration=C.json --rest=REST.csv --trial=T1.csv[,T2.csv,...] "
       "--out=impacts.csv\n"
       "shct impact --kinematics=K1.csv[,K2.csv,...] --out=impacts.csv\n\n"
       "Per trial: the kinematics (from the voltages with the calibration and the rest "
       "trial's offsets, in memory, as `kinematics`; or read from kinematics CSVs), "
       "filtered per component by SAE J211-1 / ISO 6487 CFC filters (a₀ − g: "
       "--a_cfc, ω: --w_cfc, ω̇: --wdot_cfc), then HIC15 and HIC36 (FMVSS 208, |a| in "
       "g = 9.80665 m/s², the exact window, t1 and t2), peak |a| and its time, the "
       "FMVSS 218 cumulative times above 150 g and 200 g, peak |ω| and |ω̇| and per "
       "axis, BrIC (Takhounts 2013). One CSV row per trial in input order, units in the "
       "column names; each metric with a `_sigma` column when σ is available: "
       "with --calibration, Monte Carlo over --sigma_draws draws of the calibration "
       "covariance (once per trial) and the channels' noise (per frame); "
       "--kinematics σ files (kinematics --sigma): the calibration part "
       "(sigma_cal_*, corr_cal_*) drawn once per trial, the noise part "
       "(sigma_noise_*) per frame; a file with the nine total sigma_* only gets no σ "
       "and a warning (drawn independently between frames it would understate HIC's); "
       "otherwise no σ (sigma_source \"none\"). "
       "--method and --point_mm as for `kinematics`. Trials run on all cores "
       "(--threads).\n\n"
       "With --calibration every trial's consistency is checked as `kinematics` "
       "checks it (kinematics/consistency.h): the `consistency` column holds \"ok\" or "
       "the fault found (channel(s), kind, span), an inconsistent trial is a warning "
       "naming it, and --on_inconsistent=refuse writes nothing, exclude re-estimates "
       "that trial without the isolated channel(s). With --kinematics the "
       "`consistency` column repeats the verdict `kinematics` wrote in each file's "
       "first comment line (\"unknown\" for a file without it: written before the "
       "check, or by dp-reference), and an inconsistent file is a warning naming it.",
       {"calibration",
        "rest",
        "rest_gravity_in_helmet",
        "trial",
        "kinematics",
        "out",
        "method",
        "point_mm",
        "plots",
        "cfc_standard",
        "a_cfc",
        "w_cfc",
        "wdot_cfc",
        "bric_critical_rad_s",
        "sigma_draws",
        "threads",
        "max_time_jitter",
        "exclude_channels",
        "on_inconsistent",
        "consistency_false_alarm",
        "consistency_window_frames",
        "rest_max_noise_ratio",
        "rest_offset_tolerance_mm_s2",
        "rest_attitude_false_alarm",
        "quiet"},
       RunImpact,
       true},
      {"dp-reference",
       "VII: encoder-only reference kinematics of the helmet on the DP",
       "shct dp-reference --rig=dp.yaml --trial=T.csv --out=K.csv",
       {"rig", "trial", "out", "encoder_cutoff_hz", "encoder_filter_order",
        "max_time_jitter", "quiet"},
       RunDpReference,
       true},
      {"verify",
       "VIII: RMSE between helmet and reference kinematics",
       "shct verify --measured=K1.csv --reference=K2.csv --out=rmse.json\n\n"
       "Both series must be of the same trial (one time base: rate within 1e-6, start "
       "within half a sample, the same number of frames; else refused, naming both "
       "files). Both are low-passed by the same zero-phase filter, the edges trimmed, "
       "then the RMSE of the magnitudes (seed eq. 30–32) and per axis.",
       {"measured", "reference", "out", "verify_cutoff_hz", "verify_filter_order",
        "trim_s", "max_time_jitter", "quiet"},
       RunVerify},
  };
}

// The refinement, the report, the simulator and the tools around them.
std::vector<Command> ToolCommands() {
  return {
      {"refine",
       "joint robust refinement (Ceres) over sessions, with covariance",
       "shct refine --session=S1.yaml[,S2.yaml ...] [--init=helmet.json] "
       "--out=helmet.json\n\n"
       "One maximum-likelihood problem over every rest, SO, MP and DP trial of the "
       "sessions: positions, axes and sensitivities shared, offsets per session, "
       "residuals whitened by each channel's noise (from the rest trial), robust loss, "
       "every parameter's standard deviation from the covariance; the gyros' std of S "
       "and axis also holds the rig description's part (the rig files' and session's "
       "stated σ, as calibrate-gyro's budget, less the parameters refined), and the "
       "positions the rig lengths' part (as calibrate-dp's), listed in provenance "
       "\"uncertainty_budget\" and written as the covariance's cross-channel modes "
       "(covariance.modes: one error shared by every channel, which kinematics and "
       "impact draw once for all of them).\n\n"
       "Optionally (--refine_encoder_zeros, --refine_mount_rotation, "
       "--refine_mount_origin, --refine_dp_slider; off by default) the rig "
       "descriptions' encoder zeros and mounts are refined too, one block per rig file "
       "shared by all sessions, by re-linearising the encoder kinematics in 2-4 passes; "
       "their corrections and σ are in the provenance (\"rig_parameters\"). The "
       "helmet frame is fixed by the mounts, the cross and the rest attitude: a "
       "combination the trials cannot see (e.g. every mount rotated together with "
       "every axis, without SO trials) is reported UNOBSERVABLE and held. Ceres runs on "
       "all cores (--threads); the result does not depend on their number.",
       {"session", "init", "out", "loss", "loss_scale_sigma", "refine_encoder_zeros",
        "refine_mount_rotation", "refine_mount_origin", "refine_dp_slider",
        "rig_max_passes", "bin_frames", "max_time_jitter", "exclude_channels",
        "rest_max_noise_ratio", "rest_offset_tolerance_mm_s2",
        "rest_attitude_false_alarm", "threads", "quiet"},
       RunRefine,
       true},
      {"plan",
       "predicted σ of every parameter for a campaign plan, before recording",
       "shct plan --plan=P.yaml [--out=prediction.json]\n"
       "shct plan --plan=P.yaml --optimize=d|worst:<class>|kinematics [--budget_s=T] "
       "--out_plan=P2.yaml [--out=prediction.json]\n"
       "shct plan --write_default=plan.yaml\n\n"
       "Reads a campaign plan (docs/data-contract.md §15: the helmet's "
       "nominal geometry, the rigs and their range, the trials of every session with "
       "durations, rates and motions, the channel and encoder noise) and predicts the "
       "1-σ refine will report as its statistical part on data recorded to it: refine's "
       "own Jacobians at the nominal helmet along the plan's noise-free motions, "
       "weighted by the stated noise, inverted as refine's covariance (no noise drawn, "
       "nothing fitted). Prints a table (per channel S relative, axis deg, offset V, "
       "position mm; the worst channel and median of each class; the UNOBSERVABLE "
       "combinations the plan leaves, named; the ML kinematics σ at the plan's "
       "reference_motion) and with --out writes it as JSON (format "
       "shct-plan-prediction/1). --write_default writes the default campaign's plan "
       "(every key, the simulator's defaults) to edit. A motion beyond the rig's "
       "stated range is refused naming the trial.\n\n"
       "It also predicts the σ the LINEAR commands report on session 1 (calibrate-so, "
       "calibrate-mp with that SO's positions, calibrate-dp, calibrate-gyro): each run "
       "as it is on the plan's session simulated noise-free (nominal helmet, every "
       "description exact but its σ stated), its regressions' noise being the stated "
       "per-sample σ instead of their residuals'; per command and class the median and "
       "worst channel of the reported std (the budget's total) and the largest budget "
       "components' medians (table), and in the JSON under \"linear\" (per channel, "
       "and the full uncertainty_budget). Not in it: the SO positions' marker-noise "
       "parts (statistical, marker_model). --linear=false: refine's prediction alone "
       "(the linear part takes ~3 s on the default plan, refine's < 1 s).\n\n"
       "--optimize searches, at the same recording time per session (or --budget_s), "
       "the DP's dynamic amplitudes, the time given to each trial kind (rest, so_motion, "
       "mp, dp_static holds, dp_dynamic), the MP mountings (trials.mp.mountings: one "
       "trial's mounting exchanged for one of ten candidates, upright, diagonal, on its "
       "side, upside down; within the rig's mp_mount_max_tilt_deg) and exchanges of DP "
       "static attitudes, each candidate judged by its full prediction (at most 32), "
       "and writes the optimised plan (--out_plan), its prediction (--out) and the gain "
       "per class over the input plan (worst channel's σ, input / optimised). The SO "
       "wand poses are not searched: refine does not use the wand trials, so they do "
       "not change the predicted σ. --optimize predicts refine's σ only (no linear "
       "part).",
       {"plan", "out", "write_default", "null_tolerance", "optimize", "budget_s",
        "out_plan", "linear", "threads", "quiet"},
       RunPlan},
      {"report",
       "a self-contained offline HTML report of a calibration and its verification",
       "shct report --session=S.yaml[,S2.yaml ...] --calibration=helmet.json "
       "[--measured=K_helmet.csv --reference=K_reference.csv] [--nominal=N.json] "
       "[--plan=prediction.json] --out=report.html\n\n"
       "One HTML file that opens offline in any browser (uPlot and the data inlined, no "
       "network request): summary (helmet, sessions, trials, method, residual RMS, "
       "verification RMSE, warnings), every channel's S, axis, offset and position with "
       "their σ, per-trial residuals over time (min/max envelopes, zoomable) and their "
       "histograms, and — with --measured and --reference (as `shct verify`) — helmet "
       "vs reference kinematics and their error. Axis angles are from --nominal's axes, "
       "else from the nearest axis of {H}. With --plan=prediction.json (what `shct plan "
       "--out` wrote for the plan the session was recorded to), a section compares the "
       "predicted σ with the obtained (the calibration's uncertainty_budget "
       "\"statistical\" component, else its std), per channel and class.",
       {"session", "calibration", "measured", "reference", "nominal", "plan", "out",
        "verify_cutoff_hz", "verify_filter_order", "trim_s", "report_buckets",
        "max_time_jitter", "exclude_channels", "rest_max_noise_ratio",
        "rest_offset_tolerance_mm_s2", "rest_attitude_false_alarm", "quiet"},
       RunReport,
       true},
      {"simulate",
       "a complete synthetic calibration campaign in the data contract",
       "shct simulate --out=DIR [--seed=N] [options]\n\n"
       "Writes helmet.yaml, the rigs, session.yaml, every trial, truth.json and "
       "dp_verify_truth.csv (with --multipos also multipos.csv, a field check for "
       "calibrate-static). Physically exact: sensor outputs come from "
       "differentiating each sensor's own world trajectory. With --impact_trials=N, "
       "also N head impacts (kind impact) in session 1 with their truth kinematics "
       "impact_k_truth.csv and impacts_truth.json (pulse, contact, axes, whether a draw "
       "was scaled to fit the ADC range). With --fault, channels of the chosen trials "
       "go wrong (gain, offset step, drift, extra noise, stuck, swapped), recorded in "
       "truth.json and impacts_truth.json.",
       {"out",
        "seed",
        "sessions",
        "duration_scale",
        "mp_free_swing",
        "acc_noise_mv",
        "gyro_noise_mv",
        "marker_noise_mm",
        "encoder_resolution_deg",
        "adc_bits",
        "marker_outlier_fraction",
        "acc_spike_fraction",
        "offset_drift_v",
        "rest_tilt_deg",
        "accelerometer_only_sessions",
        "c3d",
        "multipos",
        "helmet_seed",
        "sensitivity_change",
        "impact_trials",
        "impact_helmet",
        "fault",
        "quiet"},
       RunSimulate,
       true},
      {"inspect",
       "validate a session (or one trial) and describe its trials",
       "shct inspect --session=S.yaml | --trial=T.csv [--helmet=H.yaml] "
       "[--rig=R.yaml]\n\n"
       "Reads every trial without calibrating anything; exits non-zero listing every "
       "problem if anything is invalid.",
       {"session", "trial", "helmet", "rig", "max_time_jitter", "exclude_channels",
        "rest_max_noise_ratio", "quiet"},
       RunInspect,
       true},
      {"convert",
       "any trial (C3D, MATLAB .mat, CSV) as the SPEC CSV",
       "shct convert --trial=IN.(c3d|mat|csv) --out=OUT.csv\n\n"
       "Reads the trial with the reader of its format (chosen by content, else "
       "extension) and writes every column as SPEC §5.1 CSV. C3D: one table at the "
       "analog rate (markers LABEL_x/_y/_z in mm, exact at their frames, linearly "
       "interpolated between, gaps kept), analog channels under their labels in V (a "
       "non-voltage unit is carried unchanged and named in the header comments), t = 0 "
       "at the file's first frame.",
       {"trial", "out", "max_time_jitter", "quiet"},
       RunConvert,
       true},
      {"demo",
       "simulate + the whole pipeline, prints a comparison with the truth",
       "shct demo [--out=DIR] [--seed=N] [--c3d]\n\n"
       "Simulates the default campaign (into a temporary folder unless --out): two "
       "sessions, their trials half as long as --duration_scale says (together the "
       "frames of one full session), the second with accelerometer-only mp and "
       "so_motion trials (no gyro columns, as many labs record them); with --c3d the "
       "SO trials are C3D files. Runs SO, MP, DP, gyro, save-cluster, "
       "kinematics, dp-reference and verify on session 1, and prints each method's "
       "errors against the simulator's truth and the RMSE table, then the joint "
       "refinement over both sessions: linear vs refined errors with their σ; writes "
       "out/report.html (`shct report` of the refined calibration over both sessions, "
       "verified on dp_verify) and prints its path.",
       {"out", "seed", "duration_scale", "c3d", "quiet"},
       RunDemo,
       true},
  };
}

}  // namespace

const std::vector<Command>& Commands() {
  // In the order `shct help` lists them.
  static const std::vector<Command> kCommands = [] {
    std::vector<Command> all;
    for (std::vector<Command> (*group)() :
         {CalibrationCommands, KinematicsCommands, ToolCommands})
      for (Command& c : group()) all.push_back(std::move(c));
    return all;
  }();
  return kCommands;
}

}  // namespace shct::apps
