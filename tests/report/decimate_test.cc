// Display decimation (report/decimate.h): the min/max envelope keeps every bucket's
// extremes and stays within its size bound; histograms count every value once.

#include "report/decimate.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace shct {
namespace {

std::vector<double> Ramp(size_t n) {
  std::vector<double> t(n);
  for (size_t k = 0; k < n; ++k) t[k] = 1e-3 * static_cast<double>(k);
  return t;
}

TEST(MinMaxEnvelope, ShortSeriesAreReturnedRaw) {
  const std::vector<double> t = Ramp(40), y = Ramp(40);
  const Envelope e = MinMaxEnvelope(t, {&y}, 20);  // n = 2 B: nothing to gain
  EXPECT_FALSE(e.decimated);
  EXPECT_EQ(e.x, t);
  EXPECT_EQ(e.y[0], y);
}

TEST(MinMaxEnvelope, EveryBucketKeepsItsMinimumAndMaximumInOrder) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (size_t n : {41u, 1000u, 12345u, 100003u}) {
    for (size_t buckets : {20u, 333u, 2000u}) {
      if (n <= 2 * buckets) continue;
      const std::vector<double> t = Ramp(n);
      std::vector<double> a(n), b(n);
      for (size_t k = 0; k < n; ++k) {
        a[k] = g(rng);
        b[k] = std::sin(0.01 * k) + 0.1 * g(rng);
      }
      const Envelope e = MinMaxEnvelope(t, {&a, &b}, buckets);
      ASSERT_TRUE(e.decimated);
      ASSERT_EQ(e.x.size(), 2 * buckets);  // ≤ N buckets of 2 points
      ASSERT_EQ(e.y[0].size(), e.x.size());
      ASSERT_EQ(e.y[1].size(), e.x.size());
      EXPECT_TRUE(std::is_sorted(e.x.begin(), e.x.end()));
      // The bucket rule of the header, recomputed here: [⌊b n/B⌋, ⌊(b+1) n/B⌋).
      for (size_t k = 0; k < buckets; ++k) {
        const size_t first = k * n / buckets, last = (k + 1) * n / buckets;
        EXPECT_EQ(e.x[2 * k], t[first]);
        EXPECT_EQ(e.x[2 * k + 1], t[last - 1]);
        for (const auto& [s, out] : {std::pair{&a, &e.y[0]}, std::pair{&b, &e.y[1]}}) {
          const auto lo = std::min_element(s->begin() + first, s->begin() + last);
          const auto hi = std::max_element(s->begin() + first, s->begin() + last);
          const double p = (*out)[2 * k], q = (*out)[2 * k + 1];
          EXPECT_EQ(std::min(p, q), *lo);
          EXPECT_EQ(std::max(p, q), *hi);
          // In the order they occur (a line through the points follows the trace).
          if (lo < hi) {
            EXPECT_EQ(p, *lo);
          }
          if (hi < lo) {
            EXPECT_EQ(p, *hi);
          }
        }
      }
    }
  }
}

TEST(MinMaxEnvelope, ASingleSampleSpikeSurvives) {
  const size_t n = 1'000'000;
  const std::vector<double> t = Ramp(n);
  std::vector<double> y(n, 0.0);
  y[654321] = 5.0;   // one sample up
  y[123457] = -3.0;  // one sample down
  const Envelope e = MinMaxEnvelope(t, {&y}, 2000);
  ASSERT_EQ(e.x.size(), 4000u);
  EXPECT_EQ(*std::max_element(e.y[0].begin(), e.y[0].end()), 5.0);
  EXPECT_EQ(*std::min_element(e.y[0].begin(), e.y[0].end()), -3.0);
  // The spike is drawn within one bucket (500 frames = 0.5 s) of where it is.
  const size_t k = std::max_element(e.y[0].begin(), e.y[0].end()) - e.y[0].begin();
  EXPECT_NEAR(e.x[k], t[654321], 0.5);
}

TEST(Histogram, CountsEveryFiniteValueInItsBin) {
  const std::vector<double> v = {0.0, 0.1, 0.25, 0.5, 0.99, 1.0, NAN, INFINITY};
  const Histogram h = MakeHistogram(v, 4);  // bins of 0.25 over [0, 1]
  EXPECT_EQ(h.lo, 0.0);
  EXPECT_EQ(h.hi, 1.0);
  EXPECT_EQ(h.skipped, 2u);
  ASSERT_EQ(h.counts.size(), 4u);
  // [0, .25): 0, .1 — [.25, .5): .25 — [.5, .75): .5 — [.75, 1]: .99, 1 (closed).
  EXPECT_EQ(h.counts, (std::vector<size_t>{2, 1, 1, 2}));
  EXPECT_DOUBLE_EQ(h.Edge(1), 0.25);
  EXPECT_DOUBLE_EQ(h.Edge(4), 1.0);
}

TEST(Histogram, GaussianSampleMatchesTheNormalDensity) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 2.0);
  std::vector<double> v(200000);
  for (double& x : v) x = g(rng);
  const Histogram h = MakeHistogram(v, 80);
  size_t total = 0;
  for (size_t c : h.counts) total += c;
  EXPECT_EQ(total, v.size());
  // The bins around 0: expected n·w·φ(x)/σ; counts are Poisson, ±4 √expected.
  const double w = (h.hi - h.lo) / 80.0;
  for (size_t k = 0; k < 80; ++k) {
    const double x = h.Edge(k) + 0.5 * w;
    if (std::abs(x) > 2.0) continue;
    const double expected =
        v.size() * w * std::exp(-x * x / 8.0) / (2.0 * std::sqrt(2 * M_PI));
    EXPECT_NEAR(static_cast<double>(h.counts[k]), expected,
                4 * std::sqrt(expected) + 0.01 * expected)
        << "bin " << k;
  }
}

TEST(Histogram, ConstantAndEmptySeries) {
  const Histogram c = MakeHistogram({2.0, 2.0, 2.0}, 10);
  EXPECT_EQ(c.counts, (std::vector<size_t>{3}));
  const Histogram e = MakeHistogram({}, 10);
  EXPECT_TRUE(e.counts.empty());
}

}  // namespace
}  // namespace shct
