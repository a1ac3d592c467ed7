// Tests of the helmet calibration JSON (SPEC §5.4): the SPEC's example, exact round
// trips (values, std, session offsets in file order, free-form covariance and
// provenance), the written layout, and one test per kind of bad input.

#include "records/calibration_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

namespace shct {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

class CalibrationJsonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("shct_calibration_json_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string ErrorOf(const std::string& text) {
    StatusOr<Calibration> c = ParseCalibrationJson(text, "c.json");
    return c.ok() ? "" : c.status().message();
  }
  // A valid file whose only accelerometer entry is `acc` (one line, line 3).
  static std::string WithAccelerometer(const std::string& acc) {
    return "{\"format\": \"shct-calibration/1\",\n\"accelerometers\": [\n" + acc + "\n]}";
  }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  }

  fs::path dir_;
};

constexpr const char* kGoodAcc =
    "{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": [1, 0, 0], "
    "\"offset\": 2.5, \"position_mm\": [105, 0, 40]}";

TEST_F(CalibrationJsonTest, SpecExampleParses) {
  // SPEC §5.4 with its "..." filled in.
  const std::string text = R"({
  "format": "shct-calibration/1",
  "gravity_mm_s2": 9810,
  "accelerometers": [
    {"channel": "acc_1", "sensitivity": 2.04e-6, "axis": [1, 0, 0],
     "offset": 2.5, "position_mm": [105.0, 0.0, 40.0],
     "std": {"sensitivity": 1e-9, "axis_deg": 0.2, "offset": 0.001, "position_mm": [0.5, 0.4, 0.3]}}
  ],
  "gyroscopes": [
    {"channel": "gyro_1", "sensitivity": 0.076, "axis": [1, 0, 0], "offset": 2.5}
  ],
  "covariance": {"order": ["acc_1.S"], "matrix": [[1e-18]]},
  "provenance": {"method": "calibrate-dp", "tool": "shct 0.1.0"}
})";
  StatusOr<Calibration> c = ParseCalibrationJson(text, "helmet.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->gravity_mm_s2, 9810.0);
  ASSERT_EQ(c->accelerometers.size(), 1u);
  const AccelerometerCalibration& a = c->accelerometers[0];
  EXPECT_EQ(a.channel, "acc_1");
  EXPECT_EQ(a.sensitivity, 2.04e-6);
  EXPECT_EQ(a.axis, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(a.offset, 2.5);
  EXPECT_EQ(a.position_mm, Eigen::Vector3d(105, 0, 40));
  ASSERT_TRUE(a.std.has_value());
  EXPECT_EQ(a.std->sensitivity, 1e-9);
  EXPECT_EQ(a.std->axis_deg, 0.2);
  EXPECT_EQ(a.std->offset, 0.001);
  ASSERT_TRUE(a.std->position_mm.has_value());
  EXPECT_EQ(*a.std->position_mm, Eigen::Vector3d(0.5, 0.4, 0.3));
  ASSERT_EQ(c->gyroscopes.size(), 1u);
  EXPECT_EQ(c->gyroscopes[0].channel, "gyro_1");
  EXPECT_EQ(c->gyroscopes[0].sensitivity, 0.076);
  EXPECT_FALSE(c->gyroscopes[0].std.has_value());
  EXPECT_EQ(c->covariance["matrix"][0][0].get<double>(), 1e-18);
  EXPECT_EQ(c->provenance["method"], "calibrate-dp");
  EXPECT_TRUE(c->session_offsets.empty());
  ASSERT_NE(c->FindGyroscope("gyro_1"), nullptr);
}

TEST_F(CalibrationJsonTest, OptionalPartsMayBeAbsent) {
  // A gyro-only cluster G: no accelerometers, default gravity, no std/covariance.
  StatusOr<Calibration> c = ParseCalibrationJson(
      R"({"format": "shct-calibration/1", "gyroscopes": [
           {"channel": "gyro_2", "sensitivity": 0.07, "axis": [0, 0, 1], "offset": -1}],
          "future_key": [1, 2, 3]})",
      "G.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->gravity_mm_s2, 9810.0);
  EXPECT_TRUE(c->accelerometers.empty());
  ASSERT_EQ(c->gyroscopes.size(), 1u);
  EXPECT_EQ(c->gyroscopes[0].offset, -1.0);
  EXPECT_TRUE(c->covariance.is_null());
  EXPECT_TRUE(c->provenance.is_null());
}

Calibration HandWritten() {
  Calibration c;
  c.gravity_mm_s2 = 9806.65;
  AccelerometerCalibration a1;
  a1.channel = "acc_1";
  a1.sensitivity = 2.04e-6;
  a1.axis = Eigen::Vector3d(0, 0, -1);
  a1.offset = 2.5;
  a1.position_mm = Eigen::Vector3d(105.0, -0.1, 40.0);
  a1.std = AccelerometerStd{1.5e-9, 0.25, 1.0 / 3.0, Eigen::Vector3d(0.5, 0.25, 0.125)};
  AccelerometerCalibration a2;
  a2.channel = "acc_2";
  a2.sensitivity = 1.0 / 7.0;  // all 17 digits needed
  a2.axis = Eigen::Vector3d(0, 1, 0);
  a2.offset = -0.0125;
  a2.position_mm = Eigen::Vector3d(1e-3, 2e5, -3.5);
  a2.std = AccelerometerStd{1e-9, 0.5, 0.01, std::nullopt};
  c.accelerometers = {a1, a2};
  GyroscopeCalibration g;
  g.channel = "gyro_1";
  g.sensitivity = 0.076;
  g.axis = Eigen::Vector3d(1, 0, 0);
  g.offset = 2.5;
  g.std = GyroscopeStd{1e-4, 0.3, 0.002};
  c.gyroscopes = {g};
  // Deliberately not in sorted order: the file order must be kept.
  c.session_offsets = {
      {"2026-12-02", {{"acc_2", {0.5, 0.01}}, {"acc_1", {0.25, std::nullopt}}}},
      {"2026-11-30", {{"gyro_1", {2.5, 0.001}}}},
  };
  c.covariance = nlohmann::ordered_json::parse(
      R"({"order": ["acc_1.S", "acc_1.O"], "matrix": [[1e-18, 0], [0, 4e-6]]})");
  c.provenance = nlohmann::ordered_json::parse(
      R"({"method": "refine", "trials": ["S1.yaml", "S2.yaml"], "version": "0.1.0"})");
  return c;
}

TEST_F(CalibrationJsonTest, RoundTripIsExact) {
  const Calibration c = HandWritten();
  const std::string path = Path("helmet.json");
  ASSERT_TRUE(WriteCalibrationJson(path, c).ok());
  StatusOr<Calibration> back = ReadCalibrationJson(path);
  ASSERT_TRUE(back.ok()) << back.status().message();

  // Exact equality throughout: doubles are written in shortest round-trip form.
  EXPECT_EQ(back->gravity_mm_s2, 9806.65);
  ASSERT_EQ(back->accelerometers.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const AccelerometerCalibration& x = c.accelerometers[i];
    const AccelerometerCalibration& y = back->accelerometers[i];
    EXPECT_EQ(y.channel, x.channel);
    EXPECT_EQ(y.sensitivity, x.sensitivity);
    EXPECT_EQ(y.axis, x.axis);
    EXPECT_EQ(y.offset, x.offset);
    EXPECT_EQ(y.position_mm, x.position_mm);
    ASSERT_TRUE(y.std.has_value());
    EXPECT_EQ(y.std->sensitivity, x.std->sensitivity);
    EXPECT_EQ(y.std->axis_deg, x.std->axis_deg);
    EXPECT_EQ(y.std->offset, x.std->offset);
    EXPECT_EQ(y.std->position_mm.has_value(), x.std->position_mm.has_value());
  }
  EXPECT_EQ(back->accelerometers[1].sensitivity, 1.0 / 7.0);
  EXPECT_EQ(*back->accelerometers[0].std->position_mm, Eigen::Vector3d(0.5, 0.25, 0.125));
  ASSERT_EQ(back->gyroscopes.size(), 1u);
  EXPECT_EQ(back->gyroscopes[0].sensitivity, 0.076);
  ASSERT_TRUE(back->gyroscopes[0].std.has_value());
  EXPECT_EQ(back->gyroscopes[0].std->axis_deg, 0.3);

  ASSERT_EQ(back->session_offsets.size(), 2u);
  EXPECT_EQ(back->session_offsets[0].session, "2026-12-02");
  EXPECT_EQ(back->session_offsets[1].session, "2026-11-30");
  ASSERT_EQ(back->session_offsets[0].channels.size(), 2u);
  EXPECT_EQ(back->session_offsets[0].channels[0].first, "acc_2");
  EXPECT_EQ(back->session_offsets[0].channels[0].second.offset, 0.5);
  EXPECT_EQ(back->session_offsets[0].channels[0].second.std, 0.01);
  EXPECT_EQ(back->session_offsets[0].channels[1].first, "acc_1");
  EXPECT_FALSE(back->session_offsets[0].channels[1].second.std.has_value());
  EXPECT_EQ(back->session_offsets[1].channels[0].second.offset, 2.5);

  EXPECT_EQ(back->covariance, c.covariance);
  EXPECT_EQ(back->provenance, c.provenance);
}

TEST_F(CalibrationJsonTest, FileHoldsWhatCalibrationToJsonSays) {
  const Calibration c = HandWritten();
  const std::string path = Path("helmet.json");
  ASSERT_TRUE(WriteCalibrationJson(path, c).ok());
  const std::string text = Slurp(path);
  EXPECT_EQ(nlohmann::ordered_json::parse(text), CalibrationToJson(c));
  // Layout: 2-space indent, keys in SPEC order, number arrays on one line.
  EXPECT_THAT(text, StartsWith("{\n  \"format\": \"shct-calibration/1\",\n"
                               "  \"gravity_mm_s2\": 9806.65,\n"
                               "  \"accelerometers\": [\n    {\n"
                               "      \"channel\": \"acc_1\",\n"
                               "      \"sensitivity\": 2.04e-06,\n"
                               "      \"axis\": [0.0, 0.0, -1.0],\n"));
  EXPECT_THAT(text,
              HasSubstr("\"matrix\": [\n      [1e-18, 0],\n      [0, 4e-06]\n    ]"));
  EXPECT_EQ(text.back(), '\n');
  // Order of the top-level keys.
  const size_t gyro = text.find("\"gyroscopes\""), so = text.find("\"session_offsets\""),
               cov = text.find("\"covariance\""), prov = text.find("\"provenance\"");
  EXPECT_LT(gyro, so);
  EXPECT_LT(so, cov);
  EXPECT_LT(cov, prov);
}

TEST_F(CalibrationJsonTest, AbsentOptionalPartsAreNotWritten) {
  Calibration c;
  GyroscopeCalibration g;
  g.channel = "gyro_1";
  g.sensitivity = 0.07;
  c.gyroscopes = {g};
  const nlohmann::ordered_json j = CalibrationToJson(c);
  EXPECT_FALSE(j.contains("session_offsets"));
  EXPECT_FALSE(j.contains("covariance"));
  EXPECT_FALSE(j.contains("provenance"));
  EXPECT_FALSE(j["gyroscopes"][0].contains("std"));
  EXPECT_TRUE(j["accelerometers"].is_array());
}

TEST_F(CalibrationJsonTest, AxisWithinToleranceIsNormalised) {
  // |(0.6, 0.8001, 0)| ≈ 1.00008, inside the 1e-3 tolerance.
  StatusOr<Calibration> c = ParseCalibrationJson(
      WithAccelerometer("{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": "
                        "[0.6, 0.8001, 0], \"offset\": 0, \"position_mm\": [0, 0, 0]}"),
      "c.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  // 1e-15: a few ulps of rounding in the norm and the division.
  EXPECT_NEAR(c->accelerometers[0].axis.norm(), 1.0, 1e-15);
  EXPECT_NEAR(c->accelerometers[0].axis.x(), 0.6 / std::hypot(0.6, 0.8001), 1e-15);
}

TEST_F(CalibrationJsonTest, MalformedJsonGivesLineAndColumn) {
  // Line 3 lacks the comma after 9810: the parser stops on the next key, after reading
  // it (its closing quote is line 4, column 18).
  EXPECT_EQ(
      ErrorOf("{\n  \"format\": \"shct-calibration/1\",\n  \"gravity_mm_s2\": 9810\n"
              "  \"accelerometers\": []\n}"),
      "c.json:4:18: malformed JSON: syntax error while parsing object - unexpected "
      "string literal; expected '}'");
}

TEST_F(CalibrationJsonTest, TruncatedJson) {
  EXPECT_THAT(ErrorOf("{\n  \"format\": \"shct-calibration/1\",\n"),
              StartsWith("c.json:3:1: malformed JSON: "));
}

TEST_F(CalibrationJsonTest, NumberTooLargeForADouble) {
  EXPECT_THAT(ErrorOf("{\"format\": \"shct-calibration/1\",\n \"gravity_mm_s2\": 1e400}"),
              StartsWith("c.json:2:19: malformed JSON: number overflow"));
}

TEST_F(CalibrationJsonTest, AbsurdNestingIsRefusedBeforeItCanExhaustTheStack) {
  // 100000 levels in a free-form member. The top-level '{' is level 1, so the 512th '['
  // is level 513; line 2 starts with the 15 characters ` "provenance": `, so that
  // bracket is at column 15 + 512 = 527.
  const int kDepth = 100000;
  const std::string text = "{\"format\": \"shct-calibration/1\",\n \"provenance\": " +
                           std::string(kDepth, '[') + std::string(kDepth, ']') + "}";
  EXPECT_EQ(ErrorOf(text), "c.json:2:527: malformed JSON: nested deeper than 512 levels");
}

TEST_F(CalibrationJsonTest, WrongFormatString) {
  EXPECT_EQ(ErrorOf(R"({"format": "shct-calibration/2", "accelerometers": []})"),
            "c.json: format: unsupported format \"shct-calibration/2\"; this version of "
            "SHCT reads \"shct-calibration/1\"");
}

TEST_F(CalibrationJsonTest, FormatThatIsNotAString) {
  EXPECT_EQ(
      ErrorOf(R"({"format": 1, "accelerometers": []})"),
      "c.json: format: expected the string \"shct-calibration/1\", got the number 1");
}

TEST_F(CalibrationJsonTest, MissingFormat) {
  EXPECT_EQ(ErrorOf(R"({"accelerometers": []})"),
            "c.json: missing \"format\": expected \"shct-calibration/1\"");
}

TEST_F(CalibrationJsonTest, NotAnObject) {
  EXPECT_EQ(ErrorOf("[1, 2]"), "c.json: expected an object {...}, got an array of 2");
}

TEST_F(CalibrationJsonTest, NoChannelsAtAll) {
  EXPECT_THAT(ErrorOf(R"({"format": "shct-calibration/1"})"),
              HasSubstr("expected at least one channel"));
}

TEST_F(CalibrationJsonTest, DuplicateChannel) {
  EXPECT_EQ(ErrorOf(WithAccelerometer(std::string(kGoodAcc) + ",\n" + kGoodAcc)),
            "c.json: accelerometers[1].channel: duplicate channel \"acc_1\" (also "
            "accelerometers[0])");
}

TEST_F(CalibrationJsonTest, ChannelOfTheWrongKind) {
  EXPECT_THAT(
      ErrorOf(R"({"format": "shct-calibration/1", "gyroscopes": [
        {"channel": "acc_1", "sensitivity": 0.07, "axis": [1, 0, 0], "offset": 0}]})"),
      StartsWith("c.json: gyroscopes[0].channel: expected a channel name gyro_<N>"));
}

TEST_F(CalibrationJsonTest, NonUnitAxis) {
  const std::string e = ErrorOf(WithAccelerometer(
      "{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": [1, 0, "
      "0.1], \"offset\": 0, \"position_mm\": [0, 0, 0]}"));
  EXPECT_THAT(e, StartsWith("c.json: accelerometers[0].axis: expected a unit vector "
                            "(|axis| within 1e-3 of 1), got |axis| = 1.00498"));
}

TEST_F(CalibrationJsonTest, ZeroAxis) {
  EXPECT_EQ(ErrorOf(WithAccelerometer(
                "{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": "
                "[0, 0, 0], \"offset\": 0, \"position_mm\": [0, 0, 0]}")),
            "c.json: accelerometers[0].axis: expected a unit vector, got zero");
}

TEST_F(CalibrationJsonTest, AxisWithTwoNumbers) {
  EXPECT_EQ(
      ErrorOf(
          WithAccelerometer("{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": "
                            "[1, 0], \"offset\": 0, \"position_mm\": [0, 0, 0]}")),
      "c.json: accelerometers[0].axis: expected 3 numbers [x, y, z], got an array of 2");
}

TEST_F(CalibrationJsonTest, NonPositiveSensitivity) {
  EXPECT_THAT(
      ErrorOf(
          WithAccelerometer("{\"channel\": \"acc_1\", \"sensitivity\": -2e-6, \"axis\": "
                            "[1, 0, 0], \"offset\": 0, \"position_mm\": [0, 0, 0]}")),
      StartsWith(
          "c.json: accelerometers[0].sensitivity: expected a positive sensitivity"));
}

TEST_F(CalibrationJsonTest, StringWhereANumberIsExpected) {
  EXPECT_EQ(
      ErrorOf(WithAccelerometer(
          "{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": "
          "[1, 0, 0], \"offset\": \"2.5\", \"position_mm\": [0, 0, 0]}")),
      "c.json: accelerometers[0].offset: expected a number, got the string \"2.5\"");
}

TEST_F(CalibrationJsonTest, StringInsideAVector) {
  EXPECT_EQ(ErrorOf(WithAccelerometer(
                "{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": "
                "[1, 0, 0], \"offset\": 0, \"position_mm\": [0, \"y\", 0]}")),
            "c.json: accelerometers[0].position_mm[1]: expected a number, got the string "
            "\"y\"");
}

TEST_F(CalibrationJsonTest, MissingRequiredKey) {
  EXPECT_EQ(ErrorOf(WithAccelerometer("{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, "
                                      "\"axis\": [1, 0, 0], \"offset\": 0}")),
            "c.json: accelerometers[0]: missing required key \"position_mm\"");
}

TEST_F(CalibrationJsonTest, NegativeStd) {
  EXPECT_THAT(
      ErrorOf(WithAccelerometer(
          "{\"channel\": \"acc_1\", \"sensitivity\": 2e-6, \"axis\": [1, 0, 0], "
          "\"offset\": 0, \"position_mm\": [0, 0, 0], \"std\": {\"sensitivity\": 1e-9, "
          "\"axis_deg\": -1, \"offset\": 0}}")),
      StartsWith(
          "c.json: accelerometers[0].std.axis_deg: expected a standard deviation"));
}

TEST_F(CalibrationJsonTest, SessionOffsetOfAnUnknownChannel) {
  EXPECT_EQ(ErrorOf(R"({"format": "shct-calibration/1", "accelerometers": [)" +
                    std::string(kGoodAcc) +
                    R"(], "session_offsets": {"d1": {"acc_9": {"offset": 1}}}})"),
            "c.json: session_offsets.d1.acc_9: channel \"acc_9\" is not among the "
            "accelerometers and gyroscopes");
}

TEST_F(CalibrationJsonTest, SessionOffsetWithoutOffset) {
  EXPECT_EQ(ErrorOf(R"({"format": "shct-calibration/1", "accelerometers": [)" +
                    std::string(kGoodAcc) +
                    R"(], "session_offsets": {"d1": {"acc_1": {"std": 1}}}})"),
            "c.json: session_offsets.d1.acc_1: missing required key \"offset\"");
}

TEST_F(CalibrationJsonTest, MissingFileNamesIt) {
  StatusOr<Calibration> c = ReadCalibrationJson(Path("absent.json"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.status().message(), StartsWith(Path("absent.json") + ": cannot open"));
}

TEST_F(CalibrationJsonTest, FailedWriteLeavesNoFile) {
  const fs::path target = dir_ / "no_folder" / "helmet.json";
  const Status s = WriteCalibrationJson(target.string(), HandWritten());
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), StartsWith(target.string() + ": cannot create"));
  EXPECT_FALSE(fs::exists(target.parent_path()));
}

TEST_F(CalibrationJsonTest, InvalidCalibrationIsNotWritten) {
  Calibration c = HandWritten();
  c.accelerometers[1].offset = std::numeric_limits<double>::quiet_NaN();
  Status s = WriteCalibrationJson(Path("a.json"), c);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(),
              HasSubstr("accelerometers[1].offset: expected a finite number"));

  c = HandWritten();
  c.session_offsets.push_back(c.session_offsets[0]);  // the same session twice
  s = WriteCalibrationJson(Path("a.json"), c);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("listed twice"));
  EXPECT_TRUE(fs::is_empty(dir_));
}

// Health marks (core/calibration.h ChannelHealth): kept by the reader, written back,
// absent from files that never had them, and checked.
TEST_F(CalibrationJsonTest, HealthMarkRoundTripsAndOldFilesHaveNone) {
  Calibration c = HandWritten();
  EXPECT_TRUE(c.MarkedChannels().empty());
  c.accelerometers[1].health = ChannelHealth{"dead", "calibrate-dp", "dp_static.csv",
                                             "constant 2.5013 V over 16000 frames"};
  c.gyroscopes[0].health = ChannelHealth{"implausible", "calibrate-gyro", "", "S 0.1×"};
  ASSERT_TRUE(WriteCalibrationJson(Path("h.json"), c).ok());
  EXPECT_THAT(Slurp(Path("h.json")),
              HasSubstr("\"health\": {\n        \"state\": \"dead\",\n        "
                        "\"command\": \"calibrate-dp\",\n        \"trial\": "
                        "\"dp_static.csv\",\n        \"detail\": \"constant 2.5013 V "
                        "over 16000 frames\"\n      }"));
  StatusOr<Calibration> back = ReadCalibrationJson(Path("h.json"));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->path, Path("h.json"));
  const auto marks = back->MarkedChannels();
  ASSERT_EQ(marks.size(), 2u);
  EXPECT_EQ(marks[0].first, c.accelerometers[1].channel);
  EXPECT_EQ(marks[0].second.state, "dead");
  EXPECT_EQ(marks[0].second.command, "calibrate-dp");
  EXPECT_EQ(marks[0].second.trial, "dp_static.csv");
  EXPECT_EQ(marks[0].second.detail, "constant 2.5013 V over 16000 frames");
  EXPECT_EQ(marks[1].first, c.gyroscopes[0].channel);
  EXPECT_EQ(marks[1].second.trial, "");  // not written when empty
  // A file from before the mark: nothing marked.
  StatusOr<Calibration> old = ParseCalibrationJson(WithAccelerometer(kGoodAcc), "c.json");
  ASSERT_TRUE(old.ok());
  EXPECT_FALSE(old->accelerometers[0].health.has_value());
  // The state alone, as a string.
  const std::string acc =
      std::string(kGoodAcc).substr(0, std::string(kGoodAcc).size() - 1) +
      ", \"health\": \"railed\"}";
  StatusOr<Calibration> short_form =
      ParseCalibrationJson(WithAccelerometer(acc), "c.json");
  ASSERT_TRUE(short_form.ok()) << short_form.status().message();
  ASSERT_TRUE(short_form->accelerometers[0].health.has_value());
  EXPECT_EQ(short_form->accelerometers[0].health->state, "railed");
}

TEST_F(CalibrationJsonTest, BadHealthMark) {
  const std::string base =
      std::string(kGoodAcc).substr(0, std::string(kGoodAcc).size() - 1);
  EXPECT_EQ(ErrorOf(WithAccelerometer(base + ", \"health\": {\"state\": \"broken\"}}")),
            "c.json: accelerometers[0].health.state: expected \"dead\", \"railed\" or "
            "\"implausible\", got \"broken\"");
  EXPECT_EQ(ErrorOf(WithAccelerometer(base + ", \"health\": \"ok\"}")),
            "c.json: accelerometers[0].health: expected \"dead\", \"railed\" or "
            "\"implausible\", got \"ok\"");
  EXPECT_THAT(ErrorOf(WithAccelerometer(base + ", \"health\": {\"detail\": \"x\"}}")),
              HasSubstr("accelerometers[0].health"));
  EXPECT_THAT(ErrorOf(WithAccelerometer(base + ", \"health\": {\"state\": \"dead\", "
                                               "\"trial\": 3}}")),
              HasSubstr("accelerometers[0].health.trial: expected a string"));
  EXPECT_THAT(ErrorOf(WithAccelerometer(base + ", \"health\": 1}")),
              HasSubstr("accelerometers[0].health"));
}

}  // namespace
}  // namespace shct
