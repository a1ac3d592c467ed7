// health/channel_health: the column-wise channel checks of the streamed kinematics
// (ChannelActivity::AddColumn, TrialChannelCheck::AddChunk) and chunks checked apart
// then appended in order (Append) give exactly the summary of Add frame by frame.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "health/channel_health.h"

namespace shct {
namespace {

// A channel that wanders on a 76 µV grid, sits at the rails for a while, repeats values
// (zero steps) and jumps: every branch of Add.
std::vector<double> Channel(size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> step(-3, 3), event(0, 199);
  std::vector<double> v(n);
  double x = 2.5;
  for (size_t f = 0; f < n; ++f) {
    const int e = event(rng);
    x += 76.3e-6 * step(rng);
    v[f] = x;
    if (e == 0) v[f] = 0.0005;                // a spike at the low rail (≤ 0 + 1 mV)
    if (e == 1) v[f] = 4.9995;                // at the high rail
    if (e == 2) v[f] = v[f > 0 ? f - 1 : 0];  // a repeated value
  }
  return v;
}

void ExpectSame(const ChannelActivity& a, const ChannelActivity& b) {
  EXPECT_EQ(a.frames(), b.frames());
  EXPECT_EQ(a.peak_to_peak(), b.peak_to_peak());
  EXPECT_EQ(a.step(), b.step());
  EXPECT_EQ(a.first(), b.first());
  EXPECT_EQ(a.at_low(), b.at_low());
  EXPECT_EQ(a.at_high(), b.at_high());
}

TEST(ChannelActivityTest, ColumnsAndAppendedChunksEqualFrameByFrame) {
  const size_t n = 20000;
  const std::vector<double> v = Channel(n, 3);
  ChannelActivity by_frame;
  std::vector<int> rail_by_frame(n, 0);
  for (size_t f = 0; f < n; ++f) rail_by_frame[f] = by_frame.Add(v[f]);

  ChannelActivity whole;
  std::vector<int> rail_whole(n, 0);
  whole.AddColumn(v.data(), n, rail_whole.data());
  ExpectSame(whole, by_frame);
  EXPECT_EQ(rail_whole, rail_by_frame);

  // Chunks of uneven sizes (1 and 0 included), each checked apart, then appended.
  ChannelActivity appended;
  std::vector<int> rail_chunks(n, 0);
  const size_t sizes[] = {1, 0, 4096, 333, 1, 8192};
  size_t at = 0, k = 0;
  while (at < n) {
    const size_t len = std::min(n - at, sizes[k++ % 6]);
    ChannelActivity chunk;
    chunk.AddColumn(v.data() + at, len, rail_chunks.data() + at);
    appended.Append(chunk);
    at += len;
  }
  ExpectSame(appended, by_frame);
  EXPECT_EQ(rail_chunks, rail_by_frame);
  EXPECT_GT(by_frame.at_low() + by_frame.at_high(), 0u);  // the rails were visited
}

TEST(ChannelActivityTest, TrialCheckInChunksFindsWhatFrameByFrameFinds) {
  // acc_2 constant (dead while its siblings vary), acc_3 railed most of the time.
  const size_t n = 10000;
  std::vector<std::vector<double>> cols = {Channel(n, 1), std::vector<double>(n, 2.4),
                                           Channel(n, 2), Channel(n, 4)};
  for (size_t f = 0; f < n; f += 10)
    for (size_t j = 0; j < 9 && f + j < n; ++j) cols[2][f + j] = 5.0;
  const std::vector<std::string> names = {"acc_1", "acc_2", "acc_3", "acc_4"};
  TrialChannelCheck by_frame(names);
  std::vector<int> sat_by_frame(n);
  for (size_t f = 0; f < n; ++f) {
    double row[4];
    for (int k = 0; k < 4; ++k) row[k] = cols[k][f];
    sat_by_frame[f] = by_frame.Add(0, row, 4);
  }
  TrialChannelCheck total(names), chunk(names);
  std::vector<int> sat(n, 0);
  for (size_t at = 0; at < n; at += 3000) {
    const size_t len = std::min<size_t>(3000, n - at);
    const double* p[4];
    for (int k = 0; k < 4; ++k) p[k] = cols[k].data() + at;
    chunk.Reset();
    chunk.AddChunk(p, len, sat.data() + at);
    total.Append(chunk);
  }
  EXPECT_EQ(sat, sat_by_frame);
  const std::vector<ChannelFinding> a = by_frame.Findings("T.csv", true);
  const std::vector<ChannelFinding> b = total.Findings("T.csv", true);
  ASSERT_EQ(a.size(), 2u);  // acc_2 dead, acc_3 railed: the truth of the data
  EXPECT_EQ(a[0].channel, "acc_2");
  EXPECT_EQ(a[0].state, kChannelDead);
  EXPECT_EQ(a[1].channel, "acc_3");
  EXPECT_EQ(a[1].state, kChannelRailed);
  ASSERT_EQ(b.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(FindingText(b[i]), FindingText(a[i]));
}

}  // namespace
}  // namespace shct
