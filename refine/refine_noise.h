#pragma once
// The noise model of the refinement (refine/refine.h "Whitening" and "Gyro voltages of
// rig trials"): the per-sample σ₁ of every channel from its rest deviations, the σ of
// a bin of m samples σ₁ sqrt(κ/m) with κ pooled per sensor type, and the σ of the
// filtered gyro voltages of rig trials.
//
// Example usage:
//   RefineNoise noise(std::move(rest_v), accelerometers.size(), options.min_sigma_v);
//   const std::vector<double>& sigma5 = noise.BinSigma(5);  // per channel, V

#include <map>
#include <vector>

#include "core/status.h"
#include "models/filters.h"
#include "refine/refine_data.h"

namespace shct {

class RefineNoise {
 public:
  // rest_voltages[c][k]: the voltages of channel c (accelerometers first, then gyros)
  // in rest trial k; min_sigma_v the floor of every σ.
  RefineNoise(std::vector<std::vector<Eigen::VectorXd>> rest_voltages,
              size_t accelerometers,
              double min_sigma_v);

  // The whitening σ of a bin of m samples per channel, V (m = 1: σ₁).
  const std::vector<double>& BinSigma(int m);
  // Bins of m samples in the rest trials of the first channel.
  size_t RestBins(int m) const;

 private:
  // The rest-noise estimator (estimators/noise_statistics.h RestNoiseSigma) of the mean
  // of m samples of channel c over its rest trials, floored at min_sigma_v.
  double RestSigma(size_t c, int m) const;

  std::vector<std::vector<Eigen::VectorXd>> rest_v_;
  size_t accelerometers_;
  double min_sigma_v_;
  std::map<int, std::vector<double>> by_bin_;
};

// sqrt(Σₖ gₖ²), g the bin mean (m samples) of the impulse response of
// MatchEncoderRateTransfer at this rate and filter: the σ of a filtered bin is σ₁ times
// it for white per-sample noise σ₁.
double FilteredBinNoiseGain(int m, double sample_rate_hz, const LowPassOptions& lowpass);

// Bins trial t by its bin size (RefineOptions::bin_frames, else AutoBinFrames of its
// kinematics filter) and sets the σ of its entries from `noise`. Errors: bins so long
// that the rest trials hold fewer than 10, or t none.
Status BinAndWhiten(const RefineOptions& options,
                    const std::vector<double>& gyro_sigma1_v,
                    RefineNoise* noise,
                    RefineTrial* t);

}  // namespace shct
