// core/format.h against hand-written texts.
#include "core/format.h"

#include <gtest/gtest.h>

namespace shct {
namespace {

TEST(Format, NumbersHaveSensiblePrecision) {
  using internal::FormatDuration;
  using internal::FormatPercent;
  using internal::FormatSignificant;
  EXPECT_EQ(FormatDuration(0.009899999999998244), "9.90 ms");
  EXPECT_EQ(FormatDuration(0.0104), "10.4 ms");
  EXPECT_EQ(FormatDuration(0.0009997), "1.00 ms");
  EXPECT_EQ(FormatDuration(2.5e-7), "250 ns");
  EXPECT_EQ(FormatDuration(21.75), "21.8 s");
  EXPECT_EQ(FormatPercent(0.009999999), "1.0 %");
  EXPECT_EQ(FormatSignificant(100.0099974, 6), "100.010");
  EXPECT_EQ(FormatSignificant(9.9996, 3), "10.0");
  EXPECT_EQ(internal::FormatDurationRange(0.009, 0.0104), "9.00\u201310.4 ms");
  EXPECT_EQ(internal::FormatDurationLike(0.00026, 0.01), "0.260 ms");
}

TEST(Format, ShortestRoundTripAndPrintfG) {
  using internal::FormatG;
  using internal::FormatNumber;
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(9810.0), "9810");
  EXPECT_EQ(FormatNumber(2.04e-6), "2.04e-06");
  EXPECT_EQ(FormatG(0.000123456, 3), "0.000123");
  EXPECT_EQ(FormatG(1234567.0, 3), "1.23e+06");
  EXPECT_EQ(FormatG(999.96, 4), "1000");
  EXPECT_EQ(FormatG(1.0 / 3.0, 7), "0.3333333");
  EXPECT_EQ(internal::FormatFixed(2.0 / 3.0, 2), "0.67");
  EXPECT_EQ(internal::FormatFixed(-1e300, 0).size(), 302u);  // no truncation
}

}  // namespace
}  // namespace shct
