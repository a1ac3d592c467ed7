// `shct inspect` says when a session relies on a documented default of the uncertainty
// inputs (issue 18): the helmet's element_location_tolerance_mm (core/helmet.h) and an
// so_wand entry's tip_std_mm (core/session.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "health/inspect.h"
#include "records/session_yaml.h"

namespace shct {
namespace {

namespace fs = std::filesystem;

class InspectDefaultsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("shct_inspect_defaults_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    Put("wand_s1.csv",
        "t,WAND_1_x,WAND_1_y,WAND_1_z,WAND_2_x,WAND_2_y,WAND_2_z\n"
        "0,1,2,3,4,5,6\n0.01,1,2,3,4,5,6\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Put(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
  }
  SessionInspection Inspect(const std::string& helmet_extra,
                            const std::string& wand_extra) {
    Put("helmet.yaml",
        "accelerometers: [acc_1, acc_2]\n"
        "sites: [{name: s1, channels: [acc_1, acc_2]}]\n" +
            helmet_extra);
    Put("session.yaml",
        "session: d\nhelmet: helmet.yaml\ntrials:\n"
        "  - {kind: so_wand, file: wand_s1.csv, site: s1, tip_mm: 100" +
            wand_extra + "}\n");
    StatusOr<SessionManifest> s = ReadSessionYaml((dir_ / "session.yaml").string());
    EXPECT_TRUE(s.ok()) << s.status().message();
    return InspectSession(*s);
  }
  fs::path dir_;
};

TEST_F(InspectDefaultsTest, DefaultsUsedAreSaid) {
  const SessionInspection in = Inspect("", "");
  ASSERT_EQ(in.defaults_used.size(), 2u);
  EXPECT_NE(in.defaults_used[0].find("helmet.yaml: element_location_tolerance_mm not "
                                     "given: the default [2, 2, 2] mm"),
            std::string::npos)
      << in.defaults_used[0];
  EXPECT_NE(in.defaults_used[1].find("1 so_wand trial(s) without tip_std_mm "
                                     "(wand_s1.csv): the default 0.5 mm"),
            std::string::npos)
      << in.defaults_used[1];
  const std::string text = FormatInspection(in);
  EXPECT_EQ(text.rfind("default used: ", 0), 0u) << text;  // first, before the trials
  // A default is not a problem: the session stays valid.
  EXPECT_TRUE(in.ok()) << text;
}

TEST_F(InspectDefaultsTest, StatedValuesAreNotDefaults) {
  const SessionInspection in =
      Inspect("element_location_tolerance_mm: [1, 1, 0.5]\n", ", tip_std_mm: 0.1");
  EXPECT_TRUE(in.defaults_used.empty());
  EXPECT_EQ(FormatInspection(in).find("default used"), std::string::npos);
}

TEST_F(InspectDefaultsTest, EverySiteStatingItsOwnToleranceIsNoDefault) {
  Inspect("", ", tip_std_mm: 0.1");  // writes the session; the helmet is replaced below
  Put("helmet.yaml",
      "accelerometers: [acc_1, acc_2]\n"
      "sites: [{name: s1, channels: [acc_1, acc_2], "
      "element_location_tolerance_mm: [1, 1, 1]}]\n");
  StatusOr<SessionManifest> s = ReadSessionYaml((dir_ / "session.yaml").string());
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(InspectSession(*s).defaults_used.empty());
}

}  // namespace
}  // namespace shct
