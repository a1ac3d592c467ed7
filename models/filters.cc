#include "models/filters.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "core/format.h"
#include "core/units.h"

namespace shct {
namespace {

// FiltFilt pads until the slowest pole's envelope |z_p|ⁿ has decayed to this level.
constexpr double kPadDecay = 1e-9;
// Upper bound on the computed pad (it is capped at n − 1 in use anyway); keeps the
// integer conversion safe when a pole is at rounding distance from the unit circle.
constexpr double kMaxPad = 1e8;

// Values in the messages: an ostream's default, %.6g.
std::string Number(double v) { return internal::FormatG(v, 6); }

// Modulus of the largest root of z² + a1 z + a2 (z + a1 when second_order is false).
double LargestPoleRadius(const ButterworthLowPass::Section& s, bool second_order) {
  if (!second_order) return std::abs(s.a1);
  const std::complex<double> disc =
      std::sqrt(std::complex<double>(s.a1 * s.a1 - 4.0 * s.a2));
  return std::max(std::abs(0.5 * (-s.a1 + disc)), std::abs(0.5 * (-s.a1 - disc)));
}

// Least-squares line c + s·i through x[0..count−1].
void FitLine(const std::vector<double>& x, size_t count, double* c, double* s) {
  if (count <= 1) {
    *c = count == 1 ? x[0] : 0.0;
    *s = 0.0;
    return;
  }
  const double mid = 0.5 * static_cast<double>(count - 1);
  double mean = 0.0;
  for (size_t i = 0; i < count; ++i) mean += x[i];
  mean /= static_cast<double>(count);
  double sxy = 0.0, sxx = 0.0;
  for (size_t i = 0; i < count; ++i) {
    const double di = static_cast<double>(i) - mid;
    sxy += di * (x[i] - mean);
    sxx += di * di;
  }
  *s = sxy / sxx;
  *c = mean - *s * mid;
}

std::vector<double> CentralDifference(const std::vector<double>& x, double h) {
  const size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  if (n == 2) {
    d[0] = d[1] = (x[1] - x[0]) / h;
    return d;
  }
  for (size_t i = 1; i + 1 < n; ++i) d[i] = (x[i + 1] - x[i - 1]) / (2.0 * h);
  d[0] = (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * h);
  d[n - 1] = (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * h);
  return d;
}

std::vector<double> CentralSecondDifference(const std::vector<double>& x, double h) {
  const size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (n < 3) return d;
  const double h2 = h * h;
  for (size_t i = 1; i + 1 < n; ++i) d[i] = (x[i + 1] - 2.0 * x[i] + x[i - 1]) / h2;
  if (n == 3) {
    d[0] = d[2] = d[1];
    return d;
  }
  d[0] = (2.0 * x[0] - 5.0 * x[1] + 4.0 * x[2] - x[3]) / h2;
  d[n - 1] = (2.0 * x[n - 1] - 5.0 * x[n - 2] + 4.0 * x[n - 3] - x[n - 4]) / h2;
  return d;
}

}  // namespace

Status LowPassOptions::Check(double sample_rate_hz) const {
  if (!std::isfinite(sample_rate_hz) || !(sample_rate_hz > 0.0)) {
    return Status::Error("low-pass: the sample rate must be positive, got " +
                         Number(sample_rate_hz) + " Hz");
  }
  if (order < 0) {
    return Status::Error("low-pass: order must be >= 1 (or 0 for no filtering), got " +
                         std::to_string(order));
  }
  if (!std::isfinite(cutoff_hz) || cutoff_hz < 0.0) {
    return Status::Error("low-pass: cutoff_hz must be > 0 (or 0 for no filtering), got " +
                         Number(cutoff_hz));
  }
  if (!Enabled()) return Status::Ok();
  if (!(cutoff_hz < 0.5 * sample_rate_hz)) {
    return Status::Error("low-pass: cutoff_hz = " + Number(cutoff_hz) +
                         " must be below the Nyquist frequency " +
                         Number(0.5 * sample_rate_hz) + " Hz (sample rate " +
                         Number(sample_rate_hz) + " Hz)");
  }
  return Status::Ok();
}

ButterworthLowPass::ButterworthLowPass(int order, double cutoff_hz, double sample_rate_hz)
    : inv_fs_(1.0 / sample_rate_hz) {
  CHECK_GE(order, 1);
  CHECK(cutoff_hz > 0.0 && cutoff_hz < 0.5 * sample_rate_hz)
      << "cutoff " << cutoff_hz << " Hz, sample rate " << sample_rate_hz << " Hz";
  const double k = std::tan(kPi * cutoff_hz / sample_rate_hz);
  const double k2 = k * k;
  double r_max = 0.0;
  for (int i = 0; i < order / 2; ++i) {
    const double phi = kPi * (2.0 * i + 1.0) / (2.0 * order);
    const double a = 2.0 * std::sin(phi);  // −2 Re p for the pole pair
    const double a0 = 1.0 + a * k + k2;
    Section s;
    s.a1 = 2.0 * (k2 - 1.0) / a0;
    s.a2 = (1.0 - a * k + k2) / a0;
    // b = K²/a₀ [1, 2, 1] in exact arithmetic; taken as A(1)/4 [1, 2, 1] so that the
    // stored section has unit DC gain to rounding (for small K, 1 + a1 + a2 is computed
    // exactly: both additions are Sterbenz-exact), instead of an error ≈ eps/K².
    s.b0 = 0.25 * ((1.0 + s.a1) + s.a2);
    s.b1 = 2.0 * s.b0;
    s.b2 = s.b0;
    sections_.push_back(s);
    r_max = std::max(r_max, LargestPoleRadius(s, true));
  }
  if (order % 2 == 1) {
    Section s;
    s.a1 = (k - 1.0) / (k + 1.0);
    s.a2 = 0.0;
    s.b0 = 0.5 * (1.0 + s.a1);  // = K/(1+K), unit DC gain to rounding (as above)
    s.b1 = s.b0;
    s.b2 = 0.0;
    sections_.push_back(s);
    r_max = std::max(r_max, LargestPoleRadius(s, false));
  }
  double decay = 0.0;
  if (r_max >= 1.0) {
    decay = kMaxPad;
  } else if (r_max > 0.0) {
    decay = std::min(kMaxPad, std::ceil(std::log(kPadDecay) / std::log(r_max)));
  }
  pad_length_ = std::max(3 * (order + 1), static_cast<int>(decay));
}

void ButterworthLowPass::Pass(std::vector<double>* x, bool line_start) const {
  std::vector<double>& v = *x;
  // Linearity: the response with every section in the steady state of the input line
  // ℓ[n] = c + slope·n equals the zero-state response to the residual v − ℓ plus the
  // cascade's steady-state response to ℓ, which is again a line: each section maps
  // (c, slope) to g (c − slope τ, slope), with the DC gain g = B(1)/A(1) and the DC group
  // delay τ = B'(1)/B(1) − A'(1)/A(1) (samples). Filtering the residual rather than the
  // signal keeps a constant or a ramp exact: the poles near z = 1 of a low cut-off
  // amplify rounding by ≈ 1/tan²(π f_c/f_s), and the residual of a line is ~0.
  double c = 0.0, slope = 0.0;
  if (line_start) {
    FitLine(v, std::min(v.size(), static_cast<size_t>(std::max(pad_length_, 2))), &c,
            &slope);
    for (size_t i = 0; i < v.size(); ++i) v[i] -= c + slope * static_cast<double>(i);
  }
  for (const Section& s : sections_) {
    double z1 = 0.0, z2 = 0.0;  // direct form II transposed, zero state
    for (double& value : v) {
      const double in = value;
      const double out = s.b0 * in + z1;
      z1 = s.b1 * in - s.a1 * out + z2;
      z2 = s.b2 * in - s.a2 * out;
      value = out;
    }
    if (line_start) {
      const double b_sum = s.b0 + s.b1 + s.b2;
      const double a_sum = 1.0 + s.a1 + s.a2;
      const double g = b_sum / a_sum;
      const double tau = (s.b1 + 2.0 * s.b2) / b_sum - (s.a1 + 2.0 * s.a2) / a_sum;
      c = g * (c - slope * tau);
      slope = g * slope;
    }
  }
  if (line_start) {
    for (size_t i = 0; i < v.size(); ++i) v[i] += c + slope * static_cast<double>(i);
  }
}

std::vector<double> ButterworthLowPass::Filter(const std::vector<double>& x) const {
  std::vector<double> y = x;
  Pass(&y, /*line_start=*/false);
  return y;
}

std::vector<double> ButterworthLowPass::FiltFilt(const std::vector<double>& x) const {
  const size_t n = x.size();
  if (n == 0) return {};
  const size_t pad = std::min(static_cast<size_t>(pad_length_), n - 1);
  std::vector<double> ext(n + 2 * pad);
  for (size_t i = 0; i < n; ++i) ext[pad + i] = x[i];
  for (size_t k = 1; k <= pad; ++k) {
    ext[pad - k] = 2.0 * x[0] - x[k];
    ext[pad + n - 1 + k] = 2.0 * x[n - 1] - x[n - 1 - k];
  }
  Pass(&ext, /*line_start=*/true);
  std::reverse(ext.begin(), ext.end());
  Pass(&ext, /*line_start=*/true);
  std::reverse(ext.begin(), ext.end());
  return std::vector<double>(ext.begin() + pad, ext.begin() + pad + n);
}

std::complex<double> ButterworthLowPass::Response(double frequency_hz) const {
  // Evaluated at z⁻¹ = exp(−jω), ω = 2π f / f_s.
  const std::complex<double> zi = std::polar(1.0, -2.0 * kPi * frequency_hz * inv_fs_);
  std::complex<double> h(1.0, 0.0);
  for (const Section& s : sections_) {
    h *= (s.b0 + zi * (s.b1 + zi * s.b2)) / (1.0 + zi * (s.a1 + zi * s.a2));
  }
  return h;
}

std::vector<double> LowPassZeroPhase(const std::vector<double>& x,
                                     double sample_rate_hz,
                                     const LowPassOptions& options) {
  const Status ok = options.Check(sample_rate_hz);
  CHECK(ok.ok()) << ok.message();
  if (!options.Enabled()) return x;
  return ButterworthLowPass(options.order, options.cutoff_hz, sample_rate_hz).FiltFilt(x);
}

std::vector<double> Derivative(const std::vector<double>& x,
                               double sample_rate_hz,
                               const LowPassOptions& options) {
  return CentralDifference(LowPassZeroPhase(x, sample_rate_hz, options),
                           1.0 / sample_rate_hz);
}

std::vector<double> RateDerivative(const std::vector<double>& x,
                                   double sample_rate_hz,
                                   const LowPassOptions& options) {
  const double h = 1.0 / sample_rate_hz;
  const std::vector<double> y = LowPassZeroPhase(x, sample_rate_hz, options);
  std::vector<double> d = CentralDifference(y, h);
  for (size_t i = 2; i + 2 < y.size(); ++i)
    d[i] = (8.0 * (y[i + 1] - y[i - 1]) - (y[i + 2] - y[i - 2])) / (12.0 * h);
  return d;
}

std::vector<double> SecondDerivative(const std::vector<double>& x,
                                     double sample_rate_hz,
                                     const LowPassOptions& options) {
  return CentralSecondDifference(LowPassZeroPhase(x, sample_rate_hz, options),
                                 1.0 / sample_rate_hz);
}

}  // namespace shct
