// The cross-channel modes of a calibration's covariance (issue 18; core/calibration.h
// CalibrationMode, records/calibration_json.h "covariance.modes"): read, written back
// exactly, absent in old files, and every kind of bad entry refused with its path.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "records/calibration_json.h"

namespace shct {
namespace {

using ::testing::HasSubstr;

// Two channels and a covariance with other free-form keys; `modes` is the JSON of
// covariance.modes (omitted when empty).
std::string WithModes(const std::string& modes) {
  return std::string(R"({"format": "shct-calibration/1",
"accelerometers": [{"channel": "acc_1", "sensitivity": 2e-6, "axis": [1, 0, 0],
  "offset": 2.5, "position_mm": [105, 0, 40],
  "std": {"sensitivity": 1e-9, "axis_deg": 0.1, "offset": 1e-3,
          "position_mm": [0.1, 0.1, 0.1]}}],
"gyroscopes": [{"channel": "gyro_1", "sensitivity": 0.076, "axis": [0, 0, 1],
  "offset": 2.5}],
"covariance": {"format": "shct-covariance/1")") +
         (modes.empty() ? "" : ", \"modes\": " + modes) + "}}";
}

std::string ErrorOf(const std::string& text) {
  StatusOr<Calibration> c = ParseCalibrationJson(text, "c.json");
  return c.ok() ? "" : c.status().message();
}

constexpr const char* kMode =
    R"([{"name": "dp_rig.yaml mount origin y", "component": "rig_geometry",
         "channels": {"acc_1": {"sensitivity": 1e-10, "axis": [0, 1e-4, 0],
                                "offset": -2e-5, "position_mm": [0, 0.05, 0]},
                      "gyro_1": {"sensitivity": 3e-6}}}])";

TEST(CalibrationModes, ReadAndWrittenBackExactly) {
  StatusOr<Calibration> c = ParseCalibrationJson(WithModes(kMode), "c.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->modes.size(), 1u);
  const CalibrationMode& m = c->modes[0];
  EXPECT_EQ(m.name, "dp_rig.yaml mount origin y");
  EXPECT_EQ(m.component, "rig_geometry");
  ASSERT_EQ(m.channels.size(), 2u);
  const ChannelModeDelta* a = m.Find("acc_1");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->sensitivity, 1e-10);
  EXPECT_EQ(a->axis, Eigen::Vector3d(0, 1e-4, 0));
  EXPECT_EQ(a->offset, -2e-5);
  EXPECT_EQ(a->position_mm, Eigen::Vector3d(0, 0.05, 0));
  const ChannelModeDelta* g = m.Find("gyro_1");
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->sensitivity, 3e-6);  // the keys not given are 0
  EXPECT_EQ(g->axis, Eigen::Vector3d::Zero());
  // Held apart from the free-form covariance, which keeps its other keys.
  EXPECT_FALSE(c->covariance.contains("modes"));
  EXPECT_EQ(c->covariance["format"], "shct-covariance/1");

  const nlohmann::ordered_json j = CalibrationToJson(*c);
  ASSERT_TRUE(j["covariance"].contains("modes"));
  StatusOr<Calibration> back = CalibrationFromJson(j, "back.json");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->modes.size(), 1u);
  EXPECT_EQ(back->modes[0].name, m.name);
  EXPECT_EQ(back->modes[0].Find("acc_1")->position_mm, a->position_mm);
  EXPECT_EQ(back->modes[0].Find("gyro_1")->sensitivity, 3e-6);
  EXPECT_EQ(CalibrationToJson(*back), j);
}

TEST(CalibrationModes, AbsentInOldFilesAndWrittenOnlyWhenThere) {
  StatusOr<Calibration> c = ParseCalibrationJson(WithModes(""), "c.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_TRUE(c->modes.empty());
  EXPECT_FALSE(CalibrationToJson(*c)["covariance"].contains("modes"));
  // Modes without any other covariance: the writer makes the object.
  Calibration bare = *c;
  bare.covariance = nullptr;
  bare.modes.push_back({"g0", "gravity", {{"acc_1", ChannelModeDelta{}}}});
  const nlohmann::ordered_json j = CalibrationToJson(bare);
  ASSERT_TRUE(j["covariance"].is_object());
  EXPECT_EQ(j["covariance"]["modes"][0]["name"], "g0");
}

TEST(CalibrationModes, BadEntriesAreRefusedWithTheirPath) {
  EXPECT_EQ(ErrorOf(WithModes("{}")),
            "c.json: covariance.modes: expected an array, got an object");
  EXPECT_THAT(ErrorOf(WithModes(R"([{"component": "gravity", "channels": {}}])")),
              HasSubstr("covariance.modes[0]"));
  EXPECT_THAT(
      ErrorOf(WithModes(R"([{"name": "g0", "component": "gravity", "channels": {}},
                             {"name": "g0", "component": "gravity", "channels": {}}])")),
      HasSubstr("c.json: covariance.modes[1].name: duplicate mode \"g0\" (also "
                "covariance.modes[0])"));
  EXPECT_THAT(
      ErrorOf(
          WithModes(R"([{"name": "g0", "component": "gravitation", "channels": {}}])")),
      HasSubstr("c.json: covariance.modes[0].component: expected a budget component "
                "(statistical, "));
  EXPECT_THAT(ErrorOf(WithModes(R"([{"name": "g0", "component": "gravity"}])")),
              HasSubstr("covariance.modes[0]"));
  EXPECT_THAT(
      ErrorOf(WithModes(
          R"([{"name": "g0", "component": "gravity", "channels": {"acc_9": {}}}])")),
      HasSubstr("c.json: covariance.modes[0].channels.acc_9: channel \"acc_9\" is "
                "not among the accelerometers and gyroscopes"));
  EXPECT_THAT(
      ErrorOf(WithModes(
          R"([{"name": "g0", "component": "gravity", "channels": {"acc_1": {"axis": [1, 0]}}}])")),
      HasSubstr("c.json: covariance.modes[0].channels.acc_1.axis: expected 3 numbers"));
  EXPECT_THAT(
      ErrorOf(WithModes(
          R"([{"name": "g0", "component": "gravity", "channels": {"acc_1": {"sensitivity": "x"}}}])")),
      HasSubstr("covariance.modes[0].channels.acc_1.sensitivity"));
  EXPECT_THAT(
      ErrorOf(WithModes(
          R"([{"name": "g0", "component": "gravity", "channels": {"gyro_1": {"position_mm": [0, 0, 0]}}}])")),
      HasSubstr(
          "c.json: covariance.modes[0].channels.gyro_1.position_mm: a gyroscope has "
          "no position"));
}

TEST(CalibrationModes, AWriterRefusesAModeOfAChannelItDoesNotHave) {
  StatusOr<Calibration> c = ParseCalibrationJson(WithModes(kMode), "c.json");
  ASSERT_TRUE(c.ok());
  c->gyroscopes.clear();
  StatusOr<std::string> text = FormatCalibrationJson("out.json", *c);
  ASSERT_FALSE(text.ok());
  EXPECT_THAT(text.status().message(), HasSubstr("channel \"gyro_1\" is not among"));
}

}  // namespace
}  // namespace shct
