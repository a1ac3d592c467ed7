#include "multipos/multipos_holds.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/format.h"
#include "estimators/noise_statistics.h"

namespace shct {
namespace {

// Window statistics by prefix sums of v and v² (centred on the mean of the first
// frame's value to keep the sums' cancellation small for raw counts ~3·10⁴).
struct Prefix {
  std::vector<double> s1, s2;
  explicit Prefix(const std::vector<double>& v) : s1(v.size() + 1), s2(v.size() + 1) {
    const double c = v.empty() ? 0.0 : v.front();
    for (size_t i = 0; i < v.size(); ++i) {
      const double d = v[i] - c;
      s1[i + 1] = s1[i] + d;
      s2[i + 1] = s2[i] + d * d;
    }
  }
  double Var(size_t a, size_t b) const {  // frames [a, b), about their mean
    const double n = static_cast<double>(b - a);
    const double m = (s1[b] - s1[a]) / n;
    return std::max(0.0, (s2[b] - s2[a]) / n - m * m) * n / (n - 1.0);
  }
};

// The rest-noise estimator (estimators/noise_statistics.h RestNoiseSigma) of frames
// [a, b) of v.
double NoiseOver(const std::vector<double>& v, size_t a, size_t b) {
  return RestNoiseSigma(
      Eigen::Map<const Eigen::VectorXd>(v.data() + a, static_cast<Eigen::Index>(b - a)));
}

// m(t) of the header at the window centres c in [w/2, frames − (w − w/2)], NaN
// elsewhere (no centred window fits).
std::vector<double> WindowStatistic(size_t frames,
                                    const std::vector<const Prefix*>& p,
                                    const std::vector<double>& noise,
                                    size_t w) {
  const size_t half = w / 2;
  std::vector<double> out(frames, std::numeric_limits<double>::quiet_NaN());
  for (size_t c = half; c + (w - half) <= frames; ++c) {
    double m = 0.0;
    for (size_t i = 0; i < p.size(); ++i)
      m += p[i]->Var(c - half, c - half + w) / (noise[i] * noise[i]);
    out[c] = m / static_cast<double>(p.size());
  }
  return out;
}

// Runs of m(t) < threshold (header) at least min_frames long.
std::vector<Hold> FindHolds(const Trial& trial,
                            const std::vector<const Prefix*>& p,
                            const std::vector<double>& noise,
                            size_t w,
                            size_t min_frames,
                            double threshold) {
  const size_t frames = trial.frames();
  const size_t half = w / 2;
  const std::vector<double> stat = WindowStatistic(frames, p, noise, w);
  const std::vector<double>& t = trial.Column("t");
  std::vector<Hold> holds;
  size_t run_start = 0;
  bool in_run = false;
  auto close = [&](size_t end) {
    if (in_run && end - run_start >= min_frames) {
      Hold h;
      h.start = run_start;
      h.end = end;
      h.start_s = t[h.start];
      h.end_s = t[h.end - 1];
      holds.push_back(h);
    }
    in_run = false;
  };
  for (size_t c = half; c + (w - half) <= frames; ++c) {
    if (stat[c] < threshold) {
      if (!in_run) run_start = c;
      in_run = true;
    } else {
      close(c);
    }
  }
  close(frames - (w - half) + 1);
  return holds;
}

}  // namespace

Status HoldOptions::Check() const {
  if (!(noise_init_s > 0.0) || !(window_s > 0.0) || !(threshold > 1.0) ||
      !(min_hold_s > 0.0))
    return Status::Error(
        "hold detection: noise_init_s, window_s, min_hold_s must be > 0 and the "
        "threshold > 1 (a still window gives ≈ 1)");
  return Status::Ok();
}

StatusOr<std::vector<Hold>> DetectHolds(const Trial& trial,
                                        const std::vector<std::string>& channels,
                                        const HoldOptions& options,
                                        std::vector<double>* noise_out) {
  SHCT_RETURN_IF_ERROR(options.Check());
  const double rate = trial.sample_rate_hz;
  const size_t frames = trial.frames();
  const size_t w = std::max<size_t>(3, std::lround(options.window_s * rate));
  const size_t n0 = std::max<size_t>(10, std::lround(options.noise_init_s * rate));
  const size_t min_frames = std::max<size_t>(2, std::lround(options.min_hold_s * rate));
  if (frames < n0 + 2 * w)
    return Status::Error(trial.path + ": only " + std::to_string(frames) +
                         " frames; a multipos trial needs a rest period of " +
                         internal::FormatFixed(options.noise_init_s, 1) +
                         " s and holds of " +
                         internal::FormatFixed(options.min_hold_s, 1) + " s");
  std::vector<Prefix> prefixes;
  prefixes.reserve(channels.size());
  std::vector<double> noise;
  for (const std::string& c : channels) {
    if (!trial.Has(c)) return Status::Error(trial.path + ": no column " + c);
    const std::vector<double>& v = trial.Column(c);
    prefixes.emplace_back(v);
    // A noise-free channel (σ = 0) would make every window "moving": floor at 1e-9 of
    // its level (far below any real ADC's step).
    noise.push_back(std::max(NoiseOver(v, 0, n0), 1e-9 * (std::abs(v[0]) + 1e-9)));
  }
  std::vector<const Prefix*> p;
  for (const Prefix& x : prefixes) p.push_back(&x);
  std::vector<Hold> holds;
  for (int pass = 0; pass < 2; ++pass) {
    holds = FindHolds(trial, p, noise, w, min_frames, options.threshold);
    if (holds.empty() || holds.front().start > n0)
      return Status::Error(trial.path + ": does not start at rest (no still " +
                           internal::FormatFixed(options.min_hold_s, 1) +
                           " s within the first " +
                           internal::FormatFixed(options.noise_init_s, 1) +
                           " s); a multipos trial starts with the helmet at rest");
    if (pass == 0) {
      // σ over the whole rest period (the first hold) for the final detection.
      for (size_t i = 0; i < channels.size(); ++i) {
        const std::vector<double>& v = trial.Column(channels[i]);
        noise[i] = std::max(NoiseOver(v, holds[0].start, holds[0].end),
                            1e-9 * (std::abs(v[0]) + 1e-9));
      }
    }
  }
  if (noise_out) *noise_out = noise;
  return holds;
}

StatusOr<std::vector<double>> HoldStatistic(const Trial& trial,
                                            const std::vector<std::string>& channels,
                                            const std::vector<double>& noise,
                                            const HoldOptions& options) {
  SHCT_RETURN_IF_ERROR(options.Check());
  if (noise.size() != channels.size() || channels.empty())
    return Status::Error(trial.path + ": hold statistic needs one noise σ per channel");
  const size_t w =
      std::max<size_t>(3, std::lround(options.window_s * trial.sample_rate_hz));
  if (trial.frames() < w) return Status::Error(trial.path + ": shorter than the window");
  std::vector<Prefix> prefixes;
  prefixes.reserve(channels.size());
  for (size_t i = 0; i < channels.size(); ++i) {
    if (!trial.Has(channels[i]))
      return Status::Error(trial.path + ": no column " + channels[i]);
    if (!(noise[i] > 0.0))
      return Status::Error(trial.path + ": noise σ of " + channels[i] + " must be > 0");
    prefixes.emplace_back(trial.Column(channels[i]));
  }
  std::vector<const Prefix*> p;
  for (const Prefix& x : prefixes) p.push_back(&x);
  return WindowStatistic(trial.frames(), p, noise, w);
}

double HoldMean(const std::vector<double>& v, const Hold& hold) {
  double m = 0.0;
  for (size_t f = hold.start; f < hold.end; ++f) m += v[f];
  return m / hold.frames();
}

double HoldNoiseSigma(const std::vector<double>& v, const Hold& hold) {
  return NoiseOver(v, hold.start, hold.end);
}

}  // namespace shct
