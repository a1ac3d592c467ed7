// The χ² band of tests/support/consistency.h (both tails) against values from tables
// (Abramowitz & Stegun 26.4 / any χ² table) and against draws of known σ.
#include <gtest/gtest.h>

#include <random>

#include "tests/support/consistency.h"

namespace shct::testing_util {
namespace {

TEST(ConsistencySupport, TwoSidedQuantilesMatchTables) {
  // χ² table: n = 30: 0.001 → 11.588 (lower tail 0.1 %: 11.59), 0.999 → 59.703.
  EXPECT_NEAR(ChiSquareQuantile(30, 0.999), 59.703, 0.6);
  EXPECT_NEAR(ChiSquareQuantile(30, 0.001), 11.588, 0.3);
  // n = 100: 0.975 → 129.561, 0.025 → 74.222.
  EXPECT_NEAR(ChiSquareQuantile(100, 0.975), 129.561, 0.3);
  EXPECT_NEAR(ChiSquareQuantile(100, 0.025), 74.222, 0.3);
}

TEST(ConsistencySupport, HonestSigmaInBandScaledOut) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  ZStatistics z;
  for (int i = 0; i < 60; ++i) {
    const double sigma = 0.1 + 0.05 * i;
    z.Add(sigma * n01(rng), sigma);
  }
  EXPECT_TRUE(z.InBand(1e-3)) << z.Text();
  EXPECT_TRUE(z.BandFailsWhenScaled(1e-3)) << z.Text();
}

}  // namespace
}  // namespace shct::testing_util
