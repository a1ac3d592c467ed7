// Shared trial checks (SPEC §5.1); see io/trial_checks.h.
#include "io/trial_checks.h"

#include <algorithm>
#include <charconv>
#include <unordered_map>
#include <unordered_set>

namespace shct {

namespace internal {

std::string FormatNumber(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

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

bool TimeChecker::Fail(size_t frame, double t, TimeIssue* issue) const {
  issue->frame = frame;
  issue->what = "expected t strictly increasing, found t = " + FormatNumber(t) +
                " s at frame " + std::to_string(frame) +
                " after t = " + FormatNumber(last_t_) + " s";
  return false;
}

bool TimeChecker::Overflow(size_t frame, double t, TimeIssue* issue) const {
  issue->frame = frame;
  issue->what = "expected a finite sampling interval, found t = " + FormatNumber(t) +
                " s at frame " + std::to_string(frame) +
                " after t = " + FormatNumber(last_t_) + " s";
  return false;
}

bool TimeChecker::Jitter(size_t frame, double dt, TimeIssue* issue) const {
  issue->frame = frame;
  const double off = std::fabs(dt - nominal_dt_) / nominal_dt_;
  issue->what = "expected uniform sampling: the interval before frame " +
                std::to_string(frame) + " is " + FormatNumber(dt) +
                " s, off the nominal " + FormatNumber(nominal_dt_) + " s by " +
                FormatNumber(off * 100.0) + "%, more than the tolerance of " +
                FormatNumber(tolerance_ * 100.0) +
                "% (max_jitter_fraction = " + FormatNumber(tolerance_) + ")";
  return false;
}

bool TimeChecker::SetNominal(TimeIssue* issue) {
  std::vector<double> dt(head_.size() - 1);
  for (size_t k = 1; k < head_.size(); ++k) dt[k - 1] = head_[k] - head_[k - 1];
  std::vector<double> sorted = dt;
  const size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + mid, sorted.end());
  nominal_dt_ = sorted[mid];
  have_nominal_ = true;
  head_.clear();
  head_.shrink_to_fit();
  for (size_t k = 0; k < dt.size(); ++k) {
    if (std::fabs(dt[k] - nominal_dt_) > tolerance_ * nominal_dt_)
      return Jitter(k + 1, dt[k], issue);
  }
  return true;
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
