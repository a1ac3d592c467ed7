#pragma once
// Signals: zero-phase Butterworth low-pass and filtered differentiation (SPEC §4.1; the
// seed's `deriv`). Units: samples at sample_rate_hz (Hz), frequencies in Hz, derivatives
// per second (d/dt, d²/dt²) in the unit of the signal.
//
// Filter. Analog Butterworth prototype of order N, poles pₖ = exp(jπ(2k+N−1)/(2N)),
// k = 1..N, mapped by the bilinear transform with prewarping: with K = tan(π f_c / f_s),
// s/Ω_c = (1/K)(1 − z⁻¹)/(1 + z⁻¹). Each conjugate pole pair (a = −2 Re pₖ = 2 sin φₖ,
// φₖ = π(2k+1)/(2N), k = 0..⌊N/2⌋−1) becomes one second-order section
//       b = K²/a₀ [1, 2, 1],  a = [1, 2(K² − 1)/a₀, (1 − aK + K²)/a₀],  a₀ = 1 + aK + K²,
// and for odd N the real pole −1 one first-order section
//       b = K/(1+K) [1, 1],   a = [1, (K − 1)/(K + 1)].
// (the numerators are stored as A(1)/4 [1, 2, 1] and A(1)/2 [1, 1], equal to these in
// exact arithmetic, so that each stored section has unit DC gain to rounding even for
// tiny K). The cascade is run in direct form II transposed. Every section has unit DC
// gain and poles inside the unit circle for any order and any 0 < f_c < f_s/2 (no single
// high-order polynomial is ever formed, so low cut-offs and high orders stay stable).
// One pass has |H(f)|² = 1 / (1 + (tan(πf/f_s) / tan(πf_c/f_s))^{2N}): |H(f_c)| = 1/√2,
// so the forward–backward FiltFilt has gain |H|² (= ½ at f_c) and zero phase.
//
// Edges of FiltFilt (what the user gets in the first/last samples):
//  * The signal is extended at both ends by `PadLength()` samples (capped at n − 1) by
//    odd, point reflection about the end sample: x[−k] = 2x[0] − x[k] and
//    x[n−1+k] = 2x[n−1] − x[n−1−k]. The extension continues the value and the slope of
//    the signal across each end, so the edge is not seen as a step or a kink.
//  * Before each pass, each section starts in the steady state it would have reached if
//    its input had always been the straight line fitted (least squares) to the first
//    PadLength() samples the pass sees (scipy's `lfilter_zi` does this for a constant;
//    this does it for a line). By linearity this is done by filtering the residual from
//    that line from zero state and adding back the line's own steady-state response, so
//    the poles near z = 1 of a low cut-off (which amplify rounding by ≈ 1/K²) only ever
//    see the residual. A constant or a ramp is therefore reproduced EXACTLY (to
//    rounding) at every sample, edges included, whatever the pad length.
//  * PadLength() = max(3(N + 1), the number of samples in which the slowest pole's
//    envelope |z_p|ⁿ decays to 1e-9): the start-up transient of a general signal has
//    died out before the pass reaches the real data.
//  * What the first/last samples hold: the filtered signal is point-symmetric about each
//    end, so the end values x[0], x[n−1] themselves come out unchanged, and constants and
//    ramps are exact everywhere. The odd extension flips the signal's curvature, though,
//    so within ≈ 2 f_s/f_c samples of each end the slope and curvature are biased:
//    the second derivative falls to ≈ 0 at the end sample (100 % error there), the first
//    derivative is off there by ≈ 0.1 x''/f_c (e.g. 6 % for cos(2π·2 t), f_c = 20 Hz),
//    and both are back within 1 % of their peak values after ≈ 2 f_s/f_c samples
//    (measured for order 4). Discard ≈ 2 f_s/f_c samples at each end where θ̇, θ̈ matter.
//  * Inputs must be finite: a NaN contaminates everything after it.
//
// Derivatives (after LowPassZeroPhase): central differences with h = 1/f_s,
//   x'ᵢ  = (xᵢ₊₁ − xᵢ₋₁)/(2h);       ends (−3x₀ + 4x₁ − x₂)/(2h), mirrored at n − 1;
//   x''ᵢ = (xᵢ₊₁ − 2xᵢ + xᵢ₋₁)/h²;   ends (2x₀ − 5x₁ + 4x₂ − x₃)/h², mirrored at n − 1;
// all second-order accurate (truncation h²x'''/6, h²x''''/12 inside). For a sinusoid of
// angular frequency ω they give exactly sin(ωh)/h and (2 − 2cos ωh)/h² times the true
// amplitudes ω and ω². Short signals: Derivative needs n ≥ 3 (n = 2: the one difference
// at both samples; n ≤ 1: zeros); SecondDerivative needs n ≥ 4 (n = 3: the central
// value at all three samples; n ≤ 2: zeros).
//
// "No filtering" mode: LowPassOptions with order == 0 or cutoff_hz == 0 disables the
// low-pass: LowPassZeroPhase returns the input unchanged and the derivatives are the
// plain central differences above.

#include <complex>
#include <vector>

#include "core/status.h"

namespace shct {

struct LowPassOptions {
  // Butterworth order N per pass (the forward–backward filter has order 2N).
  // 0 = no filtering.
  int order = 4;
  // −3 dB frequency of one pass, Hz (the zero-phase result is −6 dB there).
  // 0 = no filtering.
  double cutoff_hz = 20.0;

  // True unless the "no filtering" mode (order == 0 or cutoff_hz == 0) is selected.
  bool Enabled() const { return order != 0 && cutoff_hz != 0.0; }
  // OK when sample_rate_hz > 0 (finite) and either filtering is disabled, or
  // order ≥ 1 and 0 < cutoff_hz < sample_rate_hz / 2 (Nyquist). Negative values are
  // always errors.
  Status Check(double sample_rate_hz) const;
};

class ButterworthLowPass {
 public:
  // Requires order ≥ 1 and 0 < cutoff_hz < sample_rate_hz/2 (CHECK: validate user
  // input with LowPassOptions::Check first).
  ButterworthLowPass(int order, double cutoff_hz, double sample_rate_hz);

  // Causal single pass, zero initial state.
  std::vector<double> Filter(const std::vector<double>& x) const;
  // Zero-phase forward–backward pass with the edge handling described above.
  std::vector<double> FiltFilt(const std::vector<double>& x) const;
  // H(e^{j2πf/f_s}) of ONE pass.
  std::complex<double> Response(double frequency_hz) const;
  // Samples of odd extension at each end used by FiltFilt (before the n − 1 cap).
  int PadLength() const { return pad_length_; }

  struct Section {  // y = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²) x
    double b0, b1, b2, a1, a2;
  };
  const std::vector<Section>& sections() const { return sections_; }

 private:
  // One pass through the cascade, in place. With `line_start`, each section starts in
  // the steady state for the line fitted to the first samples (header comment);
  // otherwise from zero state.
  void Pass(std::vector<double>* x, bool line_start) const;

  double inv_fs_;  // 1 / sample rate, s
  std::vector<Section> sections_;
  int pad_length_ = 0;
};

// Zero-phase low-pass of x sampled at sample_rate_hz (options.Check(sample_rate_hz) must
// be OK: CHECK). Returns x unchanged in the "no filtering" mode.
std::vector<double> LowPassZeroPhase(const std::vector<double>& x,
                                     double sample_rate_hz,
                                     const LowPassOptions& options);

// Filtered derivatives: LowPassZeroPhase, then the central differences above.
// Derivative: d/dt; SecondDerivative: d²/dt² (central 3-point on the filtered signal).
std::vector<double> Derivative(const std::vector<double>& x,
                               double sample_rate_hz,
                               const LowPassOptions& options);
std::vector<double> SecondDerivative(const std::vector<double>& x,
                                     double sample_rate_hz,
                                     const LowPassOptions& options);

// A rate whose response is known to be flat where the motion is: LowPassZeroPhase, then
// the 5-point first difference x'ᵢ = [8(xᵢ₊₁ − xᵢ₋₁) − (xᵢ₊₂ − xᵢ₋₂)]/(12h), whose gain
// on a sinusoid is (8 sin ωh − sin 2ωh)/(6ωh) = 1 − (ωh)⁴/30 + … (1e-8 at 3 Hz, 1 kHz;
// the central difference's sin(ωh)/(ωh) = 1 − (ωh)²/6 loses 11 ppm at 1.3 Hz, 48 ppm at
// 2.7 Hz). The total loss is 1 − |H(f)|² (8 sin ωh − sin 2ωh)/(6ωh): with order 6 and
// 15 Hz it is < 5e-9 up to 3 Hz (order 4 at 10 Hz: 2.8e-5 at 2.7 Hz). The two samples
// next to each end take the central difference, the end samples the 3-point one-sided one
// (as Derivative): they lie in the filter edges that every rig procedure trims. This is
// the encoder rate the gyro regressions use (rig/gyro_calibration.h, refine/refine.h).
std::vector<double> RateDerivative(const std::vector<double>& x,
                                   double sample_rate_hz,
                                   const LowPassOptions& options);

}  // namespace shct
