#include "cluster/cluster.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "core/uncertainty_budget.h"
#include "health/channel_selection.h"
#include "records/calibration_json.h"
#include "records/calibration_mat.h"

namespace shct {
namespace {

Calibration ClusterA() {
  Calibration c;
  for (int i = 0; i < 3; ++i) {
    AccelerometerCalibration a;
    a.channel = "acc_" + std::to_string(i + 1);
    a.sensitivity = 2e-6 + 1e-8 * i;
    a.axis = Eigen::Vector3d::Unit(i);
    a.offset = 2.5 + 0.01 * i;
    a.position_mm = Eigen::Vector3d(100, 10.0 * i, 40);
    a.std = AccelerometerStd{1e-9, 0.1, 1e-4, Eigen::Vector3d(0.5, 0.5, 0.5)};
    c.accelerometers.push_back(a);
  }
  c.session_offsets = {{"day1", {{"acc_1", {2.49, 1e-4}}, {"acc_2", {2.50, 1e-4}}}},
                       {"day2", {{"acc_1", {2.50, 1e-4}}}}};
  c.accelerometers[0].offset = 2.50;  // that of the last session listing acc_1
  c.covariance = {{"order", {"acc_1.S"}}, {"matrix", {{1e-18}}}};
  c.provenance = {{"method", "DP"}};
  return c;
}

Calibration ClusterG() {
  Calibration c;
  for (int j = 0; j < 3; ++j) {
    GyroscopeCalibration g;
    g.channel = "gyro_" + std::to_string(j + 1);
    g.sensitivity = 0.076;
    g.axis = Eigen::Vector3d::Unit(j);
    g.offset = 2.45;
    c.gyroscopes.push_back(g);
  }
  c.session_offsets = {{"day2", {{"gyro_1", {2.45, std::nullopt}}}},
                       {"day3", {{"gyro_2", {2.45, std::nullopt}}}}};
  c.provenance = {{"method", "gyro"}};
  return c;
}

TEST(ClusterTest, MergesAccelerometersFromAAndGyrosFromG) {
  Calibration a = ClusterA();
  Calibration g = ClusterG();
  // Stray sensors in the wrong cluster are not carried.
  GyroscopeCalibration stray;
  stray.channel = "gyro_9";
  stray.sensitivity = 0.07;
  a.gyroscopes.push_back(stray);
  a.gravity_mm_s2 = 9806.65;
  StatusOr<Calibration> c = MergeClusters(a, g);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->gravity_mm_s2, 9806.65);
  ASSERT_EQ(c->accelerometers.size(), 3u);
  ASSERT_EQ(c->gyroscopes.size(), 3u);
  EXPECT_EQ(c->accelerometers[2].position_mm, a.accelerometers[2].position_mm);
  EXPECT_TRUE(c->accelerometers[1].std.has_value());
  EXPECT_EQ(c->gyroscopes[1].sensitivity, 0.076);
  EXPECT_EQ(c->FindGyroscope("gyro_9"), nullptr);
  // Sessions: A's order, G's entries joined on day2, then G's own day3.
  ASSERT_EQ(c->session_offsets.size(), 3u);
  EXPECT_EQ(c->session_offsets[0].session, "day1");
  EXPECT_EQ(c->session_offsets[1].session, "day2");
  ASSERT_EQ(c->session_offsets[1].channels.size(), 2u);
  EXPECT_EQ(c->session_offsets[1].channels[1].first, "gyro_1");
  EXPECT_EQ(c->session_offsets[2].session, "day3");
  EXPECT_EQ(c->covariance["accelerometer_cluster"], a.covariance);
  EXPECT_FALSE(c->covariance.contains("gyroscope_cluster"));
  EXPECT_EQ(c->provenance["accelerometer_cluster"]["method"], "DP");
  EXPECT_EQ(c->provenance["gyroscope_cluster"]["method"], "gyro");
  EXPECT_EQ(c->provenance["ignored_channels"][0], "gyro_9 (in A)");
  // The merged calibration is a valid calibration file.
  StatusOr<Calibration> back = CalibrationFromJson(CalibrationToJson(*c), "merged");
  EXPECT_TRUE(back.ok()) << back.status().message();
}

TEST(ClusterTest, CopiesEachChannelsCovarianceBlockFromItsCluster) {
  // covariance.channels (calibrate-dp's, refine's blocks) of the kept channels at the
  // top level, where kinematics and impact read them; a stray channel's is not.
  Calibration a = ClusterA();
  Calibration g = ClusterG();
  const nlohmann::ordered_json block = {{"parameters", {"S"}}, {"matrix", {{1e-18}}}};
  a.covariance = {{"format", "shct-covariance/1"},
                  {"channels", {{"acc_2", block}, {"gyro_1", block}}}};
  g.covariance = {{"channels", {{"gyro_3", block}, {"acc_1", block}}}};
  StatusOr<Calibration> c = MergeClusters(a, g);
  ASSERT_TRUE(c.ok()) << c.status().message();
  const nlohmann::ordered_json& channels = c->covariance["channels"];
  EXPECT_EQ(channels.size(), 2u) << channels.dump();
  EXPECT_EQ(channels["acc_2"], block);
  EXPECT_EQ(channels["gyro_3"], block);
  EXPECT_EQ(c->covariance["accelerometer_cluster"], a.covariance);
  EXPECT_EQ(c->covariance["gyroscope_cluster"], g.covariance);
  // Without blocks in either cluster: none at the top level.
  StatusOr<Calibration> plain = MergeClusters(ClusterA(), ClusterG());
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->covariance.contains("channels"));
}

TEST(ClusterTest, CarriesEachChannelsUncertaintyBudgetFromItsCluster) {
  Calibration a = ClusterA();
  Calibration g = ClusterG();
  ChannelBudget acc, gyro, stray;
  acc.channel = a.accelerometers[0].channel;
  acc[budget::kSensitivity].Add(budget::kSoPositions, 2e-9);
  gyro.channel = g.gyroscopes[0].channel;
  gyro[budget::kSensitivity].Add(budget::kEncoderResolution, 3e-5);
  stray.channel = g.gyroscopes[1].channel;  // a gyro budget in A: not G's, not carried
  stray[budget::kSensitivity].Add(budget::kStatistical, 1.0);
  a.provenance[kUncertaintyBudgetKey] = BudgetJson({acc, stray});
  g.provenance[kUncertaintyBudgetKey] = BudgetJson({gyro});
  StatusOr<Calibration> c = MergeClusters(a, g);
  ASSERT_TRUE(c.ok()) << c.status().message();
  const std::vector<ChannelBudget> merged = ProvenanceBudgets(c->provenance);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].channel, acc.channel);
  EXPECT_DOUBLE_EQ(merged[0].Find(budget::kSensitivity)->Of(budget::kSoPositions), 2e-9);
  EXPECT_EQ(merged[1].channel, gyro.channel);
  EXPECT_DOUBLE_EQ(merged[1].Find(budget::kSensitivity)->Sigma(), 3e-5);
}

TEST(ClusterTest, MergesTheCrossChannelModesByName) {
  // A (DP) and G (gyro) both moved by the same rig parameter: one mode over A's
  // accelerometers and G's gyros (issue 18); a mode of one cluster only stays; the
  // stray gyro of A does not enter the merged mode.
  Calibration a = ClusterA();
  Calibration g = ClusterG();
  GyroscopeCalibration stray;
  stray.channel = "gyro_9";
  stray.sensitivity = 0.07;
  a.gyroscopes.push_back(stray);
  ChannelModeDelta da, dg;
  da.position_mm = Eigen::Vector3d(0, 0.05, 0);
  dg.axis = Eigen::Vector3d(0, 1e-4, 0);
  a.modes = {{"dp.yaml mount rotation x",
              "rig_geometry",
              {{"acc_1", da}, {"acc_2", da}, {"gyro_9", dg}}},
             {"g0", "gravity", {{"acc_1", da}}}};
  g.modes = {
      {"dp.yaml mount rotation x", "rig_geometry", {{"gyro_1", dg}, {"gyro_2", dg}}},
      {"sample rate (ppm) of s.yaml", "time_base", {{"gyro_3", dg}}}};
  StatusOr<Calibration> c = MergeClusters(a, g);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->modes.size(), 3u);
  const CalibrationMode& rot = c->modes[0];
  EXPECT_EQ(rot.name, "dp.yaml mount rotation x");
  ASSERT_EQ(rot.channels.size(), 4u);
  EXPECT_NE(rot.Find("acc_2"), nullptr);
  EXPECT_NE(rot.Find("gyro_2"), nullptr);
  EXPECT_EQ(rot.Find("gyro_9"), nullptr);
  EXPECT_EQ(rot.Find("acc_1")->position_mm, da.position_mm);
  EXPECT_EQ(rot.Find("gyro_1")->axis, dg.axis);
  EXPECT_EQ(c->modes[1].name, "g0");
  EXPECT_EQ(c->modes[2].component, "time_base");
  // Written and read back (every channel of a mode is in the merged calibration).
  StatusOr<Calibration> back = CalibrationFromJson(CalibrationToJson(*c), "m.json");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->modes.size(), 3u);
  // --exclude_channels takes the channels out of the modes, and a mode left empty.
  ASSERT_TRUE(ExcludeChannels({"acc_1", "acc_2"}, &*c, "m.json").ok());
  ASSERT_EQ(c->modes.size(), 2u);
  EXPECT_EQ(c->modes[0].channels.size(), 2u);
  EXPECT_EQ(c->modes[1].component, "time_base");
}

TEST(ClusterTest, RefusesEmptyClusters) {
  StatusOr<Calibration> c = MergeClusters(ClusterG(), ClusterG());
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("no accelerometers"), std::string::npos);
  c = MergeClusters(ClusterA(), ClusterA());
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("no gyroscopes"), std::string::npos);
}

TEST(ClusterTest, SavesJsonAndMat) {
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(WriteCalibrationJson(dir + "/cluster_A.json", ClusterA()).ok());
  ASSERT_TRUE(WriteCalibrationJson(dir + "/cluster_G.json", ClusterG()).ok());
  const Status st =
      SaveClusterFiles(dir + "/cluster_A.json", dir + "/cluster_G.json",
                       dir + "/cluster_helmet.json", dir + "/cluster_helmet.mat");
  ASSERT_TRUE(st.ok()) << st.message();
  StatusOr<Calibration> json = ReadCalibrationJson(dir + "/cluster_helmet.json");
  ASSERT_TRUE(json.ok()) << json.status().message();
  EXPECT_EQ(json->provenance["accelerometer_cluster_file"], dir + "/cluster_A.json");
  StatusOr<Calibration> mat = ReadCalibrationMat(dir + "/cluster_helmet.mat");
  ASSERT_TRUE(mat.ok()) << mat.status().message();
  EXPECT_EQ(mat->accelerometers.size(), 3u);
  EXPECT_EQ(mat->gyroscopes.size(), 3u);
  // G as A: refused, nothing written.
  const std::string out = dir + "/cluster_never.json";
  std::remove(out.c_str());
  const Status bad =
      SaveClusterFiles(dir + "/cluster_G.json", dir + "/cluster_G.json", out, "");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("cluster_G.json"), std::string::npos) << bad.message();
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
}

// A channel marked unusable by its calibration command stays marked in the merged
// calibration (on main the mark did not exist: save-cluster accepted a dead channel
// silently), and save-cluster says so.
TEST(ClusterTest, CarriesHealthMarksAndSaysSo) {
  Calibration a = ClusterA();
  a.accelerometers[1].health = ChannelHealth{"dead", "calibrate-dp", "dp_static.csv",
                                             "constant 2.5013 V over 16000 frames"};
  Calibration g = ClusterG();
  g.gyroscopes[2].health = ChannelHealth{"railed", "calibrate-gyro", "dp_dynamic.csv",
                                         "at the 5 V rail in 30.0 % of 4801 frames"};
  StatusOr<Calibration> merged = MergeClusters(a, g);
  ASSERT_TRUE(merged.ok());
  const auto marks = merged->MarkedChannels();
  ASSERT_EQ(marks.size(), 2u);
  EXPECT_EQ(marks[0].first, "acc_2");
  EXPECT_EQ(marks[1].first, "gyro_3");
  EXPECT_EQ(marks[1].second.state, "railed");

  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(WriteCalibrationJson(dir + "/health_A.json", a).ok());
  ASSERT_TRUE(WriteCalibrationJson(dir + "/health_G.json", g).ok());
  Warnings w;
  const std::string out = dir + "/health_helmet.json";
  ASSERT_TRUE(SaveClusterFiles(dir + "/health_A.json", dir + "/health_G.json", out,
                               dir + "/health_helmet.mat", {}, &w)
                  .ok());
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].message,
            dir +
                "/health_A.json: acc_2 is marked dead (calibrate-dp, dp_static.csv: "
                "constant 2.5013 V over 16000 frames); the mark is carried into " +
                out + " (not into " + dir +
                "/health_helmet.mat, which has no field for it), which kinematics "
                "refuses until the channel is excluded (--exclude_channels=acc_2)");
  StatusOr<Calibration> back = ReadCalibrationJson(out);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->MarkedChannels().size(), 2u);
}

}  // namespace
}  // namespace shct
