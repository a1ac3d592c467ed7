// The command line: exit codes, one-line messages, files written or not.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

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

// One simulated campaign, short, shared by the tests of this file.
class CommandLine : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("cli_campaign"));
    const auto r =
        RunShct("simulate --quiet --seed=5 --duration_scale=0.2 --out=" + *dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string* dir_;
};
std::string* CommandLine::dir_ = nullptr;

int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST(Cli, HelpListsEveryCommandOfTheSpec) {
  const auto r = RunShct("help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* c : {"calibrate-so", "calibrate-mp", "calibrate-dp", "calibrate-gyro",
                        "save-cluster", "kinematics", "dp-reference", "verify",
                        "simulate", "report", "demo", "inspect"}) {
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
  EXPECT_NE(r.err.find("--seed is not a flag of this command"), std::string::npos)
      << r.err;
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
  for (const char* f : {"helmet.yaml", "mp_x.yaml", "mp_y.yaml", "dp.yaml",
                        "session.yaml", "so_reference.csv", "so_motion.csv", "mp_x.csv",
                        "mp_y.csv", "dp_static.csv", "dp_dynamic.csv", "rest.csv",
                        "dp_verify.csv", "truth.json", "dp_verify_truth.csv"}) {
    EXPECT_NE(listing.find(std::string(f) + "\n"), std::string::npos) << f;
  }
  // Temporaries: ".<name>.shct-tmp.<pid>.<n>" (before issue 9 "<name>.tmp.<pid>.<n>").
  EXPECT_EQ(listing.find("tmp."), std::string::npos) << "temporary files left behind";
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
  std::filesystem::copy(*dir_, dir,
                        std::filesystem::copy_options::recursive |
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

// The seed's scripts I–VIII as commands, chained as a user runs them (SPEC §6).
TEST_F(CommandLine, PipelineCommandsChain) {
  const std::string out = FreshDir("cli_pipeline");
  const std::string s = " --quiet --session=" + *dir_ + "/session.yaml";
  auto run = [](const std::string& args) {
    const auto r = RunShct(args);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
    return r;
  };
  run("calibrate-so" + s + " --out=" + out + "/A_so.json");
  run("calibrate-mp" + s + " --positions=" + out + "/A_so.json --out=" + out +
      "/A_mp.json");
  run("calibrate-dp" + s + " --out=" + out + "/A_dp.json");
  run("calibrate-gyro" + s + " --out=" + out + "/G.json");
  run("save-cluster --quiet --accel=" + out + "/A_dp.json --gyro=" + out +
      "/G.json --out=" + out + "/helmet.json --mat=" + out + "/helmet.mat");
  run("kinematics --quiet --calibration=" + out + "/helmet.json --rest=" + *dir_ +
      "/rest.csv --trial=" + *dir_ + "/dp_verify.csv --out=" + out + "/K.csv");
  run("dp-reference --quiet --rig=" + *dir_ + "/dp.yaml --trial=" + *dir_ +
      "/dp_verify.csv --out=" + out + "/R.csv");
  const auto v = run("verify --measured=" + out + "/K.csv --reference=" + out +
                     "/R.csv --out=" + out + "/rmse.json");
  EXPECT_NE(v.out.find("angular velocity"), std::string::npos) << v.out;
  for (const char* f : {"A_so.json", "A_mp.json", "A_dp.json", "G.json", "helmet.json",
                        "helmet.mat", "K.csv", "R.csv", "rmse.json"}) {
    EXPECT_TRUE(FileExists(out + "/" + f)) << f;
  }
  EXPECT_NE(ReadFile(out + "/helmet.json").find("\"format\": \"shct-calibration/1\""),
            std::string::npos);
  // The consistency verdict's line, SPEC §5.5's columns, then kinematics' extra
  // `saturated` and `consistency_chi2` (io/kinematics_csv.h).
  EXPECT_EQ(ReadFile(out + "/K.csv").rfind("# kinematics: consistency: ", 0), 0u);
  EXPECT_NE(ReadFile(out + "/K.csv")
                .find("\nt,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,saturated,"
                      "consistency_chi2\n"),
            std::string::npos);
  EXPECT_EQ(ReadFile(out + "/R.csv")
                .rfind("t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n", 0),
            0u);
  EXPECT_NE(ReadFile(out + "/rmse.json").find("\"wdot_norm\""), std::string::npos);
}

TEST_F(CommandLine, FailingCommandsWriteNothing) {
  const std::string out = FreshDir("cli_fail");
  // MP needs positions.
  auto r = RunShct("calibrate-mp --session=" + *dir_ + "/session.yaml --out=" + out +
                   "/A.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--positions"), std::string::npos) << r.err;
  // A calibration that does not exist.
  r = RunShct("kinematics --calibration=" + out + "/none.json --rest=" + *dir_ +
              "/rest.csv --trial=" + *dir_ + "/dp_verify.csv --out=" + out + "/K.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("none.json"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  // A malformed direction flag.
  r = RunShct("kinematics --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ +
              "/rest.csv --rest_gravity_in_helmet=0,0 --trial=" + *dir_ +
              "/dp_verify.csv --out=" + out + "/K.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("rest_gravity_in_helmet"), std::string::npos) << r.err;
  // A trial whose sensor channels do not match the calibration (rest used as trial is
  // fine; an SO reference trial has no accelerometers).
  r = RunShct("kinematics --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ +
              "/rest.csv --trial=" + *dir_ + "/so_reference.csv --out=" + out + "/K.csv");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("so_reference.csv"), std::string::npos) << r.err;
  EXPECT_EQ(ListDir(out), "") << "a failed command left files behind";
}

TEST_F(CommandLine, RefineWritesUncertaintiesAndRefusesAnUnknownLoss) {
  const std::string out = FreshDir("cli_refine");
  auto r = RunShct("refine --quiet --session=" + *dir_ + "/session.yaml --out=" + out +
                   "/helmet.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = ReadFile(out + "/helmet.json");
  EXPECT_NE(json.find("\"axis_deg\""), std::string::npos);
  EXPECT_NE(json.find("\"position_mm\""), std::string::npos);
  EXPECT_NE(json.find("\"covariance\""), std::string::npos);
  r = RunShct("refine --loss=tukey --session=" + *dir_ + "/session.yaml --out=" + out +
              "/other.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--loss=tukey"), std::string::npos) << r.err;
  EXPECT_FALSE(FileExists(out + "/other.json"));
  // --bin_frames: automatic by default (5 frames per residual at 1 kHz, 10 Hz), stated
  // in the provenance; a negative value is refused before anything is written.
  EXPECT_NE(json.find("\"frames_per_residual\""), std::string::npos);
  EXPECT_NE(json.find("\"timing_s\""), std::string::npos);
  r = RunShct("refine --quiet --bin_frames=2 --session=" + *dir_ +
              "/session.yaml --out=" + out + "/binned.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadFile(out + "/binned.json").find("\"bin_frames_option\": 2"),
            std::string::npos);
  // --threads (issue 23): a negative count is refused, naming the flag, writing nothing.
  r = RunShct("refine --threads=-2 --session=" + *dir_ + "/session.yaml --out=" + out +
              "/threads.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--threads=-2: expected 0 (one per core) or more"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(FileExists(out + "/threads.json"));
  r = RunShct("refine --bin_frames=-1 --session=" + *dir_ + "/session.yaml --out=" + out +
              "/bad.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bin_frames"), std::string::npos) << r.err;
  EXPECT_FALSE(FileExists(out + "/bad.json"));
}

// Several sessions from the command line (comma-separated --session): one offset per
// session and channel, each with its std and near the simulator's truth.
TEST(Cli, RefineOfTwoSessionsWritesEverySessionsOffsets) {
  const std::string dir = FreshDir("cli_refine_sessions");
  auto r =
      RunShct("simulate --quiet --seed=6 --duration_scale=0.1 --sessions=2 --out=" + dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunShct("refine --quiet --session=" + dir + "/session.yaml," + dir +
              "/session_2/session.yaml --out=" + dir + "/refined.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Calibration> c = ReadCalibrationJson(dir + "/refined.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  StatusOr<Calibration> truth = ReadCalibrationJson(dir + "/truth.json");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  ASSERT_EQ(c->session_offsets.size(), 2u);
  ASSERT_EQ(truth->session_offsets.size(), 2u);
  const size_t channels = c->accelerometers.size() + c->gyroscopes.size();
  EXPECT_EQ(channels, 23u);
  for (size_t k = 0; k < 2; ++k) {
    const SessionOffsets& est = c->session_offsets[k];
    EXPECT_EQ(est.session, "session_" + std::to_string(k + 1));
    EXPECT_EQ(est.session, truth->session_offsets[k].session);
    ASSERT_EQ(est.channels.size(), channels) << est.session;
    std::map<std::string, double> true_offset;
    for (const auto& [ch, o] : truth->session_offsets[k].channels)
      true_offset[ch] = o.offset;
    for (const auto& [ch, o] : est.channels) {
      ASSERT_TRUE(o.std.has_value()) << est.session << " " << ch;
      ASSERT_TRUE(true_offset.count(ch)) << ch;
      // 46 offsets: P(any beyond 4.5σ) ≈ 46 × 6.8e-6 ≈ 3e-4 for honest σ (the 3σ
      // statistics of the sessions are tests/refine/refine_sessions_test.cc's).
      EXPECT_LT(std::abs(o.offset - true_offset[ch]), 4.5 * *o.std)
          << est.session << " " << ch;
    }
  }
  // The top level carries the last session's offsets (SPEC §5.4).
  EXPECT_EQ(c->accelerometers[0].offset, c->session_offsets[1].channels[0].second.offset);
  EXPECT_NE(ReadFile(dir + "/refined.json").find("\"session_2\""), std::string::npos);
  std::filesystem::remove_all(dir);  // ~30 MB of trials
}

// Trials that leave parameters unobservable: the command reports them, still exits 0
// and writes a valid calibration with std where it is known. The manifest keeps only
// the SO trials and rest (the rig trials are dropped), the initial values come from
// --init: the gyros then have rows on rest only, where ω = 0, so their S and n are not
// observable; the accelerometers are, by the SO tumble.
TEST_F(CommandLine, RefineReportsUnobservableGyrosAndStillWritesTheCalibration) {
  const std::string out = FreshDir("cli_refine_unobservable");
  std::string manifest;
  {
    std::stringstream in(ReadFile(*dir_ + "/session.yaml"));
    for (std::string line; std::getline(in, line);) {
      if (line.find("kind: mp") != std::string::npos ||
          line.find("kind: dp_") != std::string::npos)
        continue;
      manifest += line + "\n";
    }
  }
  ASSERT_NE(manifest.find("kind: so_motion"), std::string::npos);
  ASSERT_NE(manifest.find("kind: rest"), std::string::npos);
  const std::string so_only = *dir_ + "/so_and_rest_only.yaml";  // beside the trials
  std::ofstream(so_only) << manifest;
  const auto r = RunShct("refine --init=" + *dir_ + "/truth.json --session=" + so_only +
                         " --out=" + out + "/helmet.json");
  std::filesystem::remove(so_only);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* g : {"gyro_1", "gyro_2", "gyro_3"}) {
    EXPECT_NE(r.out.find(std::string("UNOBSERVABLE ") + g + ": not observable"),
              std::string::npos)
        << r.out;
    EXPECT_NE(r.err.find(std::string("warning: refine: ") + g + ": not observable"),
              std::string::npos)
        << r.err;
  }
  EXPECT_EQ(r.out.find("UNOBSERVABLE acc_"), std::string::npos) << r.out;
  StatusOr<Calibration> c = ReadCalibrationJson(out + "/helmet.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  for (const GyroscopeCalibration& g : c->gyroscopes) EXPECT_FALSE(g.std) << g.channel;
  for (const AccelerometerCalibration& a : c->accelerometers)
    EXPECT_TRUE(a.std && a.std->position_mm) << a.channel;
  ASSERT_TRUE(c->provenance.contains("unobservable"));
  EXPECT_EQ(c->provenance["unobservable"].size(), 3u);
}

TEST_F(CommandLine, ReportIsOneSelfContainedPageAndRefusesBadInputs) {
  const std::string out = FreshDir("cli_report");
  const std::string s = " --session=" + *dir_ + "/session.yaml";
  auto r = RunShct("report --quiet" + s + " --calibration=" + *dir_ +
                   "/truth.json --out=" + out + "/report.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = ReadFile(out + "/report.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("Content-Security-Policy"), std::string::npos);
  EXPECT_NE(html.find("var uPlot="), std::string::npos) << "uPlot is not inlined";
  // Nothing is loaded from elsewhere: no external script, style or link.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);

  // A calibration that does not exist: one line naming it, nothing written.
  const std::string bad = FreshDir("cli_report_bad");
  r = RunShct("report" + s + " --calibration=" + bad + "/none.json --out=" + bad +
              "/r.html");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("none.json"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  // A calibration of another helmet (acc_20 renamed): names the missing channel.
  std::string truth = ReadFile(*dir_ + "/truth.json");
  for (size_t p = truth.find("\"acc_20\""); p != std::string::npos;
       p = truth.find("\"acc_20\"", p))
    truth.replace(p, 8, "\"acc_99\"");
  std::ofstream(bad + "/other.json") << truth;
  r = RunShct("report" + s + " --calibration=" + bad + "/other.json --out=" + bad +
              "/r.html");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("acc_20"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("different helmets"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  // The verification needs both series; --out is required.
  r = RunShct("report" + s + " --calibration=" + *dir_ + "/truth.json --measured=" +
              *dir_ + "/dp_verify_truth.csv --out=" + bad + "/r.html");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--reference"), std::string::npos) << r.err;
  r = RunShct("report" + s + " --calibration=" + *dir_ + "/truth.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  std::filesystem::remove(bad + "/other.json");
  EXPECT_EQ(ListDir(bad), "") << "a failed report left files behind";
}

TEST_F(CommandLine, RefineRigFlagsReachTheOutputAndExcludeEachOther) {
  const std::string out = FreshDir("cli_refine_rig");
  auto r = RunShct("refine --quiet --refine_mount_origin --refine_dp_slider --session=" +
                   *dir_ + "/session.yaml --out=" + out + "/helmet.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--refine_dp_slider"), std::string::npos) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_EQ(ListDir(out), "") << "a failed command left files behind";
  r = RunShct("refine --quiet --refine_dp_slider --rig_max_passes=1 --session=" + *dir_ +
              "/session.yaml --out=" + out + "/helmet.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string json = ReadFile(out + "/helmet.json");
  EXPECT_NE(json.find("\"rig_parameters\""), std::string::npos);
  EXPECT_NE(json.find("\"slider_mm\""), std::string::npos);
  EXPECT_NE(json.find("\"joint\""), std::string::npos);
}

// The first line of a CSV that is not a '#' comment: its column names.
std::string CsvHeader(const std::string& path) {
  std::stringstream in(ReadFile(path));
  std::string line;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') {
  }
  return line;
}

// `simulate --accelerometer_only_sessions`: those sessions' mp and so_motion trials are
// written without gyro columns; bad lists are refused in one line, nothing written.
// refine and report then run on such a campaign (issue 9: they stopped on "mp_x.csv:
// missing channel column `gyro_1`"), and refuse the same trials under a second session
// name (a manifest copied and renamed), naming both entries, writing nothing.
TEST(Cli, AccelerometerOnlySessionsAndRepeatedTrials) {
  const std::string bad = FreshDir("cli_acc_only_bad") + "/campaign";
  for (const char* list : {"3", "x", "2,", "0", "2,2"}) {
    const auto r =
        RunShct("simulate --quiet --sessions=2 --accelerometer_only_sessions=" +
                std::string(list) + " --out=" + bad);
    EXPECT_NE(r.exit_code, 0) << list;
    EXPECT_NE(r.err.find("accelerometer_only_sessions"), std::string::npos) << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_FALSE(FileExists(bad)) << list;
  }
  const auto help = RunShct("simulate --help");
  EXPECT_NE(help.out.find("--accelerometer_only_sessions"), std::string::npos)
      << help.out;

  const std::string dir = FreshDir("cli_acc_only");
  auto r = RunShct(
      "simulate --quiet --seed=8 --duration_scale=0.1 --sessions=2 "
      "--accelerometer_only_sessions=2 --out=" +
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f :
       {"session_2/mp_x.csv", "session_2/mp_y.csv", "session_2/so_motion.csv"}) {
    const std::string header = CsvHeader(dir + "/" + f);
    EXPECT_NE(header.find("acc_20"), std::string::npos) << f << ": " << header;
    EXPECT_EQ(header.find("gyro_"), std::string::npos) << f << ": " << header;
  }
  for (const char* f :
       {"mp_x.csv", "so_motion.csv", "session_2/dp_dynamic.csv", "session_2/rest.csv"})
    EXPECT_NE(CsvHeader(dir + "/" + f).find("gyro_3"), std::string::npos) << f;

  const std::string sessions =
      " --session=" + dir + "/session.yaml," + dir + "/session_2/session.yaml";
  r = RunShct("refine --quiet" + sessions + " --out=" + dir + "/refined.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  StatusOr<Calibration> c = ReadCalibrationJson(dir + "/refined.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  for (const GyroscopeCalibration& g : c->gyroscopes) EXPECT_TRUE(g.std) << g.channel;
  r = RunShct("report --quiet" + sessions + " --calibration=" + dir +
              "/refined.json --out=" + dir + "/report.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  std::string yaml = ReadFile(dir + "/session_2/session.yaml");
  const std::string name = "session: session_2";
  ASSERT_NE(yaml.find(name), std::string::npos);
  yaml.replace(yaml.find(name), name.size(), "session: session_2_again");
  std::ofstream(dir + "/session_2/again.yaml") << yaml;
  const std::string twice =
      " --session=" + dir + "/session_2/session.yaml," + dir + "/session_2/again.yaml";
  for (const std::string& cmd : {"refine" + twice + " --out=" + dir + "/twice.json",
                                 "report" + twice + " --calibration=" + dir +
                                     "/refined.json --out=" + dir + "/twice.html"}) {
    r = RunShct(cmd);
    EXPECT_NE(r.exit_code, 0) << cmd;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    for (const char* part : {"again.yaml:", "\"session_2_again\"", "\"session_2\"",
                             "same file", "counted twice"})
      EXPECT_NE(r.err.find(part), std::string::npos) << part << ": " << r.err;
  }
  EXPECT_FALSE(FileExists(dir + "/twice.json"));
  EXPECT_FALSE(FileExists(dir + "/twice.html"));
  std::filesystem::remove_all(dir);
}

TEST(Cli, InspectOfMissingManifestNamesIt) {
  const auto r = RunShct("inspect --session=/nonexistent/s.yaml");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("/nonexistent/s.yaml"), std::string::npos);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
}

}  // namespace
}  // namespace shct
