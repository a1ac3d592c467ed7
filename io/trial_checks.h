#pragma once
// Internal to io/: the checks that the CSV and the .mat trial readers share (SPEC §5.1),
// so that both accept and reject the same trials and word their findings alike. The
// CSV reader feeds them row by row while parsing; the .mat reader column by column.
//   ColumnPlan        which columns are kept, their class, what is checked on each;
//   TimeChecker       `t` strictly increasing, on a uniform grid (host jitter allowed);
//   SaturationTracker acc_/gyro_ samples at an ADC rail, as frame ranges;
//   GapTracker        marker gaps longer than long_gap_s, as frame ranges.
// Frames are 0-based indices into Trial::columns.

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/format.h"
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
// (a source column labelled as a mapping's value is planned under its key). Errors (empty
// or duplicated name, missing `t`, missing required columns) are prefixed by where[i]
// (the location of source column i) or by header_where for the file-level ones.
Status PlanColumns(const std::vector<std::string>& names,
                   const TrialReadOptions& options,
                   const std::vector<std::string>& where,
                   const std::string& header_where,
                   ColumnPlan* plan);

// The checks and warnings of a trial whose kept columns (plan.names) are all in
// `trial`, each of `frames` values (io/trial_mat.cc; ReadTrialMat and TrialFromColumns):
// finite values (NaN only in marker coordinates), the time axis, saturation and marker
// gap warnings, the ignored columns, the timing (trial->timing, sample_rate_hz).
// Locations read "<path>: <kind> '<name>' element N (frame N−1)".
Status CheckColumnsInMemory(const std::string& path,
                            const char* kind,
                            const ColumnPlan& plan,
                            const TrialReadOptions& options,
                            size_t frames,
                            Trial* trial,
                            Warnings* warnings);

// The "ignoring unknown column(s)" warning, if any column was skipped.
void AppendIgnoredWarning(const std::string& file,
                          const ColumnPlan& plan,
                          Warnings* warnings);

struct TimeIssue {
  size_t frame = 0;  // the frame whose `t` is wrong
  std::string what;  // the message without location
};

// Least-squares line r ≈ a + b·k through the points (k, r_k) added so far, in O(1)
// memory (weighted West/Welford updates of the means and co-moments, stable for any
// number of points). With decay λ < 1 every older point's weight is multiplied by λ at
// each new point (exponential forgetting, a memory of about 1/(1 − λ) points); λ = 1
// is the ordinary fit.
class LineFit {
 public:
  explicit LineFit(double decay = 1.0) : decay_(decay) {}
  void Add(double k, double r) {
    w_ = decay_ * w_ + 1.0;
    const double dk = k - mk_, dr = r - mr_;
    mk_ += dk / w_;
    mr_ += dr / w_;
    ckk_ = decay_ * ckk_ + dk * (k - mk_);
    ckr_ = decay_ * ckr_ + dk * (r - mr_);
    crr_ = decay_ * crr_ + dr * (r - mr_);
  }
  // b; 0 with fewer than 2 points.
  double slope() const { return ckk_ > 0.0 ? ckr_ / ckk_ : 0.0; }
  // a + b·k.
  double At(double k) const { return mr_ + slope() * (k - mk_); }
  // Σ w·(r − a − b·k)²: the weighted residual sum of squares.
  double ResidualSumOfSquares() const {
    const double rss = ckk_ > 0.0 ? crr_ - ckr_ * ckr_ / ckk_ : 0.0;
    return rss > 0.0 ? rss : 0.0;
  }

 private:
  double decay_;
  double w_ = 0.0, mk_ = 0.0, mr_ = 0.0, ckk_ = 0.0, ckr_ = 0.0, crr_ = 0.0;
};

// The clock model of SPEC §5.1: the samples were taken uniformly, t_k = t0 + k·T + e_k,
// and stamped with a bounded jitter e_k (a host stamping USB/serial samples). Checked,
// frame by frame as the trial streams in:
//   - t strictly increasing (a repeat or a reversal is refused at once);
//   - every timestamp within max_time_jitter · T of the grid predicted by the frames
//     before it (a lost sample is a full interval off; a rate change makes the
//     deviations grow until they pass the tolerance).
// The grid is a running least-squares line of t on k. The one that predicts forgets
// old frames with a memory of kGridMemoryFrames, so that a host clock drifting against
// the sensor's (tens of ppm, slowly changing) is absorbed; a second, ordinary fit over
// every frame gives the nominal interval T and the jitter rms of TrialTiming.
//
// The grid needs a first estimate: the first kHeadIntervals + 1 frames (or all of a
// shorter trial) are buffered, their intervals checked against the median interval T0
// for breaks (below), the line fitted to them, and each of them checked against that
// line; they are checked when the head is complete, so an issue may then concern an
// earlier frame. The fits run on r_k = Σ_{j≤k} (t_j − t_{j−1} − T0) (the deviation
// from the first grid: small numbers, no cancellation even for epoch timestamps).
//
// A per-interval check is not needed beyond the head: two timestamps each within
// ±tol·T of the grid are within (1 ± 2·tol)·T of each other, so an interval check is
// implied by the grid check. In the head, before the grid is known, intervals off the
// median by more than max(½, 2·tol) of it are refused as breaks, at the frame where
// they happen (a gap inside the head would otherwise bend the first fit and be
// reported at the wrong frame); intervals of a sample-index ambiguity (½) are never
// read as jitter there.
class TimeChecker {
 public:
  static constexpr size_t kHeadIntervals = 64;
  // Memory of the predicting fit, frames. Long enough that the prediction's own error
  // (≈ 2σ/√memory for a jitter σ) is 2 % of the jitter, and that on real host stamps it
  // is the trial's own grid (the Xsens recording: largest deviation 5.36 % of T against
  // 5.33 % for a fit of the whole trial); short enough that the grid follows a host
  // clock whose rate wanders by a few ppm per memory (a ramp of 50 ppm over 20 min at
  // 1 kHz moves the prediction by < 1 % of T; a single fit over such a trial would be
  // several intervals off).
  static constexpr double kGridMemoryFrames = 1e4;

  explicit TimeChecker(double max_time_jitter)
      : tolerance_(max_time_jitter), grid_(1.0 - 1.0 / kGridMemoryFrames) {}

  // Adds frame frames() at time t (finite). False (and *issue) when a check fails.
  bool Add(double t, TimeIssue* issue) {
    const size_t frame = frames_++;
    if (frame == 0) {
      first_t_ = last_t_ = t;
      head_.push_back(t);
      return true;
    }
    if (!(t > last_t_)) return NotIncreasing(frame, t, issue);
    const double dt = t - last_t_;
    if (!std::isfinite(dt)) return Overflow(frame, t, issue);
    if (frame == 1 || dt < min_dt_) min_dt_ = dt;
    if (frame == 1 || dt > max_dt_) max_dt_ = dt;
    last_dt_ = dt;
    last_t_ = t;
    if (!have_nominal_) {
      head_.push_back(t);
      if (head_.size() == kHeadIntervals + 1) return SetNominal(issue);
      return true;
    }
    const double k = static_cast<double>(frame);
    const double r = r_ + (dt - t0_dt_);
    const double deviation = r - grid_.At(k);
    const double interval = t0_dt_ + grid_.slope();
    if (std::fabs(deviation) > tolerance_ * interval)
      return OffGrid(frame, t, dt, deviation, interval, /*in_head=*/false, issue);
    max_deviation_ = std::max(max_deviation_, std::fabs(deviation));
    r_ = r;
    fit_.Add(k, r);
    grid_.Add(k, r);
    return true;
  }
  // End of data: fits and checks the frames of a trial shorter than the head.
  bool Finish(TimeIssue* issue) {
    if (!have_nominal_ && head_.size() >= 2) return SetNominal(issue);
    return true;
  }

  size_t frames() const { return frames_; }
  bool has_nominal() const { return have_nominal_; }
  // T of the fit of every frame so far (once has_nominal()).
  double nominal_dt() const;
  // The summary of the frames so far (once has_nominal()).
  TrialTiming Timing() const;

 private:
  bool NotIncreasing(size_t frame, double t, TimeIssue* issue) const;
  bool Overflow(size_t frame, double t, TimeIssue* issue) const;
  bool Break(size_t frame, double t, double dt, double nominal, TimeIssue* issue) const;
  bool OffGrid(size_t frame,
               double t,
               double dt,
               double deviation,
               double interval,
               bool in_head,
               TimeIssue* issue) const;
  bool SetNominal(TimeIssue* issue);
  // t formatted to resolve 1 % of the interval `scale` (s).
  std::string Stamp(double t, double scale) const;
  // "±25.0 % of an interval<of> (max_time_jitter = 0.25)".
  std::string ToleranceText(const char* of) const;

  double tolerance_;
  size_t frames_ = 0;
  double first_t_ = 0.0, last_t_ = 0.0, last_dt_ = 0.0;
  double min_dt_ = 0.0, max_dt_ = 0.0;
  bool have_nominal_ = false;
  double t0_dt_ = 0.0;  // T0: median of the head's intervals
  double r_ = 0.0;      // r of the last frame
  LineFit fit_;         // every frame, equal weights: T and the jitter rms
  LineFit grid_;        // forgetting: the grid each new frame is checked against
  double max_deviation_ = 0.0;
  std::vector<double> head_;
};

// The summary as a phrase: "nominal 9.99900 ms (100.010 Hz), intervals 9.00–10.4 ms,
// jitter 0.260 ms rms, 0.536 ms max (5.4 % of an interval)".
std::string FormatTimingText(const TrialTiming& timing);
// The warning of a trial whose timestamps jitter by more than 1 % of an interval, if
// so: "<file>: host-stamped timestamps: intervals ... around the nominal ...; read at
// the nominal rate".
void AppendTimingWarning(const std::string& file,
                         const TrialTiming& timing,
                         Warnings* warnings);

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
  // Add for the n samples v of frames first, first + 1, …: the same runs, looked at 16
  // samples together where no run is open (a branch-free test; most samples of most
  // trials are at no rail).
  void AddColumn(size_t first, const double* v, size_t n) {
    constexpr size_t kGroup = 16;
    size_t f = 0;
    for (; f + kGroup <= n; f += kGroup) {
      if (state_ == 0) {
        bool any = false;
        for (size_t i = 0; i < kGroup; ++i)
          any |= (v[f + i] <= low_) | (v[f + i] >= high_);
        if (!any) continue;
      }
      for (size_t i = 0; i < kGroup; ++i) Add(first + f + i, v[f + i]);
    }
    for (; f < n; ++f) Add(first + f, v[f]);
  }
  // Closes an open run at the end of the data (frames = number of frames).
  void Finish(size_t frames) { Transition(frames, 0); }
  // A run is open (the last sample added was at a rail).
  bool open() const { return state_ != 0; }
  // Whether Add would see v at a rail (the thresholds of the constructor).
  bool AtRail(double v) const { return (v <= low_) | (v >= high_); }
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

// The message formatters (FormatNumber, FormatSignificant, FormatDuration…):
// core/format.h.

// Asks for transparent huge pages on a large, freshly reserved column buffer: filling
// the columns of a big trial otherwise costs a page fault per 4 KiB (measured: reading
// a 234 MB trial takes ~1.8x less CPU with the hint). A hint only: the memory used is
// the same, and where THP is off or refused nothing changes but speed.
inline void AdviseHugePages(const std::vector<double>& v) {
  constexpr uintptr_t kHuge = uintptr_t{2} << 20;
  const uintptr_t begin = reinterpret_cast<uintptr_t>(v.data());
  const uintptr_t end = begin + v.capacity() * sizeof(double);
  const uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t last = end & ~(kHuge - 1);
  if (last > first)
    ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

// Text from a file for a one-line message: control characters shown as '?'.
std::string Printable(std::string_view text);

}  // namespace shct::internal
