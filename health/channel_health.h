#pragma once
// Broken channels: one place where every command detects a dead, railed or
// implausible sensor channel, names it, and marks it (core/calibration.h
// ChannelHealth), so that a broken channel never yields a number that looks valid.
//
// What is detected, per channel (acc_* and gyro_* columns; the thresholds are
// ChannelHealthOptions, with the reasons there):
//   dead         over one trial, the channel does not vary beyond its quantisation:
//                peak-to-peak ≤ dead_max_steps × q, q its own smallest non-zero
//                sample-to-sample change (an ADC's step on real data), or all samples
//                equal — while most of its siblings (the other channels of its class,
//                acc_ or gyro_, checked in the same trial) do vary. A trial in which
//                the whole class is still (a rest trial of a quiet ADC, or of a
//                noise-free simulation) says nothing about a single channel. A channel
//                without siblings is judged on its own only in a trial that moves the
//                helmet (rig and SO-motion trials).
//   railed       more than railed_max_fraction of the trial's frames at an ADC rail:
//                v ≤ rail_low_v + rail_margin_v or v ≥ rail_high_v − rail_margin_v (the
//                readers' saturation test, io/trial_reader.h). Checked before dead (a
//                channel stuck at 5 V is railed).
//   implausible  on a calibration's result, against the other channels of the same
//                class (at least min_siblings of them, not themselves marked): a
//                sensitivity outside [1/r, r] × their median (r =
//                max_sensitivity_ratio), or a fit residual rms above
//                max_residual_ratio × their median residual rms.
//
// Streaming (kinematics): ChannelActivity holds O(1) per channel (min, max, smallest
// non-zero step, frames at each rail); TrialChannelCheck runs it over the channels of
// a trial frame by frame, or chunk by chunk column-wise (AddChunk), and also counts the
// channels at a rail in each frame (the kinematics output's `saturated` column,
// io/kinematics_csv.h). Chunks checked apart combine exactly (Append), so the chunks of
// one trial may be checked on several threads.
//
// Marking (ChannelHealthLog): a calibration command collects the findings of the
// trials it uses and of its results, then marks every channel found with its first
// finding ("health" in the channel's JSON entry; its estimate is kept), lists every
// finding in provenance "channel_health" ([{"channel", "state", "trial", "detail"}],
// always present, [] when all are healthy), and warns once per channel on stderr. The
// other channels are calibrated as usual. `kinematics` refuses a calibration holding a
// marked channel among those it uses (RefuseMarkedChannels, called by
// HelmetKinematics::Create, i.e. after any --exclude_channels has removed channels).
//
// Example usage (a calibration procedure):
//   ChannelHealthLog health("calibrate-dp");
//   health.Add(CheckTrialChannels(trial, channels, entry.file, /*moving=*/true, {}));
//   ... fit, skipping refusals on health.IsMarked(channel) ...
//   health.Add(CheckFitPlausibility(fits, "DP static fit", "V/(mm/s²)",
//                                   health.Marked(), {}));
//   health.Apply(&calibration, &provenance, warnings);  // before provenance.ToJson()

#include <cstddef>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "core/status.h"
#include "core/trial.h"
#include "session/provenance.h"

namespace shct {

struct ChannelHealthOptions {
  // Dead: peak-to-peak at most this many quantisation steps. A live channel sweeps
  // many codes in any trial that moves the helmet, and its noise alone spans several
  // (the default helmet: 0.4 mV rms on a 76 µV step, ~40 steps peak-to-peak over a
  // second); a dead input stuck near a code boundary flickers by one or two.
  double dead_max_steps = 2.0;
  // Railed: more than this fraction of the trial's frames at a rail. A head impact
  // that clips a channel lasts 10–20 ms, i.e. ~1–2 % of a one-second record (those
  // frames are flagged, not refused: the kinematics `saturated` column); a channel
  // stuck at a rail, or whose offset drifted out of the ADC's range, sits there far
  // longer.
  double railed_max_fraction = 0.05;
  // The ADC rails and margin (V): TrialReadOptions' (io/trial_reader.h), so that the
  // readers' saturation warnings and these findings agree.
  double rail_low_v = 0.0;
  double rail_high_v = 5.0;
  double rail_margin_v = 1e-3;
  // Implausible sensitivity: outside [1/r, r] × the median of the siblings. Channels
  // of one type on one helmet share their nominal sensitivity within a few % (the
  // sensors' datasheet tolerance is ±5–10 %); a factor of 2 is beyond any tolerance
  // and below the errors of a miswired gain or a wrong range setting (×0.1, ×10). A
  // helmet that mixes sensor ranges on purpose needs a larger r (or 0: off).
  double max_sensitivity_ratio = 2.0;
  // Implausible residual: above this multiple of the siblings' median residual rms
  // (the residual of a healthy channel is its noise plus the shared model error; the
  // noise of sensors of one type differs by well under 3×). 0: off.
  double max_residual_ratio = 10.0;
  // Siblings needed to call a channel implausible: with fewer, which of them is off
  // cannot be told.
  int min_siblings = 2;

  Status Check() const;
};

// One broken channel seen by one check.
struct ChannelFinding {
  std::string channel;
  std::string state;   // kChannelDead, kChannelRailed, kChannelImplausible
  std::string trial;   // the trial file (as given in the manifest); empty: a fit finding
  std::string detail;  // "constant 2.5013 V over 16000 frames"
};
// "acc_7 is dead (constant 2.5013 V over 16000 frames)".
std::string FindingText(const ChannelFinding& f);
// "exclude it with --exclude_channels=acc_7" / "exclude them with
// --exclude_channels=acc_7,gyro_2" (E's flag: drops the channels everywhere).
std::string ExcludeHint(const std::vector<std::string>& channels);
// Dead or railed channels of a trial refuse the work: ok when `findings` is empty, else
// "T.csv: acc_7 is dead (...), ...; <consequence>; exclude it with ..." (consequence
// e.g. "no kinematics written").
Status RefuseBrokenChannels(const std::string& trial,
                            const std::vector<ChannelFinding>& findings,
                            const std::string& consequence);

// O(1) summary of one channel over a trial.
class ChannelActivity {
 public:
  explicit ChannelActivity(const ChannelHealthOptions& options = {})
      : low_(options.rail_low_v + options.rail_margin_v),
        high_(options.rail_high_v - options.rail_margin_v) {}
  // Adds one sample; true when it is at a rail.
  bool Add(double v) {
    if (frames_ == 0) {
      min_ = max_ = first_ = v;
    } else {
      const double d = v > last_ ? v - last_ : last_ - v;
      if (d > 0.0 && d < step_) step_ = d;
      if (v < min_) min_ = v;
      if (v > max_) max_ = v;
    }
    last_ = v;
    ++frames_;
    if (v <= low_) {
      ++at_low_;
      return true;
    }
    if (v >= high_) {
      ++at_high_;
      return true;
    }
    return false;
  }
  // The samples v[0, n) in order: the same summary as n calls of Add, channel by
  // channel over a chunk's column (contiguous, no per-frame dispatch); at_rail[f] is
  // incremented for each sample at a rail.
  void AddColumn(const double* v, size_t n, int* at_rail);
  // `later` summarises the samples that came after this one's (stretches of one
  // channel, in order): this becomes the summary of both, exactly as if every sample
  // had gone through Add (min, max and rail counts combine; the smallest step also
  // looks at the step across the seam).
  void Append(const ChannelActivity& later);
  size_t frames() const { return frames_; }
  double peak_to_peak() const { return frames_ ? max_ - min_ : 0.0; }
  // The smallest non-zero change between consecutive samples; +inf if none.
  double step() const { return step_; }
  double first() const { return first_; }
  size_t at_low() const { return at_low_; }
  size_t at_high() const { return at_high_; }

 private:
  double low_, high_;
  size_t frames_ = 0;
  double min_ = 0.0, max_ = 0.0, first_ = 0.0, last_ = 0.0;
  double step_ = std::numeric_limits<double>::infinity();
  size_t at_low_ = 0, at_high_ = 0;
};

// The dead and railed checks over the channels of one trial, fed frame by frame.
class TrialChannelCheck {
 public:
  TrialChannelCheck(std::vector<std::string> channels,
                    const ChannelHealthOptions& options = {});
  // Samples of channels [first, first + count) for the current frame; returns how
  // many of them are at a rail. Call once per channel per frame.
  int Add(size_t first, const double* v, size_t count) {
    int railed = 0;
    for (size_t k = 0; k < count; ++k) railed += activity_[first + k].Add(v[k]);
    return railed;
  }
  // A chunk column by column (the streaming kinematics): columns[k][0, frames) are
  // channel k's samples; the same summary as `frames` frames of Add, and saturated[f]
  // is incremented by the number of channels at a rail in frame f.
  void AddChunk(const double* const* columns, size_t frames, int* saturated) {
    for (size_t k = 0; k < activity_.size(); ++k)
      activity_[k].AddColumn(columns[k], frames, saturated);
  }
  // `later` (the same channels) summarises the frames after this one's (chunks of a
  // trial checked apart, e.g. on other threads, appended in order): this becomes the
  // check of both, the same as one check fed every frame.
  void Append(const TrialChannelCheck& later);
  // Back to no frames (the channels and options kept).
  void Reset();
  // The findings (dead, railed) for the trial named `trial`; `moving`: the trial moves
  // the helmet, so that a channel without siblings can be judged alone (header).
  std::vector<ChannelFinding> Findings(const std::string& trial, bool moving) const;
  const std::vector<std::string>& channels() const { return channels_; }

 private:
  std::vector<std::string> channels_;
  ChannelHealthOptions options_;
  std::vector<ChannelActivity> activity_;
};

// The same on a trial in memory; channels absent from `trial` are skipped.
std::vector<ChannelFinding> CheckTrialChannels(const Trial& trial,
                                               const std::vector<std::string>& channels,
                                               const std::string& trial_name,
                                               bool moving,
                                               const ChannelHealthOptions& options = {});

// One channel's calibration result, for the implausibility check.
struct ChannelFitSummary {
  std::string channel;
  double sensitivity = 0.0;  // V per unit (|S nᵀ|)
  // rms of the fit residual, V; NaN: not checked.
  double residual_rms_v = std::numeric_limits<double>::quiet_NaN();
};
// The implausible check over channels of ONE class (header); channels in `skip`
// (already marked) are neither judged nor counted as siblings. `fit` names the fit in
// the detail ("DP static fit"), `unit` the sensitivity's unit ("V/(mm/s²)").
std::vector<ChannelFinding> CheckFitPlausibility(
    const std::vector<ChannelFitSummary>& fits,
    const std::string& fit,
    const std::string& unit,
    const std::set<std::string>& skip,
    const ChannelHealthOptions& options = {});

// The findings of one command, and the marks they put on its output (header).
class ChannelHealthLog {
 public:
  explicit ChannelHealthLog(std::string command) : command_(std::move(command)) {}
  void Add(const std::vector<ChannelFinding>& findings);
  bool IsMarked(const std::string& channel) const { return marked_.count(channel) > 0; }
  const std::set<std::string>& Marked() const { return marked_; }
  const std::vector<ChannelFinding>& findings() const { return findings_; }
  // Marks every channel of `c` that has a finding with its first one (ChannelHealth:
  // state, this command, trial, detail) and makes its numbers writable (a non-finite
  // value becomes 0, a sensitivity that is not > 0 the smallest positive double, a
  // non-unit axis x: the mark says they are not a calibration); writes every finding
  // to `provenance` ("channel_health") and one warning per marked channel to
  // `provenance` and `warnings` (may be null; a message already there is not
  // repeated). Call before provenance->ToJson().
  void Apply(Calibration* c, Provenance* provenance, Warnings* warnings) const;

 private:
  std::string command_;
  std::vector<ChannelFinding> findings_;
  std::set<std::string> marked_;
};

// kinematics' refusal: an error naming every channel of `c` that carries a mark, with
// the command and trial that marked it and the remedy, e.g.
//   "helmet.json: acc_7 is marked dead (calibrate-dp, dp_static.csv); exclude it with
//    --exclude_channels=acc_7"
// (c.path, or "calibration" when empty). OK when no channel is marked.
Status RefuseMarkedChannels(const Calibration& c);

// One line per marked channel of `c`, for the warnings of commands that read a
// calibration without refusing it (report, refine --init):
//   "helmet.json: acc_7 is marked dead (calibrate-dp, dp_static.csv: constant ...)".
std::vector<std::string> MarkedChannelLines(const Calibration& c);
// One of those lines, for `channel` of the calibration file `file`.
std::string MarkedChannelLine(const std::string& file,
                              const std::string& channel,
                              const ChannelHealth& health);

}  // namespace shct
