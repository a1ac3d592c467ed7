#pragma once
// Declarations of every flag of `shct` (definitions, help texts, units and defaults
// live in apps/flags.cc).

#include <gflags/gflags.h>

// Common
DECLARE_string(session);
DECLARE_string(out);
DECLARE_bool(quiet);
DECLARE_double(max_time_jitter);
DECLARE_string(exclude_channels);
DECLARE_double(rest_max_noise_ratio);
DECLARE_double(rest_offset_tolerance_mm_s2);
DECLARE_double(rest_attitude_false_alarm);
// inspect
DECLARE_string(trial);
DECLARE_string(helmet);
DECLARE_string(rig);
// simulate / demo
DECLARE_uint64(seed);
DECLARE_int32(sessions);
DECLARE_double(duration_scale);
DECLARE_bool(mp_free_swing);
DECLARE_double(acc_noise_mv);
DECLARE_double(gyro_noise_mv);
DECLARE_double(marker_noise_mm);
DECLARE_double(encoder_resolution_deg);
DECLARE_int32(adc_bits);
DECLARE_double(marker_outlier_fraction);
DECLARE_double(acc_spike_fraction);
DECLARE_double(offset_drift_v);
DECLARE_double(rest_tilt_deg);
DECLARE_string(accelerometer_only_sessions);
DECLARE_bool(c3d);
DECLARE_bool(multipos);
DECLARE_uint64(helmet_seed);
DECLARE_string(sensitivity_change);
DECLARE_int32(impact_trials);
DECLARE_bool(impact_helmet);
DECLARE_string(fault);
// calibrate-* / save-cluster / kinematics / dp-reference / verify
DECLARE_string(positions);
DECLARE_string(accel);
DECLARE_string(gyro);
DECLARE_string(mat);
DECLARE_string(calibration);
DECLARE_string(rest);
DECLARE_string(rest_gravity_in_helmet);
DECLARE_string(measured);
DECLARE_string(method);
DECLARE_bool(sigma);
DECLARE_string(on_inconsistent);
DECLARE_double(consistency_false_alarm);
DECLARE_int32(consistency_window_frames);
DECLARE_string(point_mm);
DECLARE_string(reference);
DECLARE_double(drift_sigmas);
DECLARE_double(encoder_cutoff_hz);
DECLARE_int32(encoder_filter_order);
DECLARE_double(max_fit_rms_mm);
DECLARE_double(verify_cutoff_hz);
DECLARE_int32(verify_filter_order);
DECLARE_double(trim_s);
// refine
DECLARE_string(init);
DECLARE_string(loss);
DECLARE_double(loss_scale_sigma);
DECLARE_bool(refine_encoder_zeros);
DECLARE_bool(refine_mount_rotation);
DECLARE_bool(refine_mount_origin);
DECLARE_bool(refine_dp_slider);
DECLARE_int32(rig_max_passes);
// impact
DECLARE_string(kinematics);
DECLARE_string(plots);
DECLARE_string(cfc_standard);
DECLARE_double(a_cfc);
DECLARE_double(w_cfc);
DECLARE_double(wdot_cfc);
DECLARE_string(bric_critical_rad_s);
DECLARE_int32(sigma_draws);
DECLARE_int32(threads);
// report
DECLARE_int32(report_buckets);
DECLARE_string(nominal);
DECLARE_int32(bin_frames);
// plan
DECLARE_string(plan);
DECLARE_string(write_default);
DECLARE_double(null_tolerance);
DECLARE_string(optimize);
DECLARE_double(budget_s);
DECLARE_string(out_plan);
DECLARE_bool(linear);
