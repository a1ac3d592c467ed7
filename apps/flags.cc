// Every flag of `shct`, defined once (see apps/command.h). Units are in the names or
// the help text; defaults are stated by gflags in `--help`.

#include "apps/flags.h"

// Common
DEFINE_string(session, "", "session manifest (YAML, SPEC §5.7)");
DEFINE_string(out, "", "output file or folder (written atomically)");
DEFINE_bool(quiet, false, "no progress or chatter on stderr (errors are still printed)");

// inspect
DEFINE_string(trial, "", "a single trial file (.csv or .mat) to validate and describe");
DEFINE_string(helmet, "", "helmet description (YAML, SPEC §5.2), optional with --trial");
DEFINE_string(rig, "", "rig description (YAML, SPEC §5.3), optional with --trial");

// simulate / demo
DEFINE_uint64(seed, 1, "random seed of the simulated campaign (same seed, same files)");
DEFINE_int32(sessions, 1, "number of calibration sessions (days) with drifted offsets");
DEFINE_double(duration_scale, 1.0,
              "multiplies the duration of every simulated trial (0 < x ≤ 10)");
DEFINE_bool(mp_free_swing, false,
            "swing the single pendulum freely at the helmet's own simple-pendulum "
            "frequency (almost no tangential specific force: the ill-conditioned case)");
DEFINE_double(acc_noise_mv, 0.4, "accelerometer noise, mV rms");
DEFINE_double(gyro_noise_mv, 0.3, "gyroscope noise, mV rms");
DEFINE_double(marker_noise_mm, 0.4, "marker noise, mm rms per coordinate");
DEFINE_double(encoder_resolution_deg, 0.01, "encoder quantisation step, degrees");
DEFINE_int32(adc_bits, 16, "ADC resolution over 0–5 V, bits (0 = no quantisation)");
DEFINE_double(marker_outlier_fraction, 0.0,
              "fraction of SO marker frames with one marker jumped by tens of mm");
DEFINE_double(acc_spike_fraction, 0.0, "fraction of accelerometer samples spiked");
DEFINE_double(offset_drift_v, 0.02, "rms drift of the offsets between sessions, V");
