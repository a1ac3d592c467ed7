// Broken channels; see health/channel_health.h.
#include "health/channel_health.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>

#include "estimators/robust_statistics.h"

namespace shct {
namespace {

std::string Printf(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// Volts to 0.1 mV (a 16-bit step over 5 V is 76 µV): "2.5013 V".
std::string Volts(double v) { return Printf("%.4f V", v); }
// A small voltage in mV or µV, 3 significant digits: "0.153 mV", "76.3 µV".
std::string SmallVolts(double v) {
  return std::abs(v) >= 1e-3 ? Printf("%.3g mV", v * 1e3) : Printf("%.3g µV", v * 1e6);
}
std::string Ratio(double v) { return Printf("%.2g", v); }

std::string ClassName(const std::string& channel) {
  return ClassifyColumn(channel) == ColumnClass::kGyroscope ? "gyroscopes"
                                                            : "accelerometers";
}

bool Between(double v, double lo, double hi) { return v >= lo && v <= hi; }

void Sanitize(double* v, double fallback) {
  if (!std::isfinite(*v)) *v = fallback;
}
void Sanitize(Eigen::Vector3d* v) {
  if (!v->allFinite()) v->setZero();
}
void SanitizeSensitivity(double* s, Eigen::Vector3d* axis) {
  if (!(std::isfinite(*s) && *s > 0.0)) *s = std::numeric_limits<double>::min();
  if (!axis->allFinite() || !(axis->norm() > 0.0))
    *axis = Eigen::Vector3d::UnitX();
  else
    axis->normalize();
}

}  // namespace

Status ChannelHealthOptions::Check() const {
  const auto bad = [](const std::string& what) {
    return Status::Error("channel health options: " + what);
  };
  if (!(std::isfinite(dead_max_steps) && dead_max_steps >= 0.0))
    return bad("dead_max_steps must be >= 0");
  if (!Between(railed_max_fraction, 0.0, 1.0))
    return bad("railed_max_fraction must be in [0, 1]");
  if (!(std::isfinite(rail_low_v) && std::isfinite(rail_high_v) &&
        rail_low_v < rail_high_v))
    return bad("rail_low_v must be below rail_high_v");
  if (!(std::isfinite(rail_margin_v) && rail_margin_v >= 0.0))
    return bad("rail_margin_v must be >= 0");
  if (!(std::isfinite(max_sensitivity_ratio) &&
        (max_sensitivity_ratio == 0.0 || max_sensitivity_ratio > 1.0)))
    return bad("max_sensitivity_ratio must be > 1 (0: off)");
  if (!(std::isfinite(max_residual_ratio) &&
        (max_residual_ratio == 0.0 || max_residual_ratio > 1.0)))
    return bad("max_residual_ratio must be > 1 (0: off)");
  if (min_siblings < 1) return bad("min_siblings must be >= 1");
  return Status::Ok();
}

std::string FindingText(const ChannelFinding& f) {
  return f.channel + " is " + f.state + " (" + f.detail + ")";
}

std::string ExcludeHint(const std::vector<std::string>& channels) {
  std::string list;
  for (const std::string& c : channels) list += (list.empty() ? "" : ",") + c;
  return std::string(channels.size() == 1 ? "exclude it" : "exclude them") +
         " with --exclude_channels=" + list;
}

Status RefuseBrokenChannels(const std::string& trial,
                            const std::vector<ChannelFinding>& findings,
                            const std::string& consequence) {
  if (findings.empty()) return Status::Ok();
  std::string parts;
  std::vector<std::string> names;
  for (const ChannelFinding& f : findings) {
    parts += (parts.empty() ? "" : ", ") + FindingText(f);
    names.push_back(f.channel);
  }
  return Status::Error(trial + ": " + parts + "; " + consequence + "; " +
                       ExcludeHint(names));
}

void ChannelActivity::AddColumn(const double* v, size_t n, int* at_rail) {
  if (n == 0) return;
  size_t f = 0;
  if (frames_ == 0) {
    at_rail[0] += Add(v[0]);
    f = 1;
  }
  const size_t added = n - f;
  // Add's summary without branches, in two interleaved sets (even, odd samples) so that
  // the min/max chains do not wait on each other; min and max do not depend on the
  // order of the samples, so the result is Add's exactly. |x − last| is Add's d (IEEE
  // subtraction is symmetric); a zero step is no step (+inf).
  constexpr double kNone = std::numeric_limits<double>::infinity();
  double min0 = min_, max0 = max_, step0 = step_;
  double min1 = min_, max1 = max_, step1 = step_;
  double last = last_;
  size_t at_low = 0, at_high = 0;
  const auto rail = [&](double x, int* count) {
    const bool low = x <= low_;
    const bool high = !low & (x >= high_);
    at_low += low;
    at_high += high;
    *count += low | high;
  };
  for (; f + 1 < n; f += 2) {
    const double a = v[f], b = v[f + 1];
    const double da = std::abs(a - last), db = std::abs(b - a);
    step0 = std::min(step0, da > 0.0 ? da : kNone);
    step1 = std::min(step1, db > 0.0 ? db : kNone);
    min0 = std::min(min0, a);
    min1 = std::min(min1, b);
    max0 = std::max(max0, a);
    max1 = std::max(max1, b);
    last = b;
    rail(a, at_rail + f);
    rail(b, at_rail + f + 1);
  }
  if (f < n) {
    const double a = v[f];
    const double da = std::abs(a - last);
    step0 = std::min(step0, da > 0.0 ? da : kNone);
    min0 = std::min(min0, a);
    max0 = std::max(max0, a);
    last = a;
    rail(a, at_rail + f);
  }
  min_ = std::min(min0, min1);
  max_ = std::max(max0, max1);
  step_ = std::min(step0, step1);
  last_ = last;
  at_low_ += at_low;
  at_high_ += at_high;
  frames_ += added;
}

void ChannelActivity::Append(const ChannelActivity& later) {
  if (later.frames_ == 0) return;
  if (frames_ == 0) {
    *this = later;
    return;
  }
  // The step across the seam, as Add would have seen it, then the later steps.
  const double d = later.first_ > last_ ? later.first_ - last_ : last_ - later.first_;
  if (d > 0.0 && d < step_) step_ = d;
  if (later.step_ < step_) step_ = later.step_;
  if (later.min_ < min_) min_ = later.min_;
  if (later.max_ > max_) max_ = later.max_;
  last_ = later.last_;
  frames_ += later.frames_;
  at_low_ += later.at_low_;
  at_high_ += later.at_high_;
}

void TrialChannelCheck::Append(const TrialChannelCheck& later) {
  CHECK_EQ(later.activity_.size(), activity_.size());
  for (size_t k = 0; k < activity_.size(); ++k) activity_[k].Append(later.activity_[k]);
}

void TrialChannelCheck::Reset() {
  activity_.assign(channels_.size(), ChannelActivity(options_));
}

TrialChannelCheck::TrialChannelCheck(std::vector<std::string> channels,
                                     const ChannelHealthOptions& options)
    : channels_(std::move(channels)),
      options_(options),
      activity_(channels_.size(), ChannelActivity(options)) {}

std::vector<ChannelFinding> TrialChannelCheck::Findings(const std::string& trial,
                                                        bool moving) const {
  const size_t n = channels_.size();
  std::vector<ChannelFinding> out;
  std::vector<char> railed(n, 0), still(n, 0);
  for (size_t k = 0; k < n; ++k) {
    const ChannelActivity& a = activity_[k];
    if (a.frames() == 0) continue;
    const size_t at_rail = std::max(a.at_low(), a.at_high());
    const double fraction =
        static_cast<double>(at_rail) / static_cast<double>(a.frames());
    if (fraction > options_.railed_max_fraction) {
      railed[k] = 1;
      const double rail =
          a.at_high() >= a.at_low() ? options_.rail_high_v : options_.rail_low_v;
      out.push_back({channels_[k], kChannelRailed, trial,
                     "at the " + Printf("%g", rail) + " V rail in " +
                         Printf("%.1f", 100.0 * fraction) + " % of " +
                         std::to_string(a.frames()) + " frames"});
      continue;
    }
    // A constant channel has no step (+inf) and peak-to-peak 0.
    still[k] = a.peak_to_peak() <= options_.dead_max_steps * a.step();
  }
  for (size_t k = 0; k < n; ++k) {
    if (!still[k]) continue;
    const ColumnClass cls = ClassifyColumn(channels_[k]);
    size_t siblings = 0, varying = 0;
    for (size_t j = 0; j < n; ++j) {
      if (j == k || railed[j] || activity_[j].frames() == 0 ||
          ClassifyColumn(channels_[j]) != cls)
        continue;
      ++siblings;
      varying += !still[j];
    }
    // Most siblings vary (header), or, without siblings, a trial that moves.
    const bool dead = siblings > 0 ? 2 * varying > siblings : moving;
    if (!dead) continue;
    const ChannelActivity& a = activity_[k];
    const std::string frames = std::to_string(a.frames()) + " frames";
    std::string detail;
    if (a.peak_to_peak() == 0.0) {
      detail = "constant " + Volts(a.first()) + " over " + frames;
    } else {
      detail = "varies by only " + SmallVolts(a.peak_to_peak()) + " peak-to-peak (" +
               Printf("%.0f", a.peak_to_peak() / a.step()) + " steps of " +
               SmallVolts(a.step()) + ") over " + frames;
    }
    out.push_back({channels_[k], kChannelDead, trial, detail});
  }
  // In channel order.
  std::stable_sort(
      out.begin(), out.end(), [&](const ChannelFinding& x, const ChannelFinding& y) {
        const auto ix = std::find(channels_.begin(), channels_.end(), x.channel);
        const auto iy = std::find(channels_.begin(), channels_.end(), y.channel);
        return ix < iy;
      });
  return out;
}

std::vector<ChannelFinding> CheckTrialChannels(const Trial& trial,
                                               const std::vector<std::string>& channels,
                                               const std::string& trial_name,
                                               bool moving,
                                               const ChannelHealthOptions& options) {
  std::vector<std::string> present;
  std::vector<const std::vector<double>*> columns;
  for (const std::string& c : channels) {
    if (!trial.Has(c)) continue;
    present.push_back(c);
    columns.push_back(&trial.Column(c));
  }
  TrialChannelCheck check(present, options);
  for (size_t k = 0; k < columns.size(); ++k)
    for (double v : *columns[k]) check.Add(k, &v, 1);
  return check.Findings(trial_name, moving);
}

std::vector<ChannelFinding> CheckFitPlausibility(
    const std::vector<ChannelFitSummary>& fits,
    const std::string& fit,
    const std::string& unit,
    const std::set<std::string>& skip,
    const ChannelHealthOptions& options) {
  std::vector<ChannelFinding> out;
  std::vector<const ChannelFitSummary*> judged;
  for (const ChannelFitSummary& f : fits)
    if (skip.count(f.channel) == 0) judged.push_back(&f);
  for (const ChannelFitSummary* f : judged) {
    std::vector<double> s, res;
    for (const ChannelFitSummary* g : judged) {
      if (g == f) continue;
      if (std::isfinite(g->sensitivity) && g->sensitivity > 0.0)
        s.push_back(g->sensitivity);
      if (std::isfinite(g->residual_rms_v)) res.push_back(g->residual_rms_v);
    }
    const std::string cls = ClassName(f->channel);
    const double r = options.max_sensitivity_ratio;
    if (r > 0.0 && static_cast<int>(s.size()) >= options.min_siblings) {
      const double median = Median(s);
      const double ratio = f->sensitivity / median;
      if (!Between(ratio, 1.0 / r, r)) {
        out.push_back({f->channel, kChannelImplausible, "",
                       "sensitivity " + Printf("%.3g", f->sensitivity) + " " + unit +
                           " in the " + fit + " is " + Ratio(ratio) +
                           "× the median of the other " + std::to_string(s.size()) + " " +
                           cls + " (" + Printf("%.3g", median) + "); expected within [" +
                           Ratio(1.0 / r) + ", " + Ratio(r) + "]×"});
        continue;
      }
    }
    const double rr = options.max_residual_ratio;
    if (rr > 0.0 && std::isfinite(f->residual_rms_v) &&
        static_cast<int>(res.size()) >= options.min_siblings) {
      const double median = Median(res);
      if (median > 0.0 && f->residual_rms_v > rr * median) {
        out.push_back({f->channel, kChannelImplausible, "",
                       "fit residual " + SmallVolts(f->residual_rms_v) + " rms in the " +
                           fit + " is " + Printf("%.0f", f->residual_rms_v / median) +
                           "× the median of the other " + std::to_string(res.size()) +
                           " " + cls + " (" + SmallVolts(median) + "); expected below " +
                           Printf("%g", rr) + "×"});
      }
    }
  }
  return out;
}

void ChannelHealthLog::Add(const std::vector<ChannelFinding>& findings) {
  for (const ChannelFinding& f : findings) {
    findings_.push_back(f);
    marked_.insert(f.channel);
  }
}

void ChannelHealthLog::Apply(Calibration* c,
                             Provenance* provenance,
                             Warnings* warnings) const {
  std::map<std::string, const ChannelFinding*> first;
  std::vector<const ChannelFinding*> order;
  for (const ChannelFinding& f : findings_) {
    if (first.emplace(f.channel, &f).second) order.push_back(&f);
  }
  const auto mark = [&](const std::string& channel) -> std::optional<ChannelHealth> {
    auto it = first.find(channel);
    if (it == first.end()) return std::nullopt;
    return ChannelHealth{it->second->state, command_, it->second->trial,
                         it->second->detail};
  };
  for (AccelerometerCalibration& a : c->accelerometers) {
    a.health = mark(a.channel);
    if (!a.health) continue;
    SanitizeSensitivity(&a.sensitivity, &a.axis);
    Sanitize(&a.offset, 0.0);
    Sanitize(&a.position_mm);
    if (a.std && !(std::isfinite(a.std->sensitivity) && std::isfinite(a.std->axis_deg) &&
                   std::isfinite(a.std->offset) &&
                   (!a.std->position_mm || a.std->position_mm->allFinite())))
      a.std.reset();
  }
  for (GyroscopeCalibration& g : c->gyroscopes) {
    g.health = mark(g.channel);
    if (!g.health) continue;
    SanitizeSensitivity(&g.sensitivity, &g.axis);
    Sanitize(&g.offset, 0.0);
    if (g.std && !(std::isfinite(g.std->sensitivity) && std::isfinite(g.std->axis_deg) &&
                   std::isfinite(g.std->offset)))
      g.std.reset();
  }
  for (const ChannelFinding& f : findings_)
    provenance->AddChannelHealth(f.channel, f.state, f.trial, f.detail);
  for (const ChannelFinding* f : order) {
    const std::string w = (f->trial.empty() ? command_ : f->trial) + ": " +
                          FindingText(*f) + "; marked " + f->state +
                          " in the output (its values are not a calibration); " +
                          ExcludeHint({f->channel});
    provenance->AddWarning(w);
    if (warnings == nullptr) continue;
    const bool seen = std::any_of(warnings->begin(), warnings->end(),
                                  [&](const Warning& x) { return x.message == w; });
    if (!seen) warnings->push_back({w});
  }
}

namespace {

std::string MarkSource(const ChannelHealth& h, bool with_detail) {
  std::string src = h.command;
  if (!h.trial.empty()) src += (src.empty() ? "" : ", ") + h.trial;
  if (with_detail && !h.detail.empty()) src += (src.empty() ? "" : ": ") + h.detail;
  return src.empty() ? "" : " (" + src + ")";
}

}  // namespace

Status RefuseMarkedChannels(const Calibration& c) {
  const auto marks = c.MarkedChannels();
  if (marks.empty()) return Status::Ok();
  std::string parts;
  std::vector<std::string> names;
  for (const auto& [channel, h] : marks) {
    parts += (parts.empty() ? "" : ", ") + channel + " is marked " + h.state +
             MarkSource(h, false);
    names.push_back(channel);
  }
  return Status::Error((c.path.empty() ? std::string("calibration") : c.path) + ": " +
                       parts + "; " + ExcludeHint(names));
}

std::string MarkedChannelLine(const std::string& file,
                              const std::string& channel,
                              const ChannelHealth& health) {
  return file + ": " + channel + " is marked " + health.state + MarkSource(health, true);
}

std::vector<std::string> MarkedChannelLines(const Calibration& c) {
  std::vector<std::string> out;
  const std::string name = c.path.empty() ? std::string("calibration") : c.path;
  for (const auto& [channel, h] : c.MarkedChannels())
    out.push_back(MarkedChannelLine(name, channel, h));
  return out;
}

}  // namespace shct
