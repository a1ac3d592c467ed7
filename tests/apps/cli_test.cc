// The command line: exit codes, one-line messages, files written or not.

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::ListDir;
using testing_util::ReadFile;
using testing_util::RunShct;

// One simulated campaign, short, shared by the tests of this file.
class CommandLine : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("cli_campaign"));
    const auto r = RunShct("simulate --quiet --seed=5 --duration_scale=0.2 --out=" + *dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string* dir_;
};
std::string* CommandLine::dir_ = nullptr;

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(Cli, HelpListsEveryCommandOfTheSpec) {
  const auto r = RunShct("help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* c : {"calibrate-so", "calibrate-mp", "calibrate-dp", "calibrate-gyro",
                        "save-cluster", "kinematics", "dp-reference", "verify", "simulate",
                        "demo", "inspect"}) {
    EXPECT_NE(r.out.find(c), std::string::npos) << c;
  }
}

TEST(Cli, CommandHelpShowsItsFlagsWithDefaultsOnly) {
  const auto r = RunShct("simulate --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--acc_noise_mv"), std::string::npos);
  EXPECT_NE(r.out.find("default: 0.4"), std::string::npos);
  EXPECT_NE(r.out.find("mV rms"), std::string::npos);
  EXPECT_EQ(r.out.find("--calibration"), std::string::npos);  // not simulate's
}

TEST(Cli, NoCommandOrUnknownCommandFails) {
  EXPECT_NE(RunShct("").exit_code, 0);
  const auto r = RunShct("calibrate-xx");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("unknown command 'calibrate-xx'"), std::string::npos);
  EXPECT_EQ(Lines(r.err), 1);
}

TEST(Cli, FlagOfAnotherCommandIsRefused) {
  const auto r = RunShct("verify --seed=3 --measured=a --reference=b --out=c");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--seed is not a flag of this command"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1);
}

TEST(Cli, UnknownFlagIsRefused) {
  const auto r = RunShct("inspect --sesion=x.yaml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("sesion"), std::string::npos) << r.err;
}

TEST(Cli, SimulateRefusesBadOptionsAndWritesNothing) {
  const std::string dir = FreshDir("cli_bad_sim") + "/campaign";
  const auto r = RunShct("simulate --duration_scale=-1 --out=" + dir);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_FALSE(FileExists(dir));
}

TEST_F(CommandLine, SimulateWritesTheWholeContract) {
  const std::string listing = ListDir(*dir_);
  for (const char* f : {"helmet.yaml", "mp_x.yaml", "mp_y.yaml", "dp.yaml", "session.yaml",
                        "so_reference.csv", "so_motion.csv", "mp_x.csv", "mp_y.csv",
                        "dp_static.csv", "dp_dynamic.csv", "rest.csv", "dp_verify.csv",
                        "truth.json", "dp_verify_truth.csv"}) {
    EXPECT_NE(listing.find(std::string(f) + "\n"), std::string::npos) << f;
  }
  EXPECT_EQ(listing.find(".tmp"), std::string::npos) << "temporary files left behind";
}

TEST_F(CommandLine, InspectRunsCleanOnTheSimulatedCampaign) {
  const auto r = RunShct("inspect --session=" + *dir_ + "/session.yaml");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("trials valid"), std::string::npos);
  EXPECT_NE(r.out.find("dp_static"), std::string::npos);
  EXPECT_NE(r.out.find("enc_1 range"), std::string::npos);
}

TEST_F(CommandLine, InspectListsEveryProblemAndFails) {
  const std::string dir = FreshDir("cli_broken");
  std::filesystem::copy(*dir_, dir, std::filesystem::copy_options::recursive |
                                        std::filesystem::copy_options::overwrite_existing);
  // Two broken trials: a non-numeric cell in rest.csv and a truncated dp_static.csv.
  {
    std::string rest = ReadFile(dir + "/rest.csv");
    const size_t line3 = rest.find('\n', rest.find('\n', rest.find("\nt") + 1) + 1);
    rest.insert(line3 + 1, "oops,");
    std::ofstream(dir + "/rest.csv") << rest;
    std::string dps = ReadFile(dir + "/dp_static.csv");
    std::ofstream(dir + "/dp_static.csv") << dps.substr(0, dps.size() - 7);
  }
  const auto r = RunShct("inspect --session=" + dir + "/session.yaml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.out.find("2 problem(s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rest.csv:"), std::string::npos);
  EXPECT_NE(r.out.find("dp_static.csv:"), std::string::npos);
}

TEST(Cli, InspectOfMissingManifestNamesIt) {
  const auto r = RunShct("inspect --session=/nonexistent/s.yaml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("/nonexistent/s.yaml"), std::string::npos);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
}

}  // namespace
}  // namespace shct
