#pragma once
// Display decimation and histograms for `shct report` (issue #5): long trials (10⁵–10⁶
// frames per channel) must stay responsive in the browser without losing a peak.
//
// Min/max envelope. The frames [0, n) are cut into B = max_buckets buckets, bucket b
// holding the frames [⌊b n / B⌋, ⌊(b + 1) n / B⌋). Each bucket is drawn as two points:
// at the time of its first frame and at the time of its last frame, carrying — for every
// series — the bucket's minimum and maximum, in the order they occur in the bucket.
// A line through those points covers exactly the vertical extent of the raw trace in
// every bucket, so every peak (a single-sample spike included) is on screen at the
// zoom level the decimation was made for; zooming into one bucket shows the two
// extremes rather than the raw wiggle. All series of one plot share the buckets (uPlot
// needs one x for all series of a chart). When n ≤ 2 B the data are returned as they
// are (decimation would not save anything).
//
// Output size: at most 2 B points per series (B buckets), or n when raw.
//
// Histogram. `bins` equal bins over [min, max] of the finite values (the last bin
// closed on the right so the maximum is counted); NaN and ±∞ are skipped and counted
// in `skipped`. A constant series gets one bin of width 0 holding every value.
//
// Example usage:
//   Envelope e = MinMaxEnvelope(t, {&acc_1, &acc_2}, 2000);
//   // e.x.size() == e.y[0].size() == e.y[1].size() ≤ 4000

#include <cstddef>
#include <vector>

namespace shct {

struct Envelope {
  std::vector<double> x;               // times of the points, non-decreasing
  std::vector<std::vector<double>> y;  // one per series, same length as x
  bool decimated = false;              // false: the raw data
};

// `series`: pointers to vectors of x.size() values each (CHECK). max_buckets ≥ 1 (CHECK).
Envelope MinMaxEnvelope(const std::vector<double>& x,
                        const std::vector<const std::vector<double>*>& series,
                        size_t max_buckets);

struct Histogram {
  double lo = 0.0, hi = 0.0;   // range of the finite values
  std::vector<size_t> counts;  // `bins` counts (1 for a constant series, 0 if empty)
  size_t skipped = 0;          // non-finite values
  // Left edge of bin k (k = counts.size() gives hi).
  double Edge(size_t k) const;
};

// bins ≥ 1 (CHECK).
Histogram MakeHistogram(const std::vector<double>& values, size_t bins);

}  // namespace shct
