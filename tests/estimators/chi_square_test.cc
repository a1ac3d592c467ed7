// Normal and χ² quantiles (estimators/chi_square.h) against printed tables
// (Abramowitz & Stegun 26.2 and 26.4): Φ⁻¹ to 1e-6, χ²₂ exact, Wilson–Hilferty within
// its stated 1 % for n ≥ 10.
#include "estimators/chi_square.h"

#include <gtest/gtest.h>

#include <cmath>

namespace shct {
namespace {

TEST(ChiSquareTest, NormalQuantileMatchesTheTable) {
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.975), 1.959964, 1e-6);
  EXPECT_NEAR(NormalQuantile(0.999), 3.090232, 1e-6);
  EXPECT_NEAR(NormalQuantile(1e-4), -3.719016, 1e-6);
  EXPECT_TRUE(std::isnan(NormalQuantile(0.0)));
  EXPECT_TRUE(std::isnan(NormalQuantile(1.0)));
}

TEST(ChiSquareTest, UpperQuantilesMatchTheTable) {
  // n = 2: P(χ²₂ > x) = e^{−x/2} exactly.
  EXPECT_DOUBLE_EQ(ChiSquareUpperQuantile(2, 1e-4), -2.0 * std::log(1e-4));
  // Table values of χ²ₙ(1 − α).
  EXPECT_NEAR(ChiSquareUpperQuantile(10, 0.001) / 29.588, 1.0, 0.01);
  EXPECT_NEAR(ChiSquareUpperQuantile(20, 0.001) / 45.315, 1.0, 0.01);
  EXPECT_NEAR(ChiSquareUpperQuantile(18, 0.05) / 28.869, 1.0, 0.01);
  EXPECT_NEAR(ChiSquareUpperQuantile(30, 0.01) / 50.892, 1.0, 0.01);
  EXPECT_TRUE(std::isnan(ChiSquareUpperQuantile(0.5, 0.1)));
  EXPECT_TRUE(std::isnan(ChiSquareUpperQuantile(10, 0.0)));
}

}  // namespace
}  // namespace shct
