#pragma once
// Verification of the helmet against a reference (seed script VIII "Verifica Casco";
// SPEC §4 "Verify", §5.6).
//
// RMSE of the magnitudes (seed eq. 30–32) and per axis, over the N_f compared frames:
//   E_|ω̇| = sqrt(Σ_t (|ω̇_c| − |ω̇_e|)² / N_f),  likewise |a₀ − g| and |ω|,
//   E_ω̇,x = sqrt(Σ_t (ω̇_c,x − ω̇_e,x)² / N_f),  likewise every axis of every quantity,
// c the measured (helmet) series, e the reference (encoders), all in {H}.
//
// Like with like. The helmet's ω̇ and a₀ − g are per-frame estimates carrying the
// accelerometers' white noise (≈ 200 mm/s² per channel becomes 0.85–1.65 rad/s² of ω̇
// per axis per frame on the simulator's 20-channel helmet), while the encoder
// reference is smooth: its rates went through the derivative low-pass
// (models/filters.h). Comparing raw frames would measure the helmet's noise
// bandwidth, not its calibration. So BOTH series are passed through the SAME zero-phase
// Butterworth low-pass (forward–backward, `filter_order` per pass, −6 dB at
// `cutoff_hz`; 0 disables it) before the comparison, component by component, over
// exactly the frames they share.
//
// Default cut-off, 5 Hz. The DP motions (SVVP and the campaign's dp_verify) have their
// energy below 2.5 Hz and, through the chain's products of angles, harmonics up to
// ≈ 5 Hz; order 4 passes them with |H|² ≥ 0.5 at 5 Hz — but the error metric does not
// depend on that gain (both series see it); what matters is that the helmet's white noise
// is cut to a noise-equivalent bandwidth of ≈ 5 Hz out of the 500 Hz Nyquist band (a
// factor ≈ 0.1 in rms) while the reference's own 20 Hz derivative filter is left
// without effect (its gain differs from 1 by < 1e-5 below 5 Hz). Raise it for faster
// motions (impacts), to keep above the motion's bandwidth.
//
// Trimming. After filtering, `trim_s` at each end of the shared span is dropped: the
// zero-phase filter's edge region (≈ f_s/f_c samples, 0.2 s at 5 Hz) and the
// reference's derivative edges (≈ 50 ms at 20 Hz, models/filters.h) are both inside the
// default 0.5 s.
//
// One time base (issue 19). Both series must be the same trial's: verify compares
// frame k of one with frame k of the other, so their time bases must agree before
// anything is compared. Each series' time base is its rate (1 / the mean interval,
// (t_last − t_first)/(n − 1)), its start t_first and its length n (frames). Accepted
// when all three agree:
//   rate    |Δ_m − Δ_r| ≤ max_rate_mismatch · Δ_r (default 1e-6 relative), or the
//           drift it implies over the series, |Δ_m − Δ_r|·(n − 1), is below 1 % of a
//           sample (what timestamps written to 0.1 µs resolve on a short series: an
//           impact's 2000 frames at 20 kHz);
//   start   |t_m,first − t_r,first| ≤ half a sample (Δ_r / 2);
//   length  n_m = n_r: the trims (trim_s at each end, below) drop the same frames from
//           both, so equal lengths before them are equal lengths after; kinematics and
//           dp-reference write every frame of the trial (none dropped at the edges).
// Otherwise the pair is refused with one line naming both series (file, rate, start,
// length, span) and what differs: a helmet series of one trial against the reference
// of another (20 s against 40 s) used to give an RMSE over the frames they happened to
// share, as if the comparison meant something. Then frame k of one is paired with frame
// k of the other, and every pair's times must agree within half a sample (else an
// error naming both frames: a jittered or re-stamped series).

#include <array>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/status.h"
#include "core/trial.h"

namespace shct {

struct VerifyOptions {
  // −3 dB frequency of one pass of the low-pass applied to BOTH series, Hz; 0 = none.
  double cutoff_hz = 5.0;
  // Butterworth order per pass (the zero-phase filter has twice this order); 0 = none.
  int filter_order = 4;
  // Dropped at each end of the shared span after filtering, s.
  double trim_s = 0.5;
  // Largest relative difference of the two series' mean sampling intervals (the rate
  // test of "One time base" above).
  double max_rate_mismatch = 1e-6;
  // ComputeVerificationFile: the timestamp tolerance of the kinematics CSVs it reads
  // (TrialReadOptions::max_time_jitter); Verify on series does not use it.
  double max_time_jitter = kDefaultMaxTimeJitter;
  // How the two series are named in the time-base refusal ("measured K1.csv");
  // ComputeVerificationFile names them by their files.
  std::string measured_label = "measured";
  std::string reference_label = "reference";

  Status Check() const;
};

// RMSEs (SPEC §5.6; `frames` = frames compared after trimming). `reference_rms`, if
// not null, receives in the same shape the rms of the reference over those frames:
// sqrt(mean |x_e|²) in the *_norm fields and sqrt(mean x_e,k²) per axis, the scale the
// errors are judged against (FormatVerification prints the ratio in %).
// Errors: fewer than 2 frames, t not strictly increasing, non-finite values, time bases
// that differ (rate, start or length: "One time base" above), frames that do not match
// in t, invalid options, nothing left after trimming.
StatusOr<VerificationResult> Verify(const KinematicsSeries& measured,
                                    const KinematicsSeries& reference,
                                    const VerifyOptions& options,
                                    VerificationResult* reference_rms = nullptr);

// The frames Verify compares, as it compares them: paired frame by frame (one time
// base: measured_first = reference_first = 0, t the measured times), the 9
// components ω̇ (0–2), a₀ − g (3–5), ω (6–8) as read (raw_*) and after the low-pass
// (measured, reference: what the RMSE is taken of, over [trim, n − trim)). Errors:
// those of Verify.
struct VerificationSeries {
  size_t measured_first = 0, reference_first = 0;
  size_t trim = 0;       // frames dropped at each end for the RMSE
  double rate_hz = 0.0;  // 1 / the reference's mean interval
  std::vector<double> t;
  std::array<std::vector<double>, 9> raw_measured, raw_reference;
  std::array<std::vector<double>, 9> measured, reference;
};
StatusOr<VerificationSeries> PairAndFilter(const KinematicsSeries& measured,
                                           const KinematicsSeries& reference,
                                           const VerifyOptions& options);
// The RMSEs of Verify (= PairAndFilter, then this) from the paired, filtered series.
VerificationResult VerificationRmse(const VerificationSeries& paired,
                                    VerificationResult* reference_rms = nullptr);

// A table, one row per quantity (ω̇ rad/s², a₀ − g mm/s², ω rad/s): RMSE of the
// magnitude, per axis, and — when `reference_rms` is given — the reference rms and the
// magnitude RMSE as % of it.
std::string FormatVerification(const VerificationResult& rmse,
                               const VerificationResult* reference_rms = nullptr);

// Seed script VIII on files: both kinematics CSVs (SPEC §5.5), Verify, the result JSON
// (SPEC §5.6) written atomically. `table` (may be null) receives FormatVerification
// with the reference rms.
Status ComputeVerificationFile(const std::string& measured_path,
                               const std::string& reference_path,
                               const std::string& out_path,
                               const VerifyOptions& options,
                               std::string* table = nullptr);

}  // namespace shct
