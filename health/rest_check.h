#pragma once
// Is a rest trial really at rest, and long enough? (issue 9: a moving "rest" gave 568×
// the a₀ − g error, a 5-frame one 3.9×, both accepted silently.) A rest trial gives the
// offsets of the day (SPEC §4 "Kinematics", eq. 27, 29: O = mean(V) − S nᵀ(−g)) and,
// in refine and report, each channel's noise σ (refine/refine.h "Whitening"); both
// assume the helmet still, so both commands and `kinematics --rest` check it first.
//
// Stationarity, per channel, over the trial's N frames (the spreads side by side in
// estimators/noise_statistics.h):
//   s   = std(v) about the mean (SpreadSigma): what the offset averages;
//   σ_d = std(Δv)/√2, Δv_t = v_{t+1} − v_t (DifferenceSpreadSigma): the sample-to-sample
//         spread. For white noise of σ, var(Δv) = 2σ², so σ_d ≈ σ; motion that is slow
//         next to the sample rate (a sway, a swing, a drift) hardly changes Δv, so σ_d
//         stays the noise while s grows with the motion. Both are plain (not robust):
//         a spike raises them alike, so the ratio below sees motion, not spikes;
//   r   = s / σ_n with σ_n = max(σ_d, q/2), q the smallest non-zero |Δv| (the ADC step
//         of a quantised channel): a channel that only toggles between two adjacent
//         codes has s ≤ q/2 whatever the pattern (e.g. one code for a while, then the
//         next: σ_d ≈ 0), so it is at rest (r ≤ 1), not "moving". For noise ≫ q the
//         floor is far below σ_d and changes nothing; for unquantised data q is tiny.
//         A channel that never varies (s = 0: noise-free or dead) has r = 0; nothing
//         divides by zero.
// Sampling distribution at rest: for white noise σ_d² ≈ s² (1 − ρ̂), ρ̂ the lag-1
// autocorrelation of the samples, so r² ≈ 1/(1 − ρ̂) with ρ̂ ~ N(0, 1/N). A trial is
// refused when any channel has
//   r > r_max(N) = max(max_noise_ratio, 1/√(1 − z/√N)),
// z = false_alarm_sigmas = 6 (a one-sided 1e-9 per channel: no false alarm over millions
// of channel-trials), and max_noise_ratio = 1.5 for real sensors whose noise is not
// quite white (a real IMU at rest gives 1.05–1.10: the first 48 s of
// shared/data/xsens/xsens_multipos.csv). So r_max = 1.58 at N = 100, 1.5 from N = 120
// on. A moving helmet gives r ≫ 10 (dp_verify given as the rest trial: hundreds).
// What can pass is motion of rms at most √(r_max² − 1) ≈ 1.1 σ on every channel.
//
// The noise σ of each channel given to the trial's consumers (noise_v: the ML
// kinematics' weights and σ, kinematics/kinematics_ml.h and kinematics/kinematics.h) is
// not σ_d but the one rest-noise estimator, RestNoiseSigma of
// estimators/noise_statistics.h: the robust std about the median (spikes cut at 5 σ₀ of
// the MAD), with the same q/2 floor. On a still trial both estimate the noise; that one
// with 1.5× less variance (2.2 % instead of 2.7 % at 1000 frames), and blind to spikes,
// which raise σ_d with s.
//
// Length: the offsets are means of N frames, standard error σ/√N for white noise (the
// stationarity test bounds how far from white the noise may be). It must be at most
// max_offset_se_fraction · σ: 0.1 → N ≥ 1/0.1² = 100 frames (0.1 s at 1 kHz).
//
// Example usage:
//   SHCT_RETURN_IF_ERROR(CheckRestTrial(rest, {"acc_1", ..., "gyro_3"},
//                                       RestCheckOptions()));

#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "health/rest_attitude.h"

namespace shct {

struct RestCheckOptions {
  // The offsets' standard error σ/√N may be at most this fraction of σ (sets the
  // minimum number of frames, MinFrames() = ⌈1/f²⌉).
  double max_offset_se_fraction = 0.1;
  // Largest accepted ratio r of a channel's std to its sample-to-sample noise σ_d
  // (header) for long trials; 1.5 leaves room for real, slightly coloured noise.
  double max_noise_ratio = 1.5;
  // White-noise margin of the ratio test, in standard deviations of ρ̂ (header).
  double false_alarm_sigmas = 6.0;
  // The attitude check against the calibration's offsets (health/rest_attitude.h),
  // where a calibration is at hand: kinematics, impact, refine with --init, report.
  // CheckRestTrial itself does not apply it (it has no calibration).
  RestAttitudeOptions attitude;

  Status Check() const;
  size_t MinFrames() const;
  // r_max(N) of the header.
  double MaxRatio(size_t frames) const;
};

// One channel's statistics over a rest trial (header), V.
struct RestChannelStats {
  std::string channel;
  double std_v = 0.0;         // s, about the mean
  double difference_v = 0.0;  // σ_n = max(σ_d, q/2), the ratio's denominator
  double ratio = 0.0;         // r = s / σ_n (0 when s = 0)
  double noise_v = 0.0;       // the channel's noise σ (RestNoiseSigma; header)
};

// The statistics of `channels` (every one a column of `rest`; an absent one is an error
// naming the trial and the column).
StatusOr<std::vector<RestChannelStats>> MeasureRestTrial(
    const Trial& rest, const std::vector<std::string>& channels);

// Refuses a rest trial with fewer than MinFrames() frames ("rest.csv: only 5 frames at
// rest; at least 100 are needed ...") or on which a channel moves ("rest.csv: not at
// rest: acc_3 varies 41.2 mV rms, 103× its noise of 0.400 mV ..."; the worst channel
// and the next ones named). `stats` (may be null) receives MeasureRestTrial's figures
// when the trial is long enough.
Status CheckRestTrial(const Trial& rest,
                      const std::vector<std::string>& channels,
                      const RestCheckOptions& options,
                      std::vector<RestChannelStats>* stats = nullptr);

}  // namespace shct
