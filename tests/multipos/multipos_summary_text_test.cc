// multipos/multipos_calibration.h FormatMultiposSummary: what `calibrate-static`
// prints before the calibration table, on a hand-made result.
#include <gtest/gtest.h>

#include "multipos/multipos_calibration.h"

namespace shct {
namespace {

TEST(FormatMultiposSummary, HoldsGaugeNormsAndGyrosWhenThereAreMoves) {
  MultiposResult r;
  for (int k = 0; k < 2; ++k) {
    MultiposHoldResidual h;
    h.gravity_dir = Eigen::Vector3d::UnitZ();
    h.hold.start_s = 0.5 + 7 * k;
    h.hold.end_s = 5.994 + 7 * k;
    h.hold.start = 50 + 700 * k;
    h.hold.end = h.hold.start + 550;
    r.holds.push_back(h);
  }
  r.gauge = "fixed by the channels";
  r.norm_rms_mm_s2 = 79.481;
  r.norm_within_mm_s2 = 79.43;
  r.norm_hold_mm_s2 = 2.834;
  r.initial_norm_rms_mm_s2 = 79.48;
  const std::string without = FormatMultiposSummary(r);
  EXPECT_EQ(without,
            "holds found: 2 (start s, end s, frames):\n"
            "   1      0.50      5.99     550\n"
            "   2      7.50     12.99     550\n"
            "frame: fixed by the channels\n"
            "|a| - g over the holds: 79.48 mm/s^2 rms (within holds 79.43, hold means "
            "2.83; linear initial guess 79.48)\n");
  r.gyro_moves = 1;
  r.gyro_angle_rms_deg = 0.0604;
  r.initial_gyro_angle_rms_deg = 0.0711;
  EXPECT_EQ(FormatMultiposSummary(r),
            without +
                "gyros: 1 moves, gravity carried by the gyros vs measured: 0.060 deg rms "
                "(initial 0.071 deg)\n");
}

}  // namespace
}  // namespace shct
