#pragma once
// A one-line progress meter for long work (reading long trials, kinematics, refinement,
// simulation), drawn on a terminal with '\r':
//
//   kinematics  1,234,000 / 5,000,000 frames  25 %  1.9 M frames/s  ETA 2 s
//   reading dp_dynamic.csv  12.3 / 48.0 MB  25 %  40.1 MB/s  ETA 1 s
//   refine: solver  12 / max 50 iterations  3.1 iterations/s  cost 1.234e+04
//
// and, once a phase is finished, its final line with the elapsed time and a newline:
//
//   kinematics  5,000,000 frames  in 2.6 s  1.9 M frames/s
//
// Who decides: the library never does. Its rooms (core/, io/, sim/, ...) take a nullable
// `ProgressMeter*` (an argument or an options field, default null = silent) and only
// report to it; apps/ creates one when stderr is a terminal and --quiet is off
// (apps/command.h, MakeProgressMeter), the one decision every command shares. There is
// no global state: the meter writes to the stream it was given, and its clock is
// injectable so the formatting is tested deterministically (tests/core).
//
// Rules of the line:
//   - counts carry thousands separators; the unit "bytes" is shown in kB/MB/GB (decimal,
//     both numbers in the total's scale), any other unit as a plain count;
//   - rate = done / elapsed since the phase started (an average, steady for ETA); SI
//     prefixes k, M, G; no rate until some work is done and time has passed;
//   - unknown total (0): no "/ total", no %, no ETA; a maximum (the solver's iteration
//     limit): "/ max N", no %, no ETA;
//   - an empty unit: a phase without counts (e.g. "covariance"): only the label, the
//     note and, at the end, the elapsed time;
//   - Update() redraws at most every kRedrawSeconds (so at most ~5 lines a second reach
//     the terminal however often it is called); Start() and Finish() always draw,
//     unless a delay is set (set_delay_seconds: short phases then leave no line; apps/
//     uses one so that reading a small file does not print a line, as git does).
//
// Observer and cancellation (the Python module: a progress callback, and Ctrl-C): an
// observer set with set_observer() is called with every line drawn (the same text,
// without '\r', padding or newline; `final_line` for Finish's), whether or not the meter
// has a stream, at most every kRedrawSeconds while a phase runs. It returns false to
// ask the work to stop: cancelled() is then true for good, and the long loops that take
// a meter (kinematics, reading a trial, the simulator, refine's solver, the rig
// procedures' uncertainty-budget re-fits, the impact batch's trials and Monte Carlo
// draws) end at their next report with the error kCancelledMessage, writing nothing.
// Cancel() does the same from any other thread (the Python module's watch for Ctrl-C).
// Draws come from one thread at a time (the callers' contract: a meter is never updated
// concurrently), not necessarily the thread that started the work.
//
// Example usage (library side):
//   void Work(size_t n, ProgressMeter* progress) {       // progress may be null
//     if (progress) progress->Start("work", n, "frames");
//     for (size_t k = 0; k < n; ++k) { ...; if (progress) progress->Update(k + 1); }
//     if (progress) progress->Finish();
//   }

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>

namespace shct {

// The message of work stopped by a cancelled meter (set_observer).
inline constexpr char kCancelledMessage[] = "cancelled";

// Monotonic time in seconds (any origin).
using ProgressClock = std::function<double()>;
// std::chrono::steady_clock, in seconds.
double SteadyClockSeconds();

class ProgressMeter {
 public:
  static constexpr double kRedrawSeconds = 0.2;  // at most 5 redraws per second

  // Draws on `out` (not owned, e.g. &std::cerr). No phase is open.
  explicit ProgressMeter(std::ostream* out, ProgressClock clock = SteadyClockSeconds);
  // Same, then Start(label, total, unit).
  ProgressMeter(std::ostream* out,
                std::string label,
                size_t total,
                std::string unit,
                ProgressClock clock = SteadyClockSeconds);
  // Abandon() (a phase still open means the work stopped early, e.g. on an error).
  ~ProgressMeter();
  ProgressMeter(const ProgressMeter&) = delete;
  ProgressMeter& operator=(const ProgressMeter&) = delete;

  // Opens a phase (finishing an open one first): `total` 0 = unknown; `unit` plural
  // ("frames", "trials", "iterations", "steps") or "bytes", or empty (no counts).
  // Draws its first line. `total_is_maximum`: the work may stop before `total` (solver
  // iterations): shown as "k / max N", without % or ETA.
  void Start(std::string label,
             size_t total,
             std::string unit,
             bool total_is_maximum = false);
  // A better known (or estimated) total; 0 = unknown.
  void SetTotal(size_t total);
  // Text appended to the line, e.g. "cost 1.234e+04" (shown from the next draw).
  void SetNote(std::string note);
  // `done` units so far; redraws if kRedrawSeconds passed since the last draw.
  void Update(size_t done);
  // Draws the final line (elapsed time) and a newline; closes the phase. No-op when no
  // phase is open.
  void Finish();
  // Ends the line as drawn (a newline, no final line) and closes the phase: the work
  // stopped, e.g. on an error about to be printed. No-op when no phase is open.
  void Abandon();

  // Phases shorter than this draw nothing: the first line waits until the phase has
  // lasted `seconds` (checked at Update), and Finish draws the final line only if a
  // line was drawn or the phase lasted that long. 0 (the default) draws at once.
  void set_delay_seconds(double seconds) { delay_s_ = seconds; }

  // Called with every line drawn (see the header comment); returns false to cancel.
  using Observer = std::function<bool(const std::string& line, bool final_line)>;
  void set_observer(Observer observer) { observer_ = std::move(observer); }
  // An observer asked to stop, or Cancel() was called. The work checks it at its
  // reports (and the loops without reports at each step) and returns
  // Status::Error(kCancelledMessage).
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }
  // Asks the work to stop from any thread (the only member that may be called while
  // another thread updates the meter): e.g. the Python module's thread that watches
  // for Ctrl-C while the work runs on another (python/shct/_common.h).
  void Cancel() { cancelled_.store(true, std::memory_order_relaxed); }

  bool active() const { return active_; }
  size_t done() const { return done_; }

  // The texts drawn (without '\r', padding or newline), for the tests: the running
  // line and the final one, at `elapsed_s` seconds into the phase.
  std::string Line(size_t done, double elapsed_s) const;
  std::string FinalLine(size_t done, double elapsed_s) const;

 private:
  void Draw(const std::string& text, bool final_line);
  std::string Counts(size_t done) const;

  std::ostream* out_;
  ProgressClock clock_;
  std::string label_, unit_, note_;
  size_t total_ = 0, done_ = 0;
  double start_ = 0.0, last_draw_ = 0.0;
  size_t last_length_ = 0;  // of the line on screen, to blank a longer previous one
  bool active_ = false;
  bool total_is_maximum_ = false;
  double delay_s_ = 0.0;
  bool drawn_ = false;  // a line of this phase is on screen
  Observer observer_;
  std::atomic<bool> cancelled_{false};
};

// Whether `progress` (may be null) was cancelled: the check the long loops make at
// their reports.
inline bool Cancelled(const ProgressMeter* progress) {
  return progress != nullptr && progress->cancelled();
}

// The file name of a path without its folders ("a/b/dp.csv" → "dp.csv"), for labels.
std::string ProgressFileLabel(const std::string& path);
// 1234567 → "1,234,567".
std::string FormatThousands(uint64_t n);
// Bytes in decimal units: "512 B", "12.3 kB", "48.0 MB", "1.25 GB".
std::string FormatBytes(double bytes);
// "1.9 M frames/s", "950 frames/s", "3.1 iterations/s", "0.043 iterations/s",
// "40.1 MB/s" (unit "bytes").
std::string FormatRate(double per_second, const std::string& unit);
// Durations: "0.4 s", "2.6 s" under 10 s when `tenths`, else "12 s", "1 min 05 s",
// "2 h 03 min".
std::string FormatDuration(double seconds, bool tenths = false);

}  // namespace shct
