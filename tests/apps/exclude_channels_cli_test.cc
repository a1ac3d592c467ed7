// The command line of issue 9's broken-channel and rest-trial parts: --exclude_channels
// on every command that uses sensor channels, and rest trials that move or are too
// short refused by kinematics, refine, report and inspect.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/calibration.h"
#include "records/calibration_json.h"
#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::ListDir;
using testing_util::ReadFile;
using testing_util::RunShct;

int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}
bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class ExcludeChannelsCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("cli_exclude_campaign"));
    const auto r =
        RunShct("simulate --quiet --seed=5 --duration_scale=0.2 --out=" + *dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::string Session() { return " --session=" + *dir_ + "/session.yaml"; }
  // A manifest beside the trials whose rest entry names `rest_file` instead.
  static std::string ManifestWithRest(const std::string& name,
                                      const std::string& rest_file) {
    std::string text = ReadFile(*dir_ + "/session.yaml");
    const size_t p = text.find("file: rest.csv");
    EXPECT_NE(p, std::string::npos);
    text.replace(p, 14, "file: " + rest_file);
    const std::string path = *dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  static std::string* dir_;
};
std::string* ExcludeChannelsCli::dir_ = nullptr;

// A copy of a trial CSV without one column (what a lab's file of a helmet whose channel
// was unplugged looks like).
void WriteWithoutColumn(const std::string& in,
                        const std::string& out,
                        const std::string& col) {
  std::ifstream src(in);
  std::ofstream dst(out);
  int drop = -1;
  for (std::string line; std::getline(src, line);) {
    if (line.empty() || line[0] == '#') {
      dst << line << "\n";
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    if (drop < 0) {
      drop =
          static_cast<int>(std::find(fields.begin(), fields.end(), col) - fields.begin());
      ASSERT_LT(drop, static_cast<int>(fields.size())) << col << " not in " << in;
    }
    std::string row;
    for (size_t k = 0; k < fields.size(); ++k)
      if (static_cast<int>(k) != drop) row += (row.empty() ? "" : ",") + fields[k];
    dst << row << "\n";
  }
}

TEST_F(ExcludeChannelsCli, CalibrateDpWithoutAChannelAndRefusesAnUnknownOne) {
  const std::string out = FreshDir("cli_exclude_dp");
  auto r = RunShct("calibrate-dp --quiet --exclude_channels=acc_7" + Session() +
                   " --out=" + out + "/A.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Calibration> c = ReadCalibrationJson(out + "/A.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->accelerometers.size(), 19u);
  EXPECT_EQ(c->FindAccelerometer("acc_7"), nullptr);
  EXPECT_NE(c->FindAccelerometer("acc_8"), nullptr);
  EXPECT_EQ(c->provenance["excluded_channels"], nlohmann::ordered_json({"acc_7"}));
  // calibrate-gyro without a gyro, calibrate-so without a whole site.
  r = RunShct("calibrate-gyro --quiet --exclude_channels=gyro_2" + Session() +
              " --out=" + out + "/G.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Calibration> g = ReadCalibrationJson(out + "/G.json");
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->gyroscopes.size(), 2u);
  EXPECT_EQ(g->FindGyroscope("gyro_2"), nullptr);
  r = RunShct("calibrate-so --quiet --exclude_channels=acc_7,acc_8,acc_9" + Session() +
              " --out=" + out + "/A_so.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Calibration> so = ReadCalibrationJson(out + "/A_so.json");
  ASSERT_TRUE(so.ok());
  EXPECT_EQ(so->accelerometers.size(), 17u);
  // An unknown name: one line naming it and the helmet's channels, nothing written.
  const std::string bad = FreshDir("cli_exclude_dp_bad");
  r = RunShct("calibrate-dp --exclude_channels=acc_77" + Session() + " --out=" + bad +
              "/A.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "cannot exclude channel 'acc_77'")) << r.err;
  EXPECT_TRUE(Has(r.err, "helmet.yaml")) << r.err;
  EXPECT_TRUE(Has(r.err, "acc_1, acc_2,")) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(ListDir(bad), "");
}

TEST_F(ExcludeChannelsCli, SaveClusterDropsAChannelAndKeepsTheClustersExclusions) {
  const std::string out = FreshDir("cli_exclude_cluster");
  auto r = RunShct("calibrate-dp --quiet --exclude_channels=acc_7" + Session() +
                   " --out=" + out + "/A.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunShct("calibrate-gyro --quiet" + Session() + " --out=" + out + "/G.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunShct("save-cluster --quiet --accel=" + out + "/A.json --gyro=" + out +
              "/G.json --exclude_channels=acc_3 --out=" + out + "/helmet.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Calibration> c = ReadCalibrationJson(out + "/helmet.json");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->accelerometers.size(), 18u);
  EXPECT_EQ(c->FindAccelerometer("acc_3"), nullptr);
  EXPECT_EQ(c->provenance["excluded_channels"],
            nlohmann::ordered_json({"acc_7", "acc_3"}));
  // Already excluded by A: accepted; unknown: refused before writing.
  r = RunShct("save-cluster --quiet --accel=" + out + "/A.json --gyro=" + out +
              "/G.json --exclude_channels=acc_7 --out=" + out + "/h2.json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = RunShct("save-cluster --accel=" + out + "/A.json --gyro=" + out +
              "/G.json --exclude_channels=gyro_9 --out=" + out + "/h3.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "gyro_9")) << r.err;
  EXPECT_FALSE(FileExists(out + "/h3.json"));
}

// One broken accelerometer, its column even absent from the trials: the kinematics run
// on the 19 others and say how much the noise grows.
TEST_F(ExcludeChannelsCli, KinematicsWithoutABrokenAccelerometer) {
  const std::string out = FreshDir("cli_exclude_kin");
  WriteWithoutColumn(*dir_ + "/rest.csv", out + "/rest.csv", "acc_7");
  WriteWithoutColumn(*dir_ + "/dp_verify.csv", out + "/dp_verify.csv", "acc_7");
  const std::string args = "kinematics --calibration=" + *dir_ +
                           "/truth.json --rest=" + out + "/rest.csv --trial=" + out +
                           "/dp_verify.csv --out=" + out + "/K.csv";
  auto r = RunShct(args);
  EXPECT_NE(r.exit_code, 0);  // the calibration wants acc_7
  EXPECT_TRUE(Has(r.err, "acc_7")) << r.err;
  r = RunShct(args + " --exclude_channels=acc_7");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "without acc_7: 19 of 20 accelerometers and 3 of 3 gyroscopes"))
      << r.err;
  EXPECT_TRUE(Has(r.err, "wdot_z")) << r.err;
  EXPECT_TRUE(Has(r.err, "ratio")) << r.err;
  EXPECT_TRUE(FileExists(out + "/K.csv"));
  // The consistency verdict's line, then SPEC §5.5 columns, then the extra
  // `saturated` and `consistency_chi2` columns of kinematics (io/kinematics_csv.h).
  EXPECT_EQ(ReadFile(out + "/K.csv").rfind("# kinematics: consistency: ", 0), 0u);
  EXPECT_NE(ReadFile(out + "/K.csv")
                .find("\nt,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,saturated,"
                      "consistency_chi2\n"),
            std::string::npos);
  // --quiet: the table is chatter.
  r = RunShct(args + " --quiet --exclude_channels=acc_7");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST_F(ExcludeChannelsCli, KinematicsRefusesWhatTheRemainingChannelsCannotDetermine) {
  const std::string out = FreshDir("cli_exclude_rank");
  const std::string args = "kinematics --calibration=" + *dir_ +
                           "/truth.json --rest=" + *dir_ + "/rest.csv --trial=" + *dir_ +
                           "/dp_verify.csv --out=" + out + "/K.csv";
  auto r = RunShct(args + " --exclude_channels=gyro_2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err,
                  "without gyro_2, 20 of 20 accelerometers and 2 of 3 gyroscopes "
                  "remain"))
      << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  r = RunShct(
      args + " --exclude_channels=acc_1,acc_2,acc_3,acc_4,acc_5,acc_6,acc_7,acc_8,acc_9");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "11 of 20 accelerometers")) << r.err;
  EXPECT_TRUE(Has(r.err, "rank of M")) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  r = RunShct(args + " --exclude_channels=acc_70");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "truth.json: cannot exclude channel 'acc_70'")) << r.err;
  EXPECT_EQ(ListDir(out), "") << "a failed command left files behind";
}

// The two silent rests: dp_verify given as --rest, and 5 frames.
TEST_F(ExcludeChannelsCli, KinematicsRefusesAMovingOrShortRest) {
  const std::string out = FreshDir("cli_bad_rest");
  {
    std::ifstream in(*dir_ + "/rest.csv");
    std::ofstream five(out + "/rest5.csv");
    int rows = 0;
    for (std::string line; std::getline(in, line) && rows < 6;) {
      five << line << "\n";
      if (!line.empty() && line[0] != '#') ++rows;  // the header, then 5 frames
    }
  }
  const std::string tail = " --trial=" + *dir_ + "/dp_verify.csv --out=" + out + "/K.csv";
  auto r = RunShct("kinematics --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ +
                   "/dp_verify.csv" + tail);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "dp_verify.csv: not at rest: ")) << r.err;
  EXPECT_TRUE(Has(r.err, "mV rms")) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  r = RunShct("kinematics --calibration=" + *dir_ + "/truth.json --rest=" + out +
              "/rest5.csv" + tail);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "rest5.csv: only 5 frame(s) at rest; at least 100 are needed"))
      << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  std::filesystem::remove(out + "/rest5.csv");
  EXPECT_EQ(ListDir(out), "") << "a failed command left files behind";
  // A bad threshold is refused.
  r = RunShct("kinematics --rest_max_noise_ratio=0.5 --calibration=" + *dir_ +
              "/truth.json --rest=" + *dir_ + "/rest.csv" + tail);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "rest_max_noise_ratio")) << r.err;
}

// The session commands whose rest trials set σ and the offsets: refine, report, and
// inspect, which names the problem.
TEST_F(ExcludeChannelsCli, SessionCommandsRefuseAMovingRest) {
  const std::string out = FreshDir("cli_session_bad_rest");
  const std::string moving = ManifestWithRest("moving_rest.yaml", "dp_verify.csv");
  auto r = RunShct("refine --quiet --session=" + moving + " --out=" + out + "/R.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "dp_verify.csv: not at rest")) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  r = RunShct("report --quiet --session=" + moving + " --calibration=" + *dir_ +
              "/truth.json --out=" + out + "/r.html");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.err, "dp_verify.csv: not at rest")) << r.err;
  r = RunShct("inspect --session=" + moving);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(Has(r.out, "unusable as a rest trial: ")) << r.out;
  std::filesystem::remove(moving);
  EXPECT_EQ(ListDir(out), "") << "a failed command left files behind";
}

TEST_F(ExcludeChannelsCli, RefineReportAndInspectWithoutAChannel) {
  const std::string out = FreshDir("cli_exclude_session");
  auto r = RunShct("refine --quiet --exclude_channels=acc_7" + Session() +
                   " --out=" + out + "/R.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Calibration> c = ReadCalibrationJson(out + "/R.json");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->accelerometers.size(), 19u);
  EXPECT_EQ(c->FindAccelerometer("acc_7"), nullptr);
  EXPECT_EQ(c->provenance["excluded_channels"], nlohmann::ordered_json({"acc_7"}));
  // The report of that calibration needs no flag (the calibration says what it lacks);
  // the truth's report with the flag leaves acc_7 out and says so.
  r = RunShct("report --quiet" + Session() + " --calibration=" + out +
              "/R.json --out=" + out + "/r.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunShct("report" + Session() + " --calibration=" + *dir_ +
              "/truth.json --exclude_channels=acc_7 --out=" + out + "/r2.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "channels left out (excluded): acc_7")) << r.err;
  r = RunShct("inspect --exclude_channels=acc_7" + Session());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "19 accelerometers")) << r.out;
  EXPECT_TRUE(Has(r.out, "excluded (--exclude_channels, not read or required): acc_7"))
      << r.out;
  EXPECT_FALSE(Has(r.out, "ignoring unknown column")) << r.out;
}

TEST(ExcludeChannelsHelp, EveryCommandThatUsesChannelsTakesTheFlag) {
  for (const char* cmd :
       {"calibrate-so", "calibrate-mp", "calibrate-dp", "calibrate-gyro", "save-cluster",
        "kinematics", "refine", "report", "inspect"}) {
    const auto r = RunShct(std::string(cmd) + " --help");
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_TRUE(Has(r.out, "--exclude_channels")) << cmd;
  }
  for (const char* cmd : {"kinematics", "refine", "report", "inspect"}) {
    const auto r = RunShct(std::string(cmd) + " --help");
    EXPECT_TRUE(Has(r.out, "--rest_max_noise_ratio")) << cmd;
    EXPECT_TRUE(Has(r.out, "default: 1.5")) << cmd;
  }
}

}  // namespace
}  // namespace shct
