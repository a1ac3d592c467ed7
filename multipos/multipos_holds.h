#pragma once
// Static holds of a multi-position trial (`shct calibrate-static`, issue 11): the
// periods in which the helmet is still in one attitude.
//
// σ_i = the noise σ of accelerometer channel i over the first noise_init_s of the trial
// (the trial must start at rest), by the one rest-noise estimator
// (estimators/noise_statistics.h RestNoiseSigma: the robust std about the median, blind
// to spikes). For every frame t the centred window of
// window_s gives
//     m(t) = (1/N) Σ_i var_window,i(t) / σ_i²,
// ≈ 1 at rest (a mean of χ²/(w−1) variables). Frame t is static when m(t) < threshold.
// A hold is a run of static frames at least min_hold_s long (the frames used are the
// window centres, so every frame of a hold has a quiet window around it). The first
// hold is the rest period: its end is detected, not assumed; σ_i is then re-measured
// over that whole first hold and the detection repeated once with it.
//
// Example usage:
//   std::vector<double> noise;
//   StatusOr<std::vector<Hold>> holds =
//       DetectHolds(trial, helmet.accelerometers, HoldOptions(), &noise);

#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial.h"

namespace shct {

struct HoldOptions {
  // The first seconds of the trial, assumed at rest, for the first noise estimate.
  // 2 s at 100 Hz = 200 frames: σ to ±5 %.
  double noise_init_s = 2.0;
  // Sliding window, s. 1 s at 100 Hz: the variance ratio of a still window scatters by
  // √(2/99) ≈ 0.14 about 1, so the threshold below is ~20 σ from a false "moving".
  double window_s = 1.0;
  // m(t) below this is static. 4: a real hold on a table or in a hand keeps m near
  // 1–2 (coloured noise, slight tremor), a move of the helmet gives m ≫ 100.
  double threshold = 4.0;
  // Shortest hold, s (a hold mean over ≥ 1 s at 100 Hz averages 100 frames).
  double min_hold_s = 1.0;
  Status Check() const;
};

struct Hold {
  size_t start = 0, end = 0;  // frames [start, end), 0-based
  double start_s = 0.0, end_s = 0.0;
  size_t frames() const { return end - start; }
};

// Holds of `trial` over `channels` (each a column); an error naming the trial if it
// is too short, does not start at rest, or has no hold. `noise` (may be null) receives
// σ_i of the final detection (the first hold's), in the channels' unit.
StatusOr<std::vector<Hold>> DetectHolds(const Trial& trial,
                                        const std::vector<std::string>& channels,
                                        const HoldOptions& options,
                                        std::vector<double>* noise = nullptr);

// m(t) of the header for every frame of `trial` (NaN where no centred window fits:
// the first w/2 and the last w − w/2 − 1 frames), with σ_i = `noise` (one per channel,
// > 0: DetectHolds' `noise`, or the provenance's "noise") and options.window_s: the
// statistic DetectHolds compares with options.threshold.
StatusOr<std::vector<double>> HoldStatistic(const Trial& trial,
                                            const std::vector<std::string>& channels,
                                            const std::vector<double>& noise,
                                            const HoldOptions& options);

// The mean of `v` over the frames of `hold`.
double HoldMean(const std::vector<double>& v, const Hold& hold);

// The noise σ of `v` over the frames of `hold` (the rest-noise estimator,
// estimators/noise_statistics.h RestNoiseSigma; σ_i of the header for the first hold).
double HoldNoiseSigma(const std::vector<double>& v, const Hold& hold);

}  // namespace shct
