// Every flag of `shct`, defined once (see apps/command.h). Units are in the names or
// the help text; defaults are stated by gflags in `--help`.

#include "apps/flags.h"

#include "core/trial.h"

// Common
DEFINE_string(session, "", "session manifest (YAML, SPEC §5.7)");
DEFINE_string(out, "", "output file or folder (written atomically)");
DEFINE_bool(quiet, false, "no progress or chatter on stderr (errors are still printed)");
DEFINE_double(max_time_jitter,
              shct::kDefaultMaxTimeJitter,
              "largest deviation of a trial's timestamp from its uniform grid (fitted "
              "to t), as a fraction of the sampling interval: host-stamped jitter "
              "within it is read at the nominal rate, a repeat, reversal, gap or rate "
              "change beyond it is refused. At most 0.5 keeps every sample's index "
              "unambiguous (one lost sample is 1 interval off); inf accepts any "
              "sampling");
DEFINE_string(exclude_channels,
              "",
              "channels to leave out everywhere, comma-separated (e.g. acc_7,gyro_2): "
              "dropped from the helmet (session commands) or the calibration "
              "(save-cluster, kinematics, report), listed in the output's provenance "
              "\"excluded_channels\"; kinematics then needs rank 12 from the remaining "
              "accelerometers and 3 non-coplanar remaining gyros");
DEFINE_double(rest_max_noise_ratio,
              1.5,
              "rest trials: largest accepted ratio of a channel's std about its mean to "
              "its frame-to-frame noise std(Δv)/√2 (still: ≈ 1; white noise stays below "
              "max(this, 1/√(1 − 6/√N)) for N frames); a rest trial also needs ≥ 100 "
              "frames");
DEFINE_double(rest_offset_tolerance_mm_s2,
              500.0,
              "rest trials, attitude check (health/rest_attitude.h): the day-to-day "
              "spread of an accelerometer's offset, as the acceleration it reads, mm/s² "
              "(1σ of a day's offset about the calibration's); used when the "
              "calibration holds fewer than 2 sessions' offsets (else their spread is "
              "used). Default 500 ≈ 0.05 g, a typical zero drift. The rest's voltages "
              "are fitted with the calibration's S, n and offsets for the direction of "
              "gravity; a rest whose fitted attitude is off the stated one "
              "(--rest_gravity_in_helmet or the session's gravity_in_helmet) beyond "
              "this drift is refused, naming the angle; the summary line says the "
              "smallest tilt it can detect (≈ 5° at the default with 20 channels)");
DEFINE_double(rest_attitude_false_alarm,
              1e-4,
              "rest trials, attitude check: the probability that a rest in its stated "
              "attitude is refused (χ²₂ of the tilt above −2 ln α; default 1e-4: above "
              "18.4) and that a consistent fit of the channels is warned about");

// inspect
DEFINE_string(trial,
              "",
              "trial file (.csv, .mat or .c3d): the test trial (kinematics, "
              "dp-reference), a lone trial to validate (inspect) or to convert; impact: "
              "one or more, comma-separated");
DEFINE_string(helmet, "", "helmet description (YAML, SPEC §5.2), optional with --trial");
DEFINE_string(rig, "", "rig description (YAML, SPEC §5.3), optional with --trial");

// simulate / demo
DEFINE_uint64(seed, 1, "random seed of the simulated campaign (same seed, same files)");
DEFINE_int32(sessions, 1, "number of calibration sessions (days) with drifted offsets");
DEFINE_double(duration_scale,
              1.0,
              "multiplies the duration of every simulated trial (0 < x ≤ 10)");
DEFINE_bool(mp_free_swing,
            false,
            "swing the single pendulum freely at the helmet's own simple-pendulum "
            "frequency (almost no tangential specific force: the ill-conditioned case)");
DEFINE_double(acc_noise_mv, 0.4, "accelerometer noise, mV rms");
DEFINE_double(gyro_noise_mv, 0.3, "gyroscope noise, mV rms");
DEFINE_double(marker_noise_mm, 0.4, "marker noise, mm rms per coordinate");
DEFINE_double(encoder_resolution_deg, 0.01, "encoder quantisation step, degrees");
DEFINE_int32(adc_bits, 16, "ADC resolution over 0–5 V, bits (0 = no quantisation)");
DEFINE_double(marker_outlier_fraction,
              0.0,
              "fraction of SO marker frames with one marker jumped by tens of mm");
DEFINE_double(acc_spike_fraction, 0.0, "fraction of accelerometer samples spiked");
DEFINE_double(offset_drift_v, 0.02, "rms drift of the offsets between sessions, V");
DEFINE_double(rest_tilt_deg,
              0.0,
              "simulate: the rest trials' true attitude turned this many degrees about x "
              "of {H} from the upright one their manifest entries state (default 0: as "
              "stated); what the rest attitude check of kinematics, impact, refine "
              "--init and report refuses beyond its detectable tilt");
DEFINE_string(accelerometer_only_sessions,
              "",
              "comma-separated session numbers (1 = the first, at most --sessions) whose "
              "mp and so_motion trials hold accelerometer columns only, no gyro_* (as "
              "many labs record them); empty = gyro columns in every trial with sensors");
DEFINE_bool(c3d,
            false,
            "write the SO trials (so_reference, so_wand, so_motion) as C3D, as a "
            "motion-capture system does: markers at 200 Hz, the sensors' voltages as "
            "analog channels at 1000 Hz, Vicon-like labels (helmet:H1, Voltage.1) "
            "mapped in helmet.yaml");
DEFINE_bool(multipos,
            false,
            "also write a multipos trial (multipos.csv, last in every session.yaml): the "
            "helmet at rest 6 s, then held by hand in 16 random attitudes, 4 s each "
            "(both times --duration_scale, at least 5 s and 2.5 s), 1.5 s moves, 100 Hz "
            "(for calibrate-static)");
DEFINE_uint64(helmet_seed,
              0,
              "seed of the helmet's manufacturing spread (0 = --seed): the same helmet "
              "with other noise and motions under another --seed");
DEFINE_string(sensitivity_change,
              "",
              "CHANNEL:PERCENT, e.g. acc_5:1 — that channel's sensitivity changed by "
              "+1 % from the helmet's (in every trial and truth.json): a drifted sensor");
DEFINE_int32(impact_trials,
             0,
             "write this many head-impact trials impact_1.csv … (kind impact, 20 kHz, "
             "100 ms, a 50–150 g, 2–8 krad/s², 5–15 ms contact pulse each) in session 1, "
             "with impact_k_truth.csv and impacts_truth.json; draws that would clip the "
             "helmet's ADC range are redrawn (0 = none)");
DEFINE_string(fault,
              "",
              "inject a channel fault (repeatable; or several joined by ';'): "
              "[TRIALS:]CHANNELS:FAULT[@T], FAULT one of gain=K (the sensor's gain ×K "
              "about its offset), step=DV (offset step, V), drift=R (V/s), noise=K "
              "(extra white noise, K × the channel's σ), stuck (the ADC channel holds "
              "its code), swap (two channels' cables swapped); from T s into the trial "
              "(default 0: all of it); TRIALS a trial kind (dp_verify, rest, impact, "
              "...) or path without extension (impact_3, session_2/dp_verify), default "
              "dp_verify. E.g. acc_7:gain=1.05, acc_3,acc_4:swap, acc_7:stuck@5.0, "
              "rest:acc_2:step=0.01. Recorded in truth.json (provenance \"faults\") and "
              "impacts_truth.json; empty = none (docs/data-contract.md)");
DEFINE_bool(impact_helmet,
            false,
            "simulate an impact-grade helmet: accelerometers 2.5 mV/g (±1000 g), gyros "
            "0.01 V/(rad/s) (±250 rad/s), their noise 0.5 mV and 1 mV rms unless "
            "--acc_noise_mv / --gyro_noise_mv are given");

// calibrate-* / save-cluster / kinematics / dp-reference / verify
DEFINE_string(positions,
              "",
              "calibration JSON whose accelerometer positions are used (e.g. A_so.json)");
DEFINE_string(accel, "", "accelerometer cluster A (calibration JSON)");
DEFINE_string(gyro, "", "gyroscope cluster G (calibration JSON)");
DEFINE_string(mat, "", "also write a MATLAB file with structs A and G (optional)");
DEFINE_string(calibration, "", "helmet calibration (JSON, SPEC §5.4)");
DEFINE_string(rest,
              "",
              "rest trial: helmet still in a known attitude (offsets of the day)");
DEFINE_string(rest_gravity_in_helmet,
              "0,0,-1",
              "unit direction of gravity in {H} during the rest trial (upright: 0,0,-1)");
DEFINE_string(measured,
              "",
              "kinematics CSV of the helmet (from `kinematics`; `report` shows its "
              "consistency verdict, the file's first line)");
DEFINE_string(method,
              "pinv",
              "kinematics estimator (kinematics, impact): pinv (the seed's 12-unknown "
              "pseudo-inverse, eq. "
              "25-28) or ml (gyro-aided maximum likelihood: ω̇ and a₀ − g by weighted "
              "least squares given ω, ω from the gyros and the accelerometers' ω² "
              "information, each channel weighted by its noise σ from the rest trial; "
              "kinematics/kinematics_ml.h)");
DEFINE_string(
    on_inconsistent,
    "warn",
    "kinematics, impact (--calibration): what an inconsistent trial does "
    "(issue 19: the accelerometers' per-frame consistency χ² against their "
    "noise and the calibration's uncertainty, windows of "
    "--consistency_window_frames, a false-alarm rate of --consistency_false_alarm "
    "per trial; kinematics/consistency.h). warn (default): write the result "
    "as usual; the verdict (stderr when inconsistent, stdout when not), naming the "
    "channel(s), the kind of fault (gain, "
    "offset, stuck, dead, swap, noise) and its span, goes to stderr and into "
    "the output (kinematics: its first '# kinematics: consistency: ...' "
    "line; impact: the `consistency` column). refuse: write nothing and exit "
    "non-zero with one line naming the channel(s), kind and span. exclude: "
    "re-estimate without the isolated channel(s), exactly as "
    "--exclude_channels would, and say so in the verdict");
DEFINE_double(consistency_false_alarm,
              0.01,
              "kinematics, impact: the consistency check's false-alarm rate per trial "
              "(the probability that a clean trial is called inconsistent), in (0, "
              "0.5); default 0.01 = 1 %");
DEFINE_int32(consistency_window_frames,
             100,
             "kinematics, impact: the consistency check's window, frames (at least "
             "20); default 100 = 0.1 s at 1 kHz, 5 ms at 20 kHz: the resolution of the "
             "fault's span");
DEFINE_bool(sigma,
            false,
            "kinematics: append the per-frame 1-σ of every output (sigma_wdot_x ... "
            "sigma_w_z, the outputs' units): the marginal sqrt(noise² + calibration²), "
            "the noise part from the rest trial's channel noise, the calibration part "
            "from the calibration's covariance (or std) and the rest offsets' error. "
            "The calibration part is the same error in every frame of a trial (fully "
            "correlated): it does not average out over frames. The two parts follow "
            "apart: sigma_cal_* with corr_cal_* (its correlations between the axes of "
            "each output) and sigma_noise_*, for impact --kinematics "
            "(docs/data-contract.md §8); warnings about the σ also go into the file as "
            "'# ' comment lines before the header");
DEFINE_string(
    point_mm,
    "",
    "kinematics, impact: report a_* at this point of {H}, x,y,z in mm (e.g. the head's "
    "centre of gravity): a_p − g = (a₀ − g) + W p, W = F(ω̇) + F(ω)²; empty = "
    "the helmet origin");
DEFINE_string(reference,
              "",
              "verify: reference kinematics CSV (from `dp-reference`); calibrate-static: "
              "reference calibration JSON (frame and drift verdict)");
DEFINE_double(drift_sigmas,
              3.0,
              "calibrate-static --reference: a channel whose change of sensitivity, axis "
              "or offset exceeds this many combined sigma is flagged");
// These mirror the defaults of the procedures' options structs (rig/, so/, refine/...).
DEFINE_double(encoder_cutoff_hz,
              10.0,
              "cut-off of the zero-phase Butterworth low-pass applied before "
              "differentiating the encoder angles, Hz (0 = no filter)");
DEFINE_int32(encoder_filter_order, 4, "order of that Butterworth filter (per pass)");
DEFINE_double(
    max_fit_rms_mm,
    3.0,
    "SO: frames whose helmet-marker rigid fit has a larger rms are dropped, mm");
DEFINE_double(
    verify_cutoff_hz,
    5.0,
    "cut-off of the zero-phase low-pass applied to BOTH series before the RMSE, "
    "Hz (0 = compare unfiltered)");
DEFINE_int32(verify_filter_order, 4, "order of that Butterworth filter (per pass)");
DEFINE_double(trim_s, 0.5, "dropped at each end before the RMSE (filter edges), s");

// refine
DEFINE_string(init,
              "",
              "initial calibration (JSON); default: the linear DP + gyro calibration of "
              "the first session");
DEFINE_string(loss, "huber", "robust loss of the refinement: huber, cauchy or none");
DEFINE_double(loss_scale_sigma,
              3.0,
              "scale of the robust loss, in units of each channel's σ");
// refine: optional rig parameters (refine/rig_parameters.h), one block per rig file
// shared by all sessions; unobservable combinations are reported and held, never hidden.
DEFINE_bool(refine_encoder_zeros,
            false,
            "also refine every rig's encoder zero offsets zero_deg, deg (one per joint). "
            "Gauge: the last joint's zero (an MP's only one) is a rotation of the mount "
            "about that axis; with --refine_mount_rotation and --refine_mount_origin "
            "too it is unobservable (reported, held)");
DEFINE_bool(refine_mount_rotation,
            false,
            "also refine a small rotation of every rig's mount R_mount, deg (rotation "
            "vector about the last link's axes). Gauge: a common rotation of every mount "
            "and every sensor axis is fixed only by so_motion trials (and, in tilt, by "
            "the rest trials' gravity_in_helmet)");
DEFINE_bool(refine_mount_origin,
            false,
            "also refine every rig's mount origin o_mount, mm (last link). Gauge: a "
            "common translation of every mount origin and every accelerometer position "
            "is fixed only by so_motion trials");
DEFINE_bool(refine_dp_slider,
            false,
            "also refine the DP slider: the distance of the mount origin from the "
            "second axis, mm (along the perpendicular from that axis to the nominal "
            "origin); one component of --refine_mount_origin, so not with it");
DEFINE_int32(rig_max_passes,
             4,
             "with a --refine_* rig flag: re-linearisation passes at most (stops early "
             "once every rig update is below 1e-4 deg / 1e-3 mm or 1 % of its σ)");

// impact
DEFINE_string(kinematics,
              "",
              "impact: kinematics CSV file(s) (SPEC §5.5, from `kinematics`), "
              "comma-separated, instead of --calibration, --rest and --trial; σ from "
              "the split columns of `kinematics --sigma` when present: the calibration "
              "part (sigma_cal_*, corr_cal_*) drawn once per trial, common to its "
              "frames, the noise part (sigma_noise_*) per frame; the warnings the file "
              "carries are repeated. Without them (no σ, or an older file with the "
              "nine sigma_* only: a warning says so) no σ");
DEFINE_string(plots,
              "",
              "impact: also write one self-contained HTML page per trial into this "
              "folder: the filtered |a| (g), ω and ω̇ with their ±1σ bands, 50 ms "
              "before to 100 ms after the peak |a|");
DEFINE_string(cfc_standard,
              "sae",
              "impact: CFC filter constant, sae (SAE J211-1: ω_d = 2π·CFC·2.0775) or "
              "iso (ISO 6487: ·2.0833)");
DEFINE_double(a_cfc,
              1000,
              "impact: channel frequency class of the linear acceleration a₀ − g (HIC, "
              "peaks, dwell), Hz (SAE J211-1 head acceleration: 1000; 0 = no filter)");
DEFINE_double(w_cfc,
              60,
              "impact: CFC of the angular velocity ω (BrIC), Hz (Takhounts et al. 2013: "
              "60; 0 = no filter)");
DEFINE_double(wdot_cfc,
              180,
              "impact: CFC of the array's angular acceleration ω̇, Hz (no standard "
              "class; 180 keeps a 5 ms pulse's peak within 0.5 %; 0 = no filter)");
DEFINE_string(bric_critical_rad_s,
              "66.25,56.45,42.87",
              "impact: BrIC critical angular velocities about x,y,z of {H}, rad/s "
              "(Takhounts et al. 2013, mean of the CSDM- and MPS-based values)");
DEFINE_int32(sigma_draws,
             200,
             "impact: Monte Carlo draws per trial for the metrics' σ (fixed seed; the "
             "σ is itself uncertain by 1/√(2(n − 1)): 5 % at 200); 0 = no σ. With "
             "--calibration each draw takes the calibration's parameters once from "
             "their covariance (common to the trial's frames) and every frame's "
             "channel noise from the rest trial; with --kinematics a σ file's "
             "calibration part once per trial and its noise part per frame");
DEFINE_int32(threads,
             0,
             "impact: trials processed at once; refine and plan: Ceres' threads for the "
             "covariance's Jacobians (the solve runs on one); kinematics: every "
             "thread parses a CSV trial's blocks of rows (the first error of the "
             "file still named at its file:line:col), checks, estimates and formats "
             "them, written in order; 1 = all on one thread, row by row; 0 = one per "
             "core up to 4 (0 = one per core, "
             "std::thread::hardware_concurrency). The outputs do not depend on it");

// report
DEFINE_string(nominal,
              "",
              "report: calibration JSON whose axes are the nominal ones (the design, a "
              "previous calibration); default: the nearest axis ±x, ±y, ±z of {H}");
DEFINE_int32(report_buckets,
             2000,
             "report: min/max buckets per plotted series (2 points each); longer series "
             "are decimated keeping every bucket's extremes, shorter ones drawn raw");
DEFINE_int32(bin_frames,
             0,
             "refine: file frames averaged per residual (exact for the linear models; "
             "bins never straddle a gap); 0 = automatic per trial: the largest m with "
             "sample rate / m >= 20 x the cut-off of the trial's kinematics filter "
             "(5 at 1000 Hz and 10 Hz); 1 = no binning");

// plan
DEFINE_string(plan,
              "",
              "plan: the campaign plan (YAML, docs/data-contract.md §15); report: the "
              "prediction JSON `shct plan --out` wrote for the plan the session was "
              "recorded to (a section compares its σ with the obtained); no default");
DEFINE_string(write_default,
              "",
              "plan: write the default campaign's plan (every key at the simulator's "
              "default) to this file and stop; empty (default): do not");
DEFINE_double(
    null_tolerance,
    1e-6,
    "plan: a combination of a channel's parameters is UNOBSERVABLE when its "
    "eigenvalue in the column-scaled information is below this fraction of "
    "the largest (1e-6: known 1000x worse in σ than the best-determined "
    "combination, refine's threshold for naming weak directions); a combination "
    "whose σ exceeds 0.1 of the parameters' own scales (S its value, the axis "
    "1 rad, positions 100 mm, offsets 1 V) is UNOBSERVABLE too");
DEFINE_string(optimize,
              "",
              "plan: optimise the plan under its recording time (or --budget_s) by the "
              "criterion d (D-optimal, log det of the information), worst:<class> (the "
              "worst channel's σ of a class: acc_sensitivity_rel, acc_axis_deg, "
              "acc_position_mm, acc_offset_v, gyro_sensitivity_rel, gyro_axis_deg, "
              "gyro_offset_v) or kinematics (the ML kinematics σ at the plan's "
              "reference_motion); empty (default): predict only");
DEFINE_double(budget_s,
              0.0,
              "plan --optimize: recording time per session, s; 0 (default): the input "
              "plan's");
DEFINE_string(out_plan,
              "",
              "plan --optimize: write the optimised plan (a plan file `shct plan` reads) "
              "here; empty (default): not written");
DEFINE_bool(linear,
            true,
            "plan: also predict the σ the linear commands (calibrate-so, -mp, -dp, "
            "-gyro) report on session 1 (default true; ~3 s more on the default plan); "
            "--linear=false: refine's prediction alone (< 1 s). Not with --optimize");
