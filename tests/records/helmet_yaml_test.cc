// Tests of the helmet description YAML (SPEC §5.2): the SPEC's example, round trips,
// and one test per kind of bad input, each asserting file:line:col and the gist.

#include "records/helmet_yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace shct {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

class HelmetYamlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("shct_helmet_yaml_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string WriteText(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Parses `text` as "h.yaml" and returns the error message ("" if it parsed).
  static std::string ErrorOf(const std::string& text) {
    StatusOr<HelmetDescription> h = ParseHelmetYaml(text, "h.yaml");
    return h.ok() ? "" : h.status().message();
  }

  fs::path dir_;
};

TEST_F(HelmetYamlTest, SpecExampleParses) {
  // SPEC §5.2 with its "..." written out.
  const std::string text =
      "accelerometers: [acc_1, acc_2, acc_3, acc_4, acc_5, acc_6, acc_7, acc_8, acc_9,\n"
      "  acc_10, acc_11, acc_12, acc_13, acc_14, acc_15, acc_16, acc_17, acc_18, "
      "acc_19,\n"
      "  acc_20]       # channel names, in order\n"
      "gyroscopes: [gyro_1, gyro_2, gyro_3]\n"
      "sites:                                       # channels sharing one location\n"
      "  - {name: s1, channels: [acc_1, acc_2, acc_3]}\n"
      "markers: [H1, H2, H3, H4]                    # helmet markers in SO trials\n";
  StatusOr<HelmetDescription> h = ParseHelmetYaml(text, "helmet.yaml");
  ASSERT_TRUE(h.ok()) << h.status().message();
  ASSERT_EQ(h->accelerometers.size(), 20u);
  EXPECT_EQ(h->accelerometers.front(), "acc_1");
  EXPECT_EQ(h->accelerometers[9], "acc_10");
  EXPECT_EQ(h->accelerometers.back(), "acc_20");
  EXPECT_THAT(h->gyroscopes, ElementsAre("gyro_1", "gyro_2", "gyro_3"));
  ASSERT_EQ(h->sites.size(), 1u);
  EXPECT_EQ(h->sites[0].name, "s1");
  EXPECT_THAT(h->sites[0].channels, ElementsAre("acc_1", "acc_2", "acc_3"));
  EXPECT_THAT(h->markers, ElementsAre("H1", "H2", "H3", "H4"));
  EXPECT_EQ(h->path, "helmet.yaml");
}

TEST_F(HelmetYamlTest, OptionalPartsDefaultToNoneAndUnknownKeysAreIgnored) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(
      "accelerometers: [acc_3, acc_1]\nserial_number: XK-12\nnotes: {a: 1}\n", "h.yaml");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_THAT(h->accelerometers, ElementsAre("acc_3", "acc_1"));  // file order kept
  EXPECT_TRUE(h->gyroscopes.empty());
  EXPECT_TRUE(h->sites.empty());
  EXPECT_TRUE(h->markers.empty());
}

TEST_F(HelmetYamlTest, BlockListsParseLikeFlowLists) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(
      "accelerometers:\n  - acc_1\n  - acc_2\nsites:\n  - name: front\n    channels:\n"
      "      - acc_2\n",
      "h.yaml");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_THAT(h->accelerometers, ElementsAre("acc_1", "acc_2"));
  ASSERT_EQ(h->sites.size(), 1u);
  EXPECT_EQ(h->sites[0].name, "front");
  EXPECT_THAT(h->sites[0].channels, ElementsAre("acc_2"));
}

TEST_F(HelmetYamlTest, RoundTrip) {
  HelmetDescription helmet;
  helmet.accelerometers = {"acc_1", "acc_2", "acc_3", "acc_4", "acc_5", "acc_6"};
  helmet.gyroscopes = {"gyro_1", "gyro_2", "gyro_3"};
  helmet.sites = {{"s1", {"acc_1", "acc_2", "acc_3"}}, {"s2", {"acc_4", "acc_5"}}};
  helmet.markers = {"H1", "H2", "H3", "H4"};
  const std::string path = (dir_ / "helmet.yaml").string();
  ASSERT_TRUE(WriteHelmetYaml(path, helmet).ok());

  StatusOr<HelmetDescription> back = ReadHelmetYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->path, path);
  EXPECT_EQ(back->accelerometers, helmet.accelerometers);
  EXPECT_EQ(back->gyroscopes, helmet.gyroscopes);
  ASSERT_EQ(back->sites.size(), 2u);
  EXPECT_EQ(back->sites[1].name, "s2");
  EXPECT_THAT(back->sites[1].channels, ElementsAre("acc_4", "acc_5"));
  EXPECT_EQ(back->markers, helmet.markers);

  // Flow style as in SPEC §5.2.
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_THAT(text, HasSubstr("gyroscopes: [gyro_1, gyro_2, gyro_3]\n"));
  EXPECT_THAT(text, HasSubstr("  - {name: s1, channels: [acc_1, acc_2, acc_3]}\n"));
  EXPECT_THAT(text, HasSubstr("markers: [H1, H2, H3, H4]\n"));
}

TEST_F(HelmetYamlTest, RoundTripOfMinimalHelmet) {
  HelmetDescription helmet;
  helmet.accelerometers = {"acc_7"};
  const std::string path = (dir_ / "min.yaml").string();
  ASSERT_TRUE(WriteHelmetYaml(path, helmet).ok());
  StatusOr<HelmetDescription> back = ReadHelmetYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_THAT(back->accelerometers, ElementsAre("acc_7"));
  EXPECT_TRUE(back->gyroscopes.empty());
  EXPECT_TRUE(back->sites.empty());
  EXPECT_TRUE(back->markers.empty());
}

TEST_F(HelmetYamlTest, MalformedYamlGivesLineAndColumn) {
  // The flow list opened on line 1 is never closed; yaml-cpp notices on line 2.
  const std::string e = ErrorOf("accelerometers: [acc_1, acc_2\ngyroscopes: [gyro_1]\n");
  EXPECT_THAT(e, StartsWith("h.yaml:2:"));
  EXPECT_THAT(e, HasSubstr("malformed YAML"));
}

TEST_F(HelmetYamlTest, MissingRequiredKey) {
  EXPECT_EQ(ErrorOf("gyroscopes: [gyro_1]\n"),
            "h.yaml:1:1: missing required key 'accelerometers'");
}

TEST_F(HelmetYamlTest, EmptyDocumentIsNotAHelmet) {
  EXPECT_THAT(ErrorOf(""), StartsWith("h.yaml:1:1: expected a mapping"));
}

TEST_F(HelmetYamlTest, NoAccelerometers) {
  EXPECT_EQ(ErrorOf("accelerometers: []\n"),
            "h.yaml:1:17: accelerometers: expected at least one accelerometer channel");
}

TEST_F(HelmetYamlTest, WrongTypeScalarWhereAListIsExpected) {
  EXPECT_THAT(ErrorOf("accelerometers: acc_1\n"),
              StartsWith("h.yaml:1:17: accelerometers: expected a list of names"));
}

TEST_F(HelmetYamlTest, DuplicateChannel) {
  // Columns: "accelerometers: [" is 17 characters, the third name starts at 32.
  EXPECT_EQ(
      ErrorOf("accelerometers: [acc_1, acc_2, acc_1]\n"),
      "h.yaml:1:32: accelerometers[2]: duplicate channel 'acc_1' (first at line 1)");
}

TEST_F(HelmetYamlTest, ChannelListedAsAccelerometerAndGyroscope) {
  EXPECT_THAT(ErrorOf("accelerometers: [acc_1]\ngyroscopes: [gyro_1, acc_1]\n"),
              StartsWith("h.yaml:2:22: gyroscopes[1]: expected a channel name gyro_<N>"));
}

TEST_F(HelmetYamlTest, AccelerometerNameMustBeAnAccelerometerColumn) {
  EXPECT_EQ(ErrorOf("accelerometers: [acc_1, gyro_2]\n"),
            "h.yaml:1:25: accelerometers[1]: expected a channel name acc_<N> (a trial "
            "column), got 'gyro_2'");
}

TEST_F(HelmetYamlTest, SiteChannelMustBeAListedAccelerometer) {
  EXPECT_EQ(ErrorOf("accelerometers: [acc_1, acc_2]\nsites:\n"
                    "  - {name: s1, channels: [acc_1, acc_9]}\n"),
            "h.yaml:3:34: sites[0].channels[1]: channel 'acc_9' is not one of the "
            "accelerometers");
}

TEST_F(HelmetYamlTest, ChannelInTwoSites) {
  EXPECT_THAT(ErrorOf("accelerometers: [acc_1, acc_2]\nsites:\n"
                      "  - {name: s1, channels: [acc_1]}\n"
                      "  - {name: s2, channels: [acc_2, acc_1]}\n"),
              StartsWith("h.yaml:4:34: sites[1].channels[1]: channel 'acc_1' is already "
                         "in site 's1'"));
}

TEST_F(HelmetYamlTest, DuplicateSiteName) {
  EXPECT_EQ(ErrorOf("accelerometers: [acc_1, acc_2]\nsites:\n"
                    "  - {name: s1, channels: [acc_1]}\n"
                    "  - {name: s1, channels: [acc_2]}\n"),
            "h.yaml:4:12: sites[1].name: duplicate site 's1' (first at line 3)");
}

TEST_F(HelmetYamlTest, SiteWithoutChannels) {
  EXPECT_EQ(ErrorOf("accelerometers: [acc_1]\nsites:\n  - {name: s1}\n"),
            "h.yaml:3:5: sites[0]: missing required key 'channels'");
}

TEST_F(HelmetYamlTest, TooFewMarkersForARigidFit) {
  const std::string e = ErrorOf("accelerometers: [acc_1]\nmarkers: [H1, H2]\n");
  EXPECT_THAT(e, StartsWith("h.yaml:2:10: markers: expected at least 3 helmet markers"));
  EXPECT_THAT(e, HasSubstr("got 2"));
}

TEST_F(HelmetYamlTest, DuplicateMarker) {
  EXPECT_EQ(ErrorOf("accelerometers: [acc_1]\nmarkers: [H1, H2, H1]\n"),
            "h.yaml:2:19: markers[2]: duplicate marker 'H1' (first at line 2)");
}

TEST_F(HelmetYamlTest, MarkerNameWithComma) {
  EXPECT_THAT(
      ErrorOf("accelerometers: [acc_1]\nmarkers: [H1, H2, 'H,3']\n"),
      StartsWith("h.yaml:2:19: markers[2]: expected a marker name without spaces"));
}

TEST_F(HelmetYamlTest, MessageStaysOneLineWhateverTheNameHolds) {
  const std::string e = ErrorOf("accelerometers: [\"acc\\n1\"]\n");
  EXPECT_THAT(e, StartsWith("h.yaml:1:18: accelerometers[0]: expected a channel name"));
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST_F(HelmetYamlTest, DeeplyNestedInputIsAnErrorNotACrash) {
  const int kDepth = 100000;  // far beyond yaml-cpp's recursion guard
  const std::string e = ErrorOf("accelerometers: " + std::string(kDepth, '[') +
                                std::string(kDepth, ']') + "\n");
  EXPECT_THAT(e, StartsWith("h.yaml:1:"));
  EXPECT_THAT(e, HasSubstr("malformed YAML"));
}

TEST_F(HelmetYamlTest, KeyGivenTwice) {
  EXPECT_EQ(ErrorOf("accelerometers: [acc_1]\naccelerometers: [acc_2]\n"),
            "h.yaml:2:1: key 'accelerometers' given twice (first at line 1)");
}

TEST_F(HelmetYamlTest, MissingFileNamesIt) {
  const std::string path = (dir_ / "absent.yaml").string();
  StatusOr<HelmetDescription> h = ReadHelmetYaml(path);
  ASSERT_FALSE(h.ok());
  EXPECT_THAT(h.status().message(), StartsWith(path + ": cannot open"));
}

TEST_F(HelmetYamlTest, ReadErrorNamesTheFile) {
  const std::string path =
      WriteText("bad.yaml", "accelerometers: [acc_1]\nmarkers: [H1]\n");
  StatusOr<HelmetDescription> h = ReadHelmetYaml(path);
  ASSERT_FALSE(h.ok());
  EXPECT_THAT(h.status().message(), StartsWith(path + ":2:10: markers:"));
}

TEST_F(HelmetYamlTest, FailedWriteLeavesNoFile) {
  HelmetDescription helmet;
  helmet.accelerometers = {"acc_1"};
  const fs::path target = dir_ / "no_such_folder" / "helmet.yaml";
  const Status s = WriteHelmetYaml(target.string(), helmet);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), StartsWith(target.string() + ": cannot create"));
  EXPECT_FALSE(fs::exists(target.parent_path()));
}

TEST_F(HelmetYamlTest, InvalidHelmetIsNotWritten) {
  HelmetDescription helmet;
  helmet.accelerometers = {"acc_1", "acc_1"};  // duplicate channel
  const fs::path target = dir_ / "helmet.yaml";
  const Status s = WriteHelmetYaml(target.string(), helmet);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("duplicate channel 'acc_1'"));
  EXPECT_TRUE(fs::is_empty(dir_));  // neither the file nor a temporary
}

TEST_F(HelmetYamlTest, WriteReplacesAnExistingFile) {
  const std::string path = WriteText("helmet.yaml", "old contents\n");
  HelmetDescription helmet;
  helmet.accelerometers = {"acc_2"};
  ASSERT_TRUE(WriteHelmetYaml(path, helmet).ok());
  StatusOr<HelmetDescription> back = ReadHelmetYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_THAT(back->accelerometers, ElementsAre("acc_2"));
}

}  // namespace
}  // namespace shct

// ---- element_location_tolerance_mm (issue 18; core/helmet.h).

namespace shct {
namespace {

TEST(HelmetElementLocationTolerance, AbsentMeansTheDocumentedDefaultAndSaysSo) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(
      "accelerometers: [acc_1, acc_2]\nsites:\n  - {name: s1, channels: [acc_1, "
      "acc_2]}\n",
      "h.yaml");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_TRUE(h->element_location_tolerance_is_default);
  EXPECT_TRUE(h->UsesDefaultElementLocationTolerance());
  EXPECT_EQ(h->ElementLocationTolerance(0), Eigen::Vector3d(2.0, 2.0, 2.0));
}

TEST(HelmetElementLocationTolerance, TopLevelAndPerSiteOverride) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(
      "accelerometers: [acc_1, acc_2]\n"
      "element_location_tolerance_mm: [1.5, 1, 0.5]\n"
      "sites:\n"
      "  - {name: s1, channels: [acc_1]}\n"
      "  - {name: s2, channels: [acc_2], element_location_tolerance_mm: [0, 0.25, 3]}\n",
      "h.yaml");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_FALSE(h->element_location_tolerance_is_default);
  EXPECT_FALSE(h->UsesDefaultElementLocationTolerance());
  EXPECT_EQ(h->ElementLocationTolerance(0), Eigen::Vector3d(1.5, 1.0, 0.5));
  EXPECT_EQ(h->ElementLocationTolerance(1), Eigen::Vector3d(0.0, 0.25, 3.0));
}

TEST(HelmetElementLocationTolerance, EverySiteStatedMeansNoDefault) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(
      "accelerometers: [acc_1]\n"
      "sites: [{name: s1, channels: [acc_1], element_location_tolerance_mm: [1, 1, "
      "1]}]\n",
      "h.yaml");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_TRUE(h->element_location_tolerance_is_default);   // no top-level key
  EXPECT_FALSE(h->UsesDefaultElementLocationTolerance());  // but no site uses it
}

TEST(HelmetElementLocationTolerance, RoundTripKeepsWhatWasStatedAndOnlyThat) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/shct_tol_" + std::to_string(::getpid()) + ".yaml";
  HelmetDescription helmet;
  helmet.accelerometers = {"acc_1", "acc_2"};
  helmet.sites = {{"s1", {"acc_1"}}, {"s2", {"acc_2"}}};
  helmet.sites[1].element_location_tolerance_mm = Eigen::Vector3d(0.5, 0.75, 1.0);
  ASSERT_TRUE(WriteHelmetYaml(path, helmet).ok());
  StatusOr<HelmetDescription> back = ReadHelmetYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(back->element_location_tolerance_is_default);  // not written: default
  EXPECT_FALSE(back->sites[0].element_location_tolerance_mm.has_value());
  EXPECT_EQ(back->ElementLocationTolerance(1), Eigen::Vector3d(0.5, 0.75, 1.0));

  helmet.element_location_tolerance_mm = Eigen::Vector3d(2.5, 2.5, 1.25);
  helmet.element_location_tolerance_is_default = false;
  ASSERT_TRUE(WriteHelmetYaml(path, helmet).ok());
  back = ReadHelmetYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_FALSE(back->element_location_tolerance_is_default);
  EXPECT_EQ(back->ElementLocationTolerance(0), Eigen::Vector3d(2.5, 2.5, 1.25));
  std::filesystem::remove(path);
}

std::string ToleranceError(const std::string& text) {
  StatusOr<HelmetDescription> h = ParseHelmetYaml(text, "h.yaml");
  return h.ok() ? "" : h.status().message();
}

TEST(HelmetElementLocationTolerance, NegativeIsRefusedWithFileLine) {
  EXPECT_THAT(ToleranceError("accelerometers: [acc_1]\n"
                             "element_location_tolerance_mm: [1, -0.5, 1]\n"),
              ::testing::AllOf(::testing::StartsWith("h.yaml:2:"),
                               ::testing::HasSubstr("element_location_tolerance_mm"),
                               ::testing::HasSubstr(">= 0")));
}

TEST(HelmetElementLocationTolerance, NanAndInfinityAreRefusedWithFileLine) {
  EXPECT_THAT(ToleranceError("accelerometers: [acc_1]\n"
                             "element_location_tolerance_mm: [1, .nan, 1]\n"),
              ::testing::AllOf(::testing::StartsWith("h.yaml:2:"),
                               ::testing::HasSubstr("expected a number")));
  EXPECT_THAT(ToleranceError("accelerometers: [acc_1]\n"
                             "element_location_tolerance_mm: [1, nan, 1]\n"),
              ::testing::AllOf(::testing::StartsWith("h.yaml:2:"),
                               ::testing::HasSubstr("finite")));
  EXPECT_THAT(ToleranceError("accelerometers: [acc_1]\n"
                             "element_location_tolerance_mm: [1, 1, .inf]\n"),
              ::testing::StartsWith("h.yaml:2:"));
}

TEST(HelmetElementLocationTolerance, WrongLengthOrTypeIsRefusedWithFileLine) {
  EXPECT_THAT(ToleranceError("accelerometers: [acc_1]\n"
                             "element_location_tolerance_mm: [1, 1]\n"),
              ::testing::AllOf(::testing::StartsWith("h.yaml:2:"),
                               ::testing::HasSubstr("expected 3 numbers")));
  EXPECT_THAT(ToleranceError("accelerometers: [acc_1]\n"
                             "element_location_tolerance_mm: 2\n"),
              ::testing::AllOf(::testing::StartsWith("h.yaml:2:"),
                               ::testing::HasSubstr("expected 3 numbers")));
}

TEST(HelmetElementLocationTolerance, PerSiteRefusalNamesItsLine) {
  EXPECT_THAT(ToleranceError("accelerometers: [acc_1, acc_2]\n"
                             "sites:\n"
                             "  - {name: s1, channels: [acc_1]}\n"
                             "  - {name: s2, channels: [acc_2], "
                             "element_location_tolerance_mm: [1, 1, -1]}\n"),
              ::testing::AllOf(::testing::StartsWith("h.yaml:4:"),
                               ::testing::HasSubstr("sites[1]")));
}

}  // namespace
}  // namespace shct
