// Shared trial checks (SPEC §5.1); see io/trial_checks.h.
#include "io/trial_checks.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <unordered_map>
#include <unordered_set>

namespace shct {

namespace internal {

std::string Printable(std::string_view text) {
  std::string s(text);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return s;
}

namespace {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) {
    if (!s.empty()) s += ", ";
    s += Printable(n);
  }
  return s;
}

// "H1" for "H1_x"; the caller knows the name is a marker coordinate.
std::string MarkerOf(const std::string& coordinate) {
  return coordinate.substr(0, coordinate.size() - 2);
}

}  // namespace

Status PlanColumns(const std::vector<std::string>& source_names,
                   const TrialReadOptions& options,
                   const std::vector<std::string>& where,
                   const std::string& header_where,
                   ColumnPlan* plan) {
  *plan = ColumnPlan();
  // The name mapping (TrialReadOptions::column_labels): file label → project name.
  std::vector<std::string> names = source_names;
  if (!options.column_labels.empty()) {
    std::unordered_map<std::string, std::string> ours;
    for (const auto& [name, label] : options.column_labels) ours.emplace(label, name);
    for (std::string& n : names) {
      auto it = ours.find(n);
      if (it != ours.end()) n = it->second;
    }
  }
  std::unordered_map<std::string, size_t> first_seen;
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].empty())
      return Status::Error(where[i] + ": expected a column name, found an empty field");
    const auto [it, inserted] = first_seen.emplace(names[i], i);
    if (!inserted) {
      return Status::Error(where[i] + ": duplicated column name '" + Printable(names[i]) +
                           "' (first as field " + std::to_string(it->second + 1) + ")");
    }
  }
  if (first_seen.count("t") == 0)
    return Status::Error(header_where + ": missing column 't' (time, s)");
  std::vector<std::string> missing;
  for (const std::string& r : options.required_columns)
    if (first_seen.count(r) == 0) missing.push_back(r);
  if (!missing.empty()) {
    return Status::Error(header_where + ": missing required column(s) " +
                         JoinNames(missing));
  }

  std::unordered_set<std::string> keep;
  const bool keep_all = options.wanted_columns.empty();
  if (!keep_all) {
    keep.insert("t");
    keep.insert(options.wanted_columns.begin(), options.wanted_columns.end());
    keep.insert(options.required_columns.begin(), options.required_columns.end());
  }
  const std::unordered_set<std::string> finite(options.finite_columns.begin(),
                                               options.finite_columns.end());
  std::unordered_map<std::string, int> marker_index;
  plan->kept_of_source.assign(names.size(), -1);
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& name = names[i];
    if (!keep_all && keep.count(name) == 0) {
      if (std::find(options.silent_columns.begin(), options.silent_columns.end(), name) ==
          options.silent_columns.end())
        plan->ignored.push_back(name);
      continue;
    }
    const int k = static_cast<int>(plan->names.size());
    plan->kept_of_source[i] = k;
    plan->names.push_back(name);
    const ColumnClass c = ClassifyColumn(name);
    plan->classes.push_back(c);
    const bool may_gap = ColumnMayHaveGaps(c) && finite.count(name) == 0;
    plan->may_gap.push_back(may_gap ? 1 : 0);
    if (c == ColumnClass::kTime) plan->time = k;
    if (c == ColumnClass::kAccelerometer || c == ColumnClass::kGyroscope) {
      plan->rail.push_back(static_cast<int>(plan->rail_names.size()));
      plan->rail_names.push_back(name);
    } else {
      plan->rail.push_back(-1);
    }
    if (may_gap) {
      const std::string marker = MarkerOf(name);
      const auto [it, inserted] =
          marker_index.emplace(marker, static_cast<int>(plan->marker_names.size()));
      if (inserted) plan->marker_names.push_back(marker);
      plan->marker.push_back(it->second);
    } else {
      plan->marker.push_back(-1);
    }
  }
  return Status::Ok();
}

void AppendIgnoredWarning(const std::string& file,
                          const ColumnPlan& plan,
                          Warnings* warnings) {
  if (plan.ignored.empty() || warnings == nullptr) return;
  warnings->push_back({file + ": ignoring unknown column(s) " + JoinNames(plan.ignored)});
}

std::string TimeChecker::Stamp(double t, double scale) const {
  if (!(scale > 0.0) || !std::isfinite(scale) || !(std::fabs(t) < 1e15))
    return FormatNumber(t);
  // Two decimals below the interval's: a few % of it (0.01 s → 4 decimals). Rounded
  // log, so that an interval of 9.999 ms prints as one of 10 ms does.
  const int decimals =
      std::clamp(static_cast<int>(std::lround(-std::log10(scale))) + 2, 0, 12);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, t);
  return buf;
}

std::string TimeChecker::ToleranceText(const char* of) const {
  return "\u00b1" + FormatPercent(tolerance_) + " of an interval" + of +
         " (max_time_jitter = " + FormatNumber(tolerance_) + ")";
}

bool TimeChecker::NotIncreasing(size_t frame, double t, TimeIssue* issue) const {
  issue->frame = frame;
  const std::string at = Stamp(t, last_dt_) + " s at frame " + std::to_string(frame);
  if (t == last_t_) {
    issue->what = "repeated timestamp: t = " + at + ", the same as frame " +
                  std::to_string(frame - 1) + "; expected t strictly increasing";
  } else {
    issue->what = "timestamps go backwards: t = " + at + " is " +
                  FormatDuration(last_t_ - t) +
                  " before t = " + Stamp(last_t_, last_dt_) + " s of frame " +
                  std::to_string(frame - 1) + "; expected t strictly increasing";
  }
  return false;
}

bool TimeChecker::Overflow(size_t frame, double t, TimeIssue* issue) const {
  issue->frame = frame;
  issue->what = "expected a finite sampling interval, found t = " + FormatNumber(t) +
                " s at frame " + std::to_string(frame) +
                " after t = " + FormatNumber(last_t_) + " s";
  return false;
}

// An interval of a sample-index ambiguity or worse (dt ≥ 1.5 T: at least one sample's
// worth missing; dt ≤ 0.5 T: an extra sample), said as such.
bool TimeChecker::Break(
    size_t frame, double t, double dt, double nominal, TimeIssue* issue) const {
  issue->frame = frame;
  char ratio[32];
  std::snprintf(ratio, sizeof ratio, "%.2f", dt / nominal);
  const bool gap = dt > nominal;
  issue->what = std::string(gap ? "gap in the timestamps" : "timestamps too close") +
                ": t = " + Stamp(t, nominal) + " s at frame " + std::to_string(frame) +
                " is " + ratio + " intervals after the previous sample (nominal " +
                FormatDuration(nominal, 4) +
                "); expected one interval, each timestamp within " +
                ToleranceText(" of the uniform grid") + "; " +
                (gap ? "missing samples (or a lower rate)?"
                     : "duplicated samples (or a higher rate)?");
  return false;
}

bool TimeChecker::OffGrid(size_t frame,
                          double t,
                          double dt,
                          double deviation,
                          double interval,
                          bool in_head,
                          TimeIssue* issue) const {
  if (!in_head && (dt >= 1.5 * interval || dt <= 0.5 * interval))
    return Break(frame, t, dt, interval, issue);
  issue->frame = frame;
  const std::string against =
      in_head ? "the grid fitted to the first " + std::to_string(head_.size()) + " frames"
              : "the grid of the frames before it";
  issue->what = "timestamp off the uniform grid: t = " + Stamp(t, interval) +
                " s at frame " + std::to_string(frame) + " is " +
                FormatDurationLike(std::fabs(deviation), interval) + " (" +
                FormatPercent(std::fabs(deviation) / interval) + " of an interval) " +
                (deviation > 0.0 ? "later" : "earlier") + " than " + against +
                " predicts (nominal " + FormatDuration(interval, 4) +
                "); expected within " + ToleranceText("") +
                "; stamping jitter beyond the tolerance, or a change of rate?";
  return false;
}

bool TimeChecker::SetNominal(TimeIssue* issue) {
  const size_t n = head_.size();
  std::vector<double> dt(n - 1);
  for (size_t k = 1; k < n; ++k) dt[k - 1] = head_[k] - head_[k - 1];
  std::vector<double> sorted = dt;
  const size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + mid, sorted.end());
  t0_dt_ = sorted[mid];
  // Breaks first: they are what bends the head's fit (see the class comment).
  const double break_limit = std::max(0.5, 2.0 * tolerance_) * t0_dt_;
  for (size_t k = 1; k < n; ++k)
    if (std::fabs(dt[k - 1] - t0_dt_) > break_limit)
      return Break(k, head_[k], dt[k - 1], t0_dt_, issue);
  std::vector<double> r(n, 0.0);
  for (size_t k = 1; k < n; ++k) r[k] = r[k - 1] + (dt[k - 1] - t0_dt_);
  for (size_t k = 0; k < n; ++k) {
    fit_.Add(static_cast<double>(k), r[k]);
    grid_.Add(static_cast<double>(k), r[k]);
  }
  // The head's frames against their own fit: the worst one is named (a stamp moved
  // off the grid pulls the fit towards it, so that frames near it may be off too, but
  // less: the one furthest from the fit is the culprit).
  const double interval = t0_dt_ + grid_.slope();
  size_t worst = 0;
  double worst_deviation = 0.0;
  for (size_t k = 0; k < n; ++k) {
    const double deviation = r[k] - grid_.At(static_cast<double>(k));
    if (std::fabs(deviation) > std::fabs(worst_deviation)) {
      worst = k;
      worst_deviation = deviation;
    }
  }
  if (std::fabs(worst_deviation) > tolerance_ * interval) {
    return OffGrid(worst, head_[worst], worst > 0 ? dt[worst - 1] : interval,
                   worst_deviation, interval, /*in_head=*/true, issue);
  }
  max_deviation_ = std::fabs(worst_deviation);
  r_ = r[n - 1];
  have_nominal_ = true;
  head_.clear();
  head_.shrink_to_fit();
  return true;
}

double TimeChecker::nominal_dt() const {
  const double fitted = t0_dt_ + fit_.slope();
  if (std::isfinite(fitted) && fitted > 0.0) return fitted;
  // Only with an infinite tolerance can r overflow; then the mean interval, computed so
  // that a finite span of infinite sum (t from −1e308 to 1e308) stays finite.
  const double n = static_cast<double>(frames_ - 1);
  const double span = last_t_ - first_t_;
  return std::isfinite(span) ? span / n : last_t_ / n - first_t_ / n;
}

TrialTiming TimeChecker::Timing() const {
  TrialTiming timing;
  if (!have_nominal_ || frames_ < 2) return timing;
  timing.nominal_interval_s = nominal_dt();
  timing.nominal_rate_hz = 1.0 / timing.nominal_interval_s;
  timing.jitter_rms_s =
      std::sqrt(fit_.ResidualSumOfSquares() / static_cast<double>(frames_));
  timing.jitter_max_s = max_deviation_;
  timing.interval_min_s = min_dt_;
  timing.interval_max_s = max_dt_;
  return timing;
}

std::string FormatTimingText(const TrialTiming& timing) {
  const double nominal = timing.nominal_interval_s;
  return "nominal " + FormatDuration(nominal, 6) + " (" +
         FormatSignificant(timing.nominal_rate_hz, 6) + " Hz), intervals " +
         FormatDurationRange(timing.interval_min_s, timing.interval_max_s) + ", jitter " +
         FormatDurationLike(timing.jitter_rms_s, nominal) + " rms, " +
         FormatDurationLike(timing.jitter_max_s, nominal) + " max (" +
         FormatPercent(timing.jitter_max_s / nominal) + " of an interval)";
}

void AppendTimingWarning(const std::string& file,
                         const TrialTiming& timing,
                         Warnings* warnings) {
  // 1 % of an interval: what the former strict check accepted, so trials read as
  // before stay silent, as do timestamps rounded when written (t = k/fs printed to
  // 0.1 µs at 1 kHz deviates by 0.005 %); host stamping is well above it.
  constexpr double kWarnFraction = 0.01;
  const double nominal = timing.nominal_interval_s;
  if (warnings == nullptr || !(nominal > 0.0) || !std::isfinite(timing.jitter_max_s) ||
      !(timing.jitter_max_s > kWarnFraction * nominal))
    return;
  warnings->push_back({file + ": host-stamped timestamps: intervals " +
                       FormatDurationRange(timing.interval_min_s, timing.interval_max_s) +
                       " around the nominal " + FormatDuration(nominal, 6) + " (" +
                       FormatSignificant(timing.nominal_rate_hz, 6) + " Hz), jitter " +
                       FormatDurationLike(timing.jitter_rms_s, nominal) + " rms, " +
                       FormatDurationLike(timing.jitter_max_s, nominal) + " max (" +
                       FormatPercent(timing.jitter_max_s / nominal) +
                       " of an interval); read at the nominal rate"});
}

void RunList::Add(size_t first, size_t last) {
  ++count_;
  frames_ += last - first + 1;
  if (listed_.size() < kMaxListed) listed_.emplace_back(first, last);
}

std::string RunList::Format() const {
  std::string s;
  for (const auto& [a, b] : listed_) {
    if (!s.empty()) s += ", ";
    s += std::to_string(a);
    if (b != a) s += "\u2013" + std::to_string(b);
  }
  if (count_ > listed_.size()) {
    s += " and " + std::to_string(count_ - listed_.size()) + " more (" +
         std::to_string(frames_) + " frames in all)";
  }
  return s;
}

void SaturationTracker::Transition(size_t frame, int state) {
  if (state_ == 1) low_runs_.Add(start_, frame - 1);
  if (state_ == 2) high_runs_.Add(start_, frame - 1);
  state_ = state;
  start_ = frame;
}

Trackers::Trackers(const ColumnPlan& plan, const TrialReadOptions& options) {
  saturation.reserve(plan.rail_names.size());
  for (size_t i = 0; i < plan.rail_names.size(); ++i)
    saturation.emplace_back(options.rail_low_v + options.rail_margin_v,
                            options.rail_high_v - options.rail_margin_v);
  gaps.assign(plan.marker_names.size(), GapTracker(options.long_gap_s));
}

void Trackers::Finish(size_t frames, double t_last) {
  for (SaturationTracker& s : saturation) s.Finish(frames);
  for (GapTracker& g : gaps) g.Finish(frames, t_last);
}

void Trackers::TakeWarnings(const std::string& file,
                            const ColumnPlan& plan,
                            const TrialReadOptions& options,
                            Warnings* warnings) {
  for (size_t i = 0; i < saturation.size(); ++i) {
    RunList* runs[2] = {&saturation[i].low(), &saturation[i].high()};
    const double rail[2] = {options.rail_low_v, options.rail_high_v};
    for (int r = 0; r < 2; ++r) {
      if (runs[r]->empty()) continue;
      if (warnings != nullptr) {
        warnings->push_back({file + ": " + Printable(plan.rail_names[i]) +
                             " saturated at " + FormatNumber(rail[r]) + " V in frames " +
                             runs[r]->Format()});
      }
      runs[r]->Clear();
    }
  }
  for (size_t i = 0; i < gaps.size(); ++i) {
    if (gaps[i].runs().empty()) continue;
    if (warnings != nullptr) {
      warnings->push_back({file + ": marker " + Printable(plan.marker_names[i]) +
                           " missing for longer than " +
                           FormatNumber(options.long_gap_s) + " s in frames " +
                           gaps[i].runs().Format()});
    }
    gaps[i].runs().Clear();
  }
}

}  // namespace internal
}  // namespace shct
