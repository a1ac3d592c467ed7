// multipos_drift.h on hand-made calibrations: one code path serves accelerometers
// and gyros, so the same hand-derived Δ, z and flags must come out of both, in the
// order accelerometers then gyros, channels missing from either side left out.

#include "multipos/multipos_drift.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "core/units.h"

namespace shct {
namespace {

Eigen::Vector3d Turned(const Eigen::Vector3d& axis,
                       const Eigen::Vector3d& about,
                       double deg) {
  return Eigen::AngleAxisd(deg * kDegToRad, about) * axis;
}

// now: acc_1 (with std), acc_2 (no std), acc_3 (not in the reference), gyro_1.
// reference: acc_1, acc_2, gyro_1, gyro_2 (not in now).
struct Pair {
  Calibration now, reference;
};

Pair MakePair() {
  Pair p;
  AccelerometerCalibration a1;
  a1.channel = "acc_1";
  a1.sensitivity = 2.0e-3;
  a1.axis = Eigen::Vector3d::UnitX();
  a1.offset = 1.0;
  a1.std = AccelerometerStd{1e-5, 0.1, 1e-3, std::nullopt};
  AccelerometerCalibration r1 = a1;
  r1.sensitivity = 1.98e-3;
  r1.axis = Turned(Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), 0.3);
  r1.offset = 1.002;
  r1.std = AccelerometerStd{2e-5, 0.2, 0.0, std::nullopt};
  AccelerometerCalibration a2;
  a2.channel = "acc_2";
  a2.sensitivity = 1e-3;
  a2.axis = Eigen::Vector3d::UnitY();
  AccelerometerCalibration r2 = a2;
  r2.offset = 0.5;
  AccelerometerCalibration a3 = a2;
  a3.channel = "acc_3";
  p.now.accelerometers = {a1, a2, a3};
  p.reference.accelerometers = {r2, r1};  // order of the reference does not matter

  GyroscopeCalibration g1;
  g1.channel = "gyro_1";
  g1.sensitivity = 0.08;
  g1.axis = Eigen::Vector3d::UnitZ();
  g1.offset = 2.5;
  g1.std = GyroscopeStd{1e-4, 0.05, 1e-5};
  GyroscopeCalibration q1 = g1;
  q1.sensitivity = 0.0796;
  q1.axis = Turned(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 0.1);
  q1.std.reset();
  GyroscopeCalibration q2 = g1;
  q2.channel = "gyro_2";
  p.now.gyroscopes = {g1};
  p.reference.gyroscopes = {q1, q2};
  return p;
}

TEST(MultiposDrift, AccelerometersAndGyrosByTheSameRule) {
  const Pair p = MakePair();
  const std::vector<ChannelDrift> d = CompareCalibrations(p.now, p.reference, 1.5);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].channel, "acc_1");
  EXPECT_EQ(d[1].channel, "acc_2");
  EXPECT_EQ(d[2].channel, "gyro_1");
  EXPECT_FALSE(d[0].gyro);
  EXPECT_FALSE(d[1].gyro);
  EXPECT_TRUE(d[2].gyro);

  // acc_1, by hand: ΔS = 2e-5, ΔS/S_ref = 2e-5/1.98e-3, σ_S = √(1e-10 + 4e-10);
  // Δaxis = 0.3°, σ = √(0.1² + 0.2²)°; ΔO = −0.002, σ = 1e-3 (the reference's 0):
  // z = 0.894, 1.342, −2.0, flagged at 1.5 by the offset alone.
  EXPECT_NEAR(d[0].d_sensitivity, 2e-5, 1e-15);
  EXPECT_NEAR(d[0].relative_sensitivity, 2e-5 / 1.98e-3, 1e-12);
  EXPECT_NEAR(d[0].d_axis_deg, 0.3, 1e-9);
  EXPECT_NEAR(d[0].d_offset, -0.002, 1e-12);
  EXPECT_NEAR(d[0].z_sensitivity, 2e-5 / std::sqrt(5e-10), 1e-9);
  EXPECT_NEAR(d[0].z_axis, 0.3 / std::sqrt(0.05), 1e-8);
  EXPECT_NEAR(d[0].z_offset, -2.0, 1e-9);
  EXPECT_TRUE(d[0].flagged);

  // acc_2: no std on either side, so every combined σ is 0 and every z NaN; ΔO = −0.5.
  EXPECT_EQ(d[1].d_sensitivity, 0.0);
  EXPECT_EQ(d[1].d_axis_deg, 0.0);
  EXPECT_EQ(d[1].d_offset, -0.5);
  EXPECT_TRUE(std::isnan(d[1].z_sensitivity));
  EXPECT_TRUE(std::isnan(d[1].z_axis));
  EXPECT_TRUE(std::isnan(d[1].z_offset));
  EXPECT_FALSE(d[1].flagged);

  // gyro_1, the same rule: ΔS = 4e-4 over σ 1e-4 (the reference has no std): z = 4;
  // Δaxis 0.1° over 0.05°: z = 2; ΔO = 0: z = 0. Flagged (4 and 2 > 1.5).
  EXPECT_NEAR(d[2].d_sensitivity, 4e-4, 1e-15);
  EXPECT_NEAR(d[2].relative_sensitivity, 4e-4 / 0.0796, 1e-12);
  EXPECT_NEAR(d[2].d_axis_deg, 0.1, 1e-9);
  EXPECT_EQ(d[2].d_offset, 0.0);
  EXPECT_NEAR(d[2].z_sensitivity, 4.0, 1e-9);
  EXPECT_NEAR(d[2].z_axis, 2.0, 1e-7);
  EXPECT_EQ(d[2].z_offset, 0.0);
  EXPECT_TRUE(d[2].flagged);

  // At 5 σ nothing is flagged (the largest |z| is 4).
  for (const ChannelDrift& c : CompareCalibrations(p.now, p.reference, 5.0))
    EXPECT_FALSE(c.flagged) << c.channel;
}

TEST(MultiposDrift, TableAndJson) {
  const Pair p = MakePair();
  const std::vector<ChannelDrift> d = CompareCalibrations(p.now, p.reference, 1.5);
  const std::string table = FormatDriftTable(d, 1.5);
  EXPECT_NE(table.find("flagged beyond 1.5 σ"), std::string::npos) << table;
  // acc_1: ΔS/S = 1.010 %, z 0.9; Δaxis 0.300°, z 1.3; ΔO −0.002, z −2.0.
  EXPECT_NE(table.find("  acc_1            1.010%      0.9      0.300      1.3       "
                       "-0.002     -2.0  DRIFT\n"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("2 channel(s) flagged\n"), std::string::npos) << table;

  const nlohmann::ordered_json j = DriftJson(d, 1.5, "C0.json");
  EXPECT_EQ(j["reference"], "C0.json");
  EXPECT_EQ(j["max_sigmas"].get<double>(), 1.5);
  EXPECT_EQ(j["flagged"].get<int>(), 2);
  ASSERT_EQ(j["channels"].size(), 3u);
  EXPECT_TRUE(j["channels"][1]["z_sensitivity"].is_null());  // combined σ 0
  EXPECT_TRUE(j["channels"][1]["z_offset"].is_null());
  EXPECT_EQ(j["channels"][2]["gyro"], true);
  EXPECT_NEAR(j["channels"][2]["z_sensitivity"].get<double>(), 4.0, 1e-9);
}

}  // namespace
}  // namespace shct
