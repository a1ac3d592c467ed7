#pragma once
// Internal to io/: the checks that the CSV and the .mat trial readers share (SPEC §5.1),
// so that both accept and reject the same trials and word their findings alike. The
// CSV reader feeds them row by row while parsing; the .mat reader column by column.
//   ColumnPlan        which columns are kept, their class, what is checked on each;
//   TimeChecker       `t` strictly increasing and uniformly sampled;
//   SaturationTracker acc_/gyro_ samples at an ADC rail, as frame ranges;
//   GapTracker        marker gaps longer than long_gap_s, as frame ranges.
// Frames are 0-based indices into Trial::columns.

#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/status.h"
#include "core/trial.h"
#include "io/trial_reader.h"

namespace shct::internal {

// What is done with each column of a trial file.
struct ColumnPlan {
  std::vector<int> kept_of_source;   // per source column: index among kept, or -1
  std::vector<std::string> names;    // kept names, in source order
  std::vector<ColumnClass> classes;  // per kept column
  std::vector<char> may_gap;         // per kept column: NaN allowed (marker coordinate)
  std::vector<int> rail;             // per kept column: saturation tracker, or -1
  std::vector<int> marker;           // per kept column: marker (gap tracker), or -1
  std::vector<std::string> rail_names;    // per saturation tracker: its column
  std::vector<std::string> marker_names;  // per gap tracker: the marker's name
  std::vector<std::string> ignored;       // source columns not kept
  int time = -1;                          // kept index of `t`
};

// Builds the plan for the source columns `names`, renamed by options.column_labels
// (a source column labelled as a mapping's value is planned under its key). Errors (empty or duplicated name,
// missing `t`, missing required columns) are prefixed by where[i] (the location of
// source column i) or by header_where for the file-level ones.
Status PlanColumns(const std::vector<std::string>& names,
                   const TrialReadOptions& options,
                   const std::vector<std::string>& where,
                   const std::string& header_where,
                   ColumnPlan* plan);

// The "ignoring unknown column(s)" warning, if any column was skipped.
void AppendIgnoredWarning(const std::string& file,
                          const ColumnPlan& plan,
                          Warnings* warnings);

struct TimeIssue {
  size_t frame = 0;  // the frame whose `t` is wrong
  std::string what;  // the message without location
};

// `t` of frame k must exceed that of frame k − 1, and |dt_k − dt_nominal| must stay
// within max_jitter_fraction · dt_nominal. dt_nominal is the median of the first
// kHeadIntervals intervals, so it is known after kHeadIntervals + 1 frames (or at the
// end, for shorter trials); the head frames are checked when it becomes known, so an
// issue may then concern an earlier frame.
class TimeChecker {
 public:
  static constexpr size_t kHeadIntervals = 64;

  explicit TimeChecker(double max_jitter_fraction) : tolerance_(max_jitter_fraction) {}

  // Adds frame frames() at time t. False (and *issue) when a check fails.
  bool Add(double t, TimeIssue* issue) {
    const size_t frame = frames_++;
    if (frame == 0) {
      first_t_ = t;
    } else {
      if (!(t > last_t_)) return Fail(frame, t, issue);
      const double dt = t - last_t_;
      if (!std::isfinite(dt)) return Overflow(frame, t, issue);
      if (have_nominal_) {
        if (std::fabs(dt - nominal_dt_) > tolerance_ * nominal_dt_)
          return Jitter(frame, dt, issue);
      }
    }
    last_t_ = t;
    if (!have_nominal_) {
      head_.push_back(t);
      if (head_.size() == kHeadIntervals + 1) return SetNominal(issue);
    }
    return true;
  }
  // End of data: sets the nominal interval of a short trial and checks it.
  bool Finish(TimeIssue* issue) {
    if (!have_nominal_ && head_.size() >= 2) return SetNominal(issue);
    return true;
  }

  size_t frames() const { return frames_; }
  bool has_nominal() const { return have_nominal_; }
  double nominal_dt() const { return nominal_dt_; }
  // (t_last − t_first) / (frames − 1); 0 with fewer than 2 frames.
  double mean_dt() const {
    if (frames_ < 2) return 0.0;
    const double n = static_cast<double>(frames_ - 1);
    const double span = last_t_ - first_t_;
    // Each interval is finite, but their sum may not be (t from −1e308 to 1e308).
    return std::isfinite(span) ? span / n : last_t_ / n - first_t_ / n;
  }

 private:
  bool Fail(size_t frame, double t, TimeIssue* issue) const;
  bool Overflow(size_t frame, double t, TimeIssue* issue) const;
  bool Jitter(size_t frame, double dt, TimeIssue* issue) const;
  bool SetNominal(TimeIssue* issue);

  double tolerance_;
  size_t frames_ = 0;
  double first_t_ = 0.0, last_t_ = 0.0;
  bool have_nominal_ = false;
  double nominal_dt_ = 0.0;
  std::vector<double> head_;
};

// Contiguous frame ranges; the first kMaxListed are kept, all are counted.
class RunList {
 public:
  static constexpr size_t kMaxListed = 10;
  void Add(size_t first, size_t last);
  bool empty() const { return count_ == 0; }
  void Clear() { *this = RunList(); }
  // "120–180, 300–301" (en dash), then "… and 5 more (812 frames in all)" if capped.
  std::string Format() const;

 private:
  std::vector<std::pair<size_t, size_t>> listed_;
  size_t count_ = 0, frames_ = 0;
};

// A channel at an ADC rail: samples ≤ rail_low + margin or ≥ rail_high − margin.
class SaturationTracker {
 public:
  SaturationTracker(double low_threshold, double high_threshold)
      : low_(low_threshold), high_(high_threshold) {}
  void Add(size_t frame, double v) {
    const int s = v <= low_ ? 1 : (v >= high_ ? 2 : 0);
    if (s != state_) Transition(frame, s);
  }
  // Closes an open run at the end of the data (frames = number of frames).
  void Finish(size_t frames) { Transition(frames, 0); }
  RunList& low() { return low_runs_; }
  RunList& high() { return high_runs_; }

 private:
  void Transition(size_t frame, int state);
  double low_, high_;
  int state_ = 0;  // 0 none, 1 at the low rail, 2 at the high rail
  size_t start_ = 0;
  RunList low_runs_, high_runs_;
};

// Gaps of one marker (a frame is a gap if any of its coordinates is NaN). A gap lasts
// from the last frame the marker was seen (or the gap's first frame, at the start of
// the trial) to the next frame it is seen (or the last frame of the trial).
class GapTracker {
 public:
  explicit GapTracker(double long_gap_s) : long_gap_s_(long_gap_s) {}
  void Add(size_t frame, double t, bool gap) {
    if (gap) {
      if (!in_gap_) {
        in_gap_ = true;
        start_ = frame;
        if (!seen_) seen_t_ = t;
      }
    } else {
      if (in_gap_) Close(frame - 1, t);
      seen_ = true;
      seen_t_ = t;
    }
  }
  // End of data: `frames` frames, the last at time t_last.
  void Finish(size_t frames, double t_last) {
    if (in_gap_) Close(frames - 1, t_last);
  }
  RunList& runs() { return runs_; }

 private:
  void Close(size_t last, double t_end) {
    if (t_end - seen_t_ > long_gap_s_) runs_.Add(start_, last);
    in_gap_ = false;
  }
  double long_gap_s_;
  bool in_gap_ = false, seen_ = false;
  size_t start_ = 0;
  double seen_t_ = 0.0;
  RunList runs_;
};

// Per-trial trackers, built from a plan.
struct Trackers {
  Trackers(const ColumnPlan& plan, const TrialReadOptions& options);
  // Closes the runs still open at the end of the data.
  void Finish(size_t frames, double t_last);
  // Warnings for the runs found so far (then forgotten).
  void TakeWarnings(const std::string& file,
                    const ColumnPlan& plan,
                    const TrialReadOptions& options,
                    Warnings* warnings);

  std::vector<SaturationTracker> saturation;
  std::vector<GapTracker> gaps;
};

// Number formatting for messages: shortest round-trip representation.
std::string FormatNumber(double v);

// Text from a file for a one-line message: control characters shown as '?'.
std::string Printable(std::string_view text);

}  // namespace shct::internal
