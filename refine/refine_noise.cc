#include "refine/refine_noise.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "estimators/noise_statistics.h"

namespace shct {

RefineNoise::RefineNoise(std::vector<std::vector<Eigen::VectorXd>> rest_voltages,
                         size_t accelerometers,
                         double min_sigma_v)
    : rest_v_(std::move(rest_voltages)),
      accelerometers_(accelerometers),
      min_sigma_v_(min_sigma_v) {}

// The one rest-noise estimator (robust std about each trial's median, floored at the
// ADC step's q/(2√m)) of the rest voltages binned by m like the data (refine/refine.h
// "Binning"), floored at min_sigma_v.
double RefineNoise::RestSigma(size_t c, int m) const {
  return std::max(min_sigma_v_, RestNoiseSigma(rest_v_[c], m));
}

// σ of a bin of m: the channel's per-sample σ₁ times sqrt(κ/m), κ = m σ_m²/σ₁² the
// variance ratio of bin means to white noise, pooled (mean) over the channels of one
// sensor type (refine/refine.h "Whitening").
const std::vector<double>& RefineNoise::BinSigma(int m) {
  auto it = by_bin_.find(m);
  if (it != by_bin_.end()) return it->second;
  const size_t nc = rest_v_.size();
  std::vector<double> sig(nc);
  for (size_t c = 0; c < nc; ++c) sig[c] = RestSigma(c, 1);
  if (m > 1) {
    for (auto [first, last] : {std::make_pair(size_t{0}, accelerometers_),
                               std::make_pair(accelerometers_, nc)}) {
      if (first == last) continue;
      double kappa = 0.0;
      for (size_t c = first; c < last; ++c) {
        const double sm = RestSigma(c, m);
        kappa += m * sm * sm / (sig[c] * sig[c]) / static_cast<double>(last - first);
      }
      for (size_t c = first; c < last; ++c)
        sig[c] = std::max(min_sigma_v_, sig[c] * std::sqrt(kappa / m));
    }
  }
  return by_bin_[m] = sig;
}

size_t RefineNoise::RestBins(int m) const {
  size_t bins = 0;
  for (const Eigen::VectorXd& v : rest_v_.front())
    bins += static_cast<size_t>(v.size()) / m;
  return bins;
}

double FilteredBinNoiseGain(int m, double sample_rate_hz, const LowPassOptions& lowpass) {
  // An impulse response long enough for the filter's forward–backward pass and its
  // padding, and for the Simpson weights and the bin on each side.
  size_t half = 4 * static_cast<size_t>(m) + 4;
  if (lowpass.Enabled())
    half += 4 * static_cast<size_t>(
                    ButterworthLowPass(lowpass.order, lowpass.cutoff_hz, sample_rate_hz)
                        .PadLength());
  std::vector<double> impulse(2 * half + 1, 0.0);
  impulse[half] = 1.0;
  const std::vector<double> h =
      MatchEncoderRateTransfer(impulse, sample_rate_hz, lowpass);
  double g2 = 0.0;
  for (size_t k = 0; k + m <= h.size(); ++k) {
    double g = 0.0;
    for (int j = 0; j < m; ++j) g += h[k + j];
    g2 += (g / m) * (g / m);
  }
  return std::sqrt(g2);
}

Status BinAndWhiten(const RefineOptions& options,
                    const std::vector<double>& gyro_sigma1_v,
                    RefineNoise* noise,
                    RefineTrial* t) {
  const LowPassOptions& filter =
      t->kind == TrialKind::kSoMotion ? options.so.differentiation : options.lowpass;
  const int m = options.bin_frames > 0 ? options.bin_frames
                                       : AutoBinFrames(t->sample_rate_hz, filter);
  if (noise->RestBins(m) < 10)
    return Status::Error("refine: bins of " + std::to_string(m) +
                         " frames leave fewer than 10 bins in the rest trials to "
                         "estimate the noise σ from (bin_frames too large)");
  if (m > 1) *t = BinRefineTrial(*t, m);
  if (t->frames.empty())
    return InputError(t->entry->file_path,
                      "no frame left after binning by " + std::to_string(m) + " frames");
  const std::vector<double>& sig = noise->BinSigma(m);
  const size_t na = t->acc_v.size();
  t->acc_sigma_v.assign(sig.begin(), sig.begin() + na);
  t->gyro_sigma_v.assign(sig.begin() + na, sig.end());
  t->gyro_noise_sigma_v = t->gyro_sigma_v;
  if (t->gyro_filtered && !t->omega_rad_s.empty()) {
    // The filtered noise of an entry (white per-sample noise σ₁).
    const double gain = FilteredBinNoiseGain(m, t->sample_rate_hz, options.lowpass);
    for (size_t j = 0; j < t->gyro_noise_sigma_v.size(); ++j)
      t->gyro_noise_sigma_v[j] = std::max(options.min_sigma_v, gyro_sigma1_v[j] * gain);
  }
  return Status::Ok();
}

}  // namespace shct
