// rig/dp_calibration.h FormatDpHolds: the line `calibrate-dp` prints about its holds.
#include <gtest/gtest.h>

#include "rig/dp_calibration.h"

namespace shct {
namespace {

TEST(FormatDpHolds, AttitudesHoldsAndFramesKept) {
  DpResult r;
  r.distinct_attitudes = 3;
  r.frames_kept_per_attitude = {419, 437, 12};
  EXPECT_EQ(FormatDpHolds(r),
            "static attitudes: 3 distinct, 3 holds; frames kept per hold: 419 437 12\n");
  r.frames_kept_per_attitude.clear();
  r.distinct_attitudes = 0;
  EXPECT_EQ(FormatDpHolds(r),
            "static attitudes: 0 distinct, 0 holds; frames kept per hold:\n");
}

}  // namespace
}  // namespace shct
