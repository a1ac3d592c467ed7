// Rest trials: at rest and long enough; see health/rest_check.h.
#include "health/rest_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "estimators/noise_statistics.h"

namespace shct {
namespace {

Status Bad(const std::string& what) { return Status::Error("rest check: " + what); }

// Three significant digits, no exponent: "41.2", "0.400", "103".
std::string Sig3(double x) {
  if (!std::isfinite(x) || x == 0.0) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", x);
    return b;
  }
  const int decimals =
      std::max(0, 2 - static_cast<int>(std::floor(std::log10(std::abs(x)))));
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, x);
  return b;
}

std::string Ratio(double r) {
  char b[32];
  std::snprintf(b, sizeof b, r >= 10.0 ? "%.0f×" : "%.2f×", r);
  return b;
}

std::string Name(const Trial& t) { return t.path.empty() ? "rest trial" : t.path; }

}  // namespace

Status RestCheckOptions::Check() const {
  if (!(max_offset_se_fraction > 0.0 && max_offset_se_fraction <= 1.0))
    return Bad("max_offset_se_fraction must be in (0, 1]");
  if (!(max_noise_ratio >= 1.0) || !std::isfinite(max_noise_ratio))
    return Bad(
        "max_noise_ratio (--rest_max_noise_ratio) must be a finite number >= 1 "
        "(a still channel gives about 1)");
  if (!(false_alarm_sigmas > 0.0) || !std::isfinite(false_alarm_sigmas))
    return Bad("false_alarm_sigmas must be > 0");
  SHCT_RETURN_IF_ERROR(attitude.Check());
  return Status::Ok();
}

size_t RestCheckOptions::MinFrames() const {
  // ⌈1/f²⌉, with a hair of slack so that f = 0.1 gives 100, not 101 from round-off.
  const double n = 1.0 / (max_offset_se_fraction * max_offset_se_fraction);
  return static_cast<size_t>(std::ceil(n - 1e-9));
}

double RestCheckOptions::MaxRatio(size_t frames) const {
  const double slack = false_alarm_sigmas / std::sqrt(static_cast<double>(frames));
  // Below N = z² frames the white-noise bound is infinite: nothing could be refused,
  // but such trials are refused for their length first.
  const double white = slack < 1.0 ? 1.0 / std::sqrt(1.0 - slack)
                                   : std::numeric_limits<double>::infinity();
  return std::max(max_noise_ratio, white);
}

StatusOr<std::vector<RestChannelStats>> MeasureRestTrial(
    const Trial& rest, const std::vector<std::string>& channels) {
  std::vector<RestChannelStats> out;
  out.reserve(channels.size());
  for (const std::string& ch : channels) {
    if (!rest.Has(ch)) {
      return Status::Error(Name(rest) + ": no column '" + ch +
                           "' (the rest trial must hold every channel used)");
    }
    const std::vector<double>& column = rest.Column(ch);
    const Eigen::Map<const Eigen::VectorXd> v(column.data(),
                                              static_cast<Eigen::Index>(column.size()));
    RestChannelStats s;
    s.channel = ch;
    const double q = SmallestStep(v);
    // No Δv ≠ 0: the channel never varies (its computed std would be round-off of the
    // mean, ~1e-16 V); all stay 0.
    if (std::isfinite(q)) {
      s.std_v = SpreadSigma(v);
      s.difference_v = std::max(DifferenceSpreadSigma(v), 0.5 * q);  // q/2 floor, header
      s.ratio = s.std_v / s.difference_v;
      s.noise_v = RestNoiseSigma(v);
    }
    out.push_back(s);
  }
  return out;
}

Status CheckRestTrial(const Trial& rest,
                      const std::vector<std::string>& channels,
                      const RestCheckOptions& options,
                      std::vector<RestChannelStats>* stats) {
  SHCT_RETURN_IF_ERROR(options.Check());
  const size_t n = rest.frames();
  const size_t need = options.MinFrames();
  if (n < need) {
    char b[64];
    std::snprintf(b, sizeof b, "%.2f", options.max_offset_se_fraction);
    return Status::Error(Name(rest) + ": only " + std::to_string(n) +
                         " frame(s) at rest; at least " + std::to_string(need) +
                         " are needed so that the offsets' standard error σ/√N is at "
                         "most " +
                         b + " σ of the noise (record a longer rest trial)");
  }
  StatusOr<std::vector<RestChannelStats>> measured = MeasureRestTrial(rest, channels);
  if (!measured.ok()) return measured.status();
  const double limit = options.MaxRatio(n);
  std::vector<const RestChannelStats*> moving;
  for (const RestChannelStats& s : *measured)
    if (s.ratio > limit) moving.push_back(&s);
  if (stats != nullptr) *stats = *measured;
  if (moving.empty()) return Status::Ok();
  std::sort(moving.begin(), moving.end(),
            [](const RestChannelStats* a, const RestChannelStats* b) {
              return a->ratio > b->ratio;
            });
  const RestChannelStats& w = *moving.front();
  std::string msg = Name(rest) + ": not at rest: " + w.channel + " varies " +
                    Sig3(1e3 * w.std_v) + " mV rms, " + Ratio(w.ratio) +
                    " its noise of " + Sig3(1e3 * w.difference_v) +
                    " mV (std(Δv)/√2 from frame to frame; a still channel stays below " +
                    Ratio(limit) + " at " + std::to_string(n) + " frames)";
  const size_t named = std::min<size_t>(moving.size(), 4);
  if (moving.size() > 1) {
    msg += "; also";
    for (size_t k = 1; k < named; ++k)
      msg += std::string(k > 1 ? "," : "") + " " + moving[k]->channel + " " +
             Ratio(moving[k]->ratio);
    if (moving.size() > named)
      msg += " and " + std::to_string(moving.size() - named) + " more channel(s)";
  }
  return Status::Error(msg);
}

}  // namespace shct
