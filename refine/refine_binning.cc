// Binning of the refinement's trials and the gyro voltages' transfer function
// (refine/refine.h "Binning", "Gyro voltages of rig trials").
#include <glog/logging.h>

#include <algorithm>
#include <cmath>

#include "refine/refine_data.h"

namespace shct {

int AutoBinFrames(double sample_rate_hz, const LowPassOptions& filter) {
  if (!filter.Enabled() || !(sample_rate_hz > 0.0)) return 1;
  return std::max(
      1, static_cast<int>(std::floor(sample_rate_hz / (20.0 * filter.cutoff_hz))));
}

std::vector<std::pair<size_t, size_t>> BinRanges(const std::vector<size_t>& source_frame,
                                                 int m) {
  CHECK_GE(m, 1);
  std::vector<std::pair<size_t, size_t>> bins;
  const size_t n = source_frame.size(), mm = static_cast<size_t>(m);
  for (size_t run = 0; run < n;) {
    size_t end = run + 1;
    while (end < n && source_frame[end] == source_frame[end - 1] + 1) ++end;
    for (size_t b = run; b + mm <= end; b += mm) bins.push_back({b, b + mm});
    run = end;
  }
  return bins;
}

namespace {

// Mean of x over each bin (the generic step of BinRefineTrial).
template <typename T>
std::vector<T> BinMean(const std::vector<T>& x,
                       const std::vector<std::pair<size_t, size_t>>& bins) {
  std::vector<T> out;
  out.reserve(bins.size());
  for (const auto& [first, last] : bins) {
    T sum = x[first];
    for (size_t f = first + 1; f < last; ++f) sum = sum + x[f];
    out.push_back(sum * (1.0 / static_cast<double>(last - first)));
  }
  return out;
}

// Bin means of a struct's two members a0_minus_g and W (AccelerometerFrame and its
// rig-parameter Jacobian AccelerometerFrameJacobian).
template <typename Frame>
std::vector<Frame> BinMeanOfMembers(const std::vector<Frame>& x,
                                    const std::vector<std::pair<size_t, size_t>>& bins) {
  std::vector<decltype(Frame::a0_minus_g)> a(x.size());
  std::vector<decltype(Frame::W)> w(x.size());
  for (size_t f = 0; f < x.size(); ++f) {
    a[f] = x[f].a0_minus_g;
    w[f] = x[f].W;
  }
  a = BinMean(a, bins);
  w = BinMean(w, bins);
  std::vector<Frame> out(bins.size());
  for (size_t k = 0; k < bins.size(); ++k) {
    out[k].a0_minus_g = a[k];
    out[k].W = w[k];
  }
  return out;
}

}  // namespace

RefineTrial BinRefineTrial(const RefineTrial& t, int m) {
  CHECK_GE(m, 1);
  RefineTrial b = t;
  if (m == 1) return b;
  const std::vector<std::pair<size_t, size_t>> bins = BinRanges(t.source_frame, m);
  CHECK(t.frames.size() == t.source_frame.size());
  b.bin_frames = t.bin_frames * m;
  // Every per-frame array of RefineTrial, averaged (the models are linear in each).
  b.frames = BinMeanOfMembers(t.frames, bins);
  if (!t.omega_rad_s.empty()) b.omega_rad_s = BinMean(t.omega_rad_s, bins);
  if (!t.t_s.empty()) b.t_s = BinMean(t.t_s, bins);
  if (!t.up_in_helmet.empty()) b.up_in_helmet = BinMean(t.up_in_helmet, bins);
  for (size_t i = 0; i < t.acc_v.size(); ++i)
    if (!t.acc_v[i].empty()) b.acc_v[i] = BinMean(t.acc_v[i], bins);
  for (size_t j = 0; j < t.gyro_v.size(); ++j)
    if (!t.gyro_v[j].empty()) b.gyro_v[j] = BinMean(t.gyro_v[j], bins);
  // The rig-parameter Jacobians (parallel to frames / omega_rad_s): exact too, the
  // mean of f(p₀) + J δp is mean f(p₀) + (mean J) δp.
  if (!t.frame_jacobians.empty()) {
    CHECK(t.frame_jacobians.size() == t.frames.size());
    b.frame_jacobians = BinMeanOfMembers(t.frame_jacobians, bins);
  }
  if (!t.omega_jacobians.empty()) b.omega_jacobians = BinMean(t.omega_jacobians, bins);
  b.source_frame.resize(bins.size());
  for (size_t k = 0; k < bins.size(); ++k)
    b.source_frame[k] = t.source_frame[bins[k].first];
  return b;
}

std::vector<double> MatchEncoderRateTransfer(const std::vector<double>& rate_signal,
                                             double sample_rate_hz,
                                             const LowPassOptions& lowpass) {
  const std::vector<double> y = LowPassZeroPhase(rate_signal, sample_rate_hz, lowpass);
  std::vector<double> out = y;
  for (size_t k = 1; k + 1 < y.size(); ++k)
    out[k] = (y[k - 1] + 4.0 * y[k] + y[k + 1]) / 6.0;
  return out;
}

}  // namespace shct
