// verify/summary.h: a calibration compared with a truth of another session's offsets
// takes that session's (WithSessionOffsets), and the comparison then sees only the
// errors it should.
#include "verify/summary.h"

#include <gtest/gtest.h>

#include <string>

namespace shct {
namespace {

Calibration TwoSessions() {
  Calibration c;
  AccelerometerCalibration a;
  a.channel = "acc_1";
  a.sensitivity = 2e-6;
  a.axis = Eigen::Vector3d::UnitX();
  a.offset = 2.52;  // the last session's (S2)
  c.accelerometers = {a, a};
  c.accelerometers[1].channel = "acc_2";
  GyroscopeCalibration g;
  g.channel = "gyro_1";
  g.sensitivity = 1e-3;
  g.axis = Eigen::Vector3d::UnitZ();
  g.offset = 1.21;
  c.gyroscopes = {g};
  ChannelOffset o;
  o.offset = 2.50;
  ChannelOffset og;
  og.offset = 1.20;
  // S1 lists acc_1 and gyro_1, not acc_2.
  c.session_offsets = {{"S1", {{"acc_1", o}, {"gyro_1", og}}},
                       {"S2", {{"acc_1", o}, {"acc_2", o}, {"gyro_1", og}}}};
  c.session_offsets[1].channels[0].second.offset = 2.52;
  return c;
}

TEST(WithSessionOffsets, TakesTheSessionsOffsetsAndKeepsTheOthers) {
  const Calibration c = TwoSessions();
  const Calibration s1 = WithSessionOffsets(c, "S1");
  EXPECT_EQ(s1.accelerometers[0].offset, 2.50);
  EXPECT_EQ(s1.accelerometers[1].offset, 2.52);  // acc_2 has none in S1: its own
  EXPECT_EQ(s1.gyroscopes[0].offset, 1.20);
  const Calibration none = WithSessionOffsets(c, "S9");
  EXPECT_EQ(none.accelerometers[0].offset, 2.52);
  EXPECT_EQ(none.gyroscopes[0].offset, 1.21);
  // Compared with itself in S1's offsets: no error; with the top level: 20 mV on acc_1.
  EXPECT_EQ(CompareAccelerometers(s1, WithSessionOffsets(c, "S1")).offset_mv_rms, 0.0);
  EXPECT_NEAR(CompareAccelerometers(s1, c).offset_mv_rms, 20.0 / std::sqrt(2.0), 1e-9);
}

}  // namespace
}  // namespace shct
