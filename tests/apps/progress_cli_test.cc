// Progress on stderr (core/progress.h, apps/command.h MakeProgressMeter): drawn when
// stderr is a terminal — here a pseudo-terminal from forkpty — and absent in pipes and
// with --quiet. The campaign is short (duration_scale 0.2), so every command takes a
// second or so; the meter draws its first line at the start of a phase and its final
// line at the end whatever the speed, so the assertions do not depend on timing.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::CommandResult;
using testing_util::FreshDir;
using testing_util::ListDir;
using testing_util::RunShct;
using testing_util::RunShctOnTerminal;
using testing_util::RunShctStderrToPipe;

class Progress : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("progress_campaign"));
    const auto r =
        RunShct("simulate --quiet --seed=7 --duration_scale=0.2 --out=" + *dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string* dir_;
};
std::string* Progress::dir_ = nullptr;

bool Has(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}

// Data rows of a trial CSV (not comments, not the header): its frame count.
size_t DataRows(const std::string& path) {
  std::ifstream in(path);
  size_t rows = 0;
  bool header = false;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      header = true;
      continue;
    }
    ++rows;
  }
  return rows;
}

std::string WithCommas(size_t n) {
  std::string d = std::to_string(n), s;
  for (size_t i = 0; i < d.size(); ++i) {
    if (i > 0 && (d.size() - i) % 3 == 0) s += ',';
    s += d[i];
  }
  return s;
}

// No trace of a progress line: no carriage return, none of the phase's texts.
void ExpectNoProgress(const CommandResult& r, const std::string& label) {
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_FALSE(Has(r.err, label)) << r.err;
  EXPECT_FALSE(Has(r.err, " ETA ")) << r.err;
}

TEST_F(Progress, KinematicsOnATerminalOnly) {
  const std::string out = FreshDir("progress_kinematics");
  const std::string args = "kinematics --calibration=" + *dir_ +
                           "/truth.json --rest=" + *dir_ + "/rest.csv --trial=" + *dir_ +
                           "/dp_verify.csv --out=" + out + "/K.csv";
  const size_t frames = DataRows(*dir_ + "/dp_verify.csv");
  ASSERT_GT(frames, 100u);

  const CommandResult tty = RunShctOnTerminal(args);
  ASSERT_EQ(tty.exit_code, 0) << tty.err;
  // The rest trial's reading in bytes, then the frames, redrawn with '\r' and closed
  // by a final line naming exactly the trial's frame count and the elapsed time.
  EXPECT_TRUE(Has(tty.err, "\rreading rest.csv  ")) << tty.err;
  EXPECT_TRUE(Has(tty.err, " MB")) << tty.err;
  EXPECT_TRUE(Has(tty.err, "\rkinematics  0 / ")) << tty.err;
  EXPECT_TRUE(Has(tty.err, "\rkinematics  " + WithCommas(frames) + " frames  in "))
      << tty.err;
  EXPECT_FALSE(Has(tty.out, "\r")) << "progress went to stdout";
  EXPECT_TRUE(Has(tty.out, "written " + out + "/K.csv"));

  const CommandResult pipe = RunShctStderrToPipe(args);
  ASSERT_EQ(pipe.exit_code, 0) << pipe.err;
  ExpectNoProgress(pipe, "kinematics  ");
  EXPECT_FALSE(Has(pipe.err, "reading rest.csv")) << pipe.err;

  const CommandResult quiet = RunShctOnTerminal(args + " --quiet");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "") << "--quiet on a terminal";

  // The default delay (1 s): this short trial's phases (≪ 0.1 s each) leave no line.
  const CommandResult brief = RunShctOnTerminal(args, /*progress_delay=*/"");
  ASSERT_EQ(brief.exit_code, 0) << brief.err;
  EXPECT_EQ(brief.err, "") << "short work on a terminal";
}

TEST_F(Progress, DpReferenceAndSimulateOnATerminalOnly) {
  const std::string out = FreshDir("progress_dp_reference");
  const std::string args = "dp-reference --rig=" + *dir_ + "/dp.yaml --trial=" + *dir_ +
                           "/dp_verify.csv --out=" + out + "/R.csv";
  const size_t frames = DataRows(*dir_ + "/dp_verify.csv");
  const CommandResult tty = RunShctOnTerminal(args);
  ASSERT_EQ(tty.exit_code, 0) << tty.err;
  EXPECT_TRUE(Has(tty.err, "\rreading dp_verify.csv  ")) << tty.err;
  EXPECT_TRUE(Has(tty.err, "\rdp-reference  " + WithCommas(frames) + " frames  in "))
      << tty.err;
  ExpectNoProgress(RunShctStderrToPipe(args), "dp-reference  ");
  EXPECT_EQ(RunShctOnTerminal(args + " --quiet").err, "");

  // simulate: trials written k / N, N the trial files it writes.
  const std::string sim = FreshDir("progress_simulate");
  const std::string sim_args = "simulate --seed=7 --duration_scale=0.2 --out=" + sim;
  const CommandResult s = RunShctOnTerminal(sim_args);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::string files = ListDir(sim);
  size_t trials = 0;
  for (size_t p = 0; (p = files.find(".csv\n", p)) != std::string::npos; ++p) ++trials;
  --trials;  // dp_verify_truth.csv is the truth, not a trial
  EXPECT_TRUE(Has(s.err, "\rsimulate  0 / " + std::to_string(trials) + " trials  0 %"))
      << s.err;
  EXPECT_TRUE(Has(s.err, "\rsimulate  " + std::to_string(trials) + " trials  in "))
      << s.err;
  const CommandResult sim_pipe = RunShctStderrToPipe(sim_args);
  ASSERT_EQ(sim_pipe.exit_code, 0);
  ExpectNoProgress(sim_pipe, "simulate  ");
}

TEST_F(Progress, RefineShowsItsPhasesOnATerminal) {
  const std::string out = FreshDir("progress_refine");
  const CommandResult r = RunShctOnTerminal("refine --session=" + *dir_ +
                                            "/session.yaml --out=" + out + "/h.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "\rreading trials  0 / ")) << r.err;
  EXPECT_TRUE(Has(r.err, "\rrefine: solver  0 / max 50 iterations")) << r.err;
  EXPECT_TRUE(Has(r.err, "  cost ")) << r.err;
  EXPECT_TRUE(Has(r.err, "\rrefine: covariance  in ")) << r.err;
}

// The old per-iteration lines went into pipes too (issue 5).
TEST_F(Progress, RefinePrintsNoProgressIntoAPipe) {
  const std::string out = FreshDir("progress_refine_pipe");
  const CommandResult r = RunShctStderrToPipe("refine --session=" + *dir_ +
                                              "/session.yaml --out=" + out + "/h.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectNoProgress(r, "refine: solver");
  EXPECT_FALSE(Has(r.err, "iteration")) << r.err;
  EXPECT_FALSE(Has(r.err, "cost ")) << r.err;
}

TEST_F(Progress, AnErrorStartsOnItsOwnLine) {
  const std::string out = FreshDir("progress_error");
  // dp_verify.csv with a non-number in its 2000th data row: the kinematics phase is
  // drawn (delay 0) when the stream meets it, so the error must end that line first.
  const std::string bad = out + "/bad_trial.csv";
  {
    std::ifstream in(*dir_ + "/dp_verify.csv");
    std::ofstream o(bad);
    std::string line;
    size_t data_rows = 0;
    bool header = false;
    while (std::getline(in, line)) {
      if (!header) {
        header = !line.empty() && line[0] != '#';
      } else if (++data_rows == 2000) {
        line = "x" + line.substr(line.find(','));  // t is not a number
      }
      o << line << "\n";
    }
    ASSERT_GT(data_rows, 2000u);
  }
  const CommandResult r = RunShctOnTerminal(
      "kinematics --calibration=" + *dir_ + "/truth.json --rest=" + *dir_ +
      "/rest.csv --trial=" + bad + " --out=" + out + "/K.csv");
  EXPECT_NE(r.exit_code, 0);
  ASSERT_TRUE(Has(r.err, " frames")) << "no kinematics phase was drawn: " << r.err;
  const size_t at = r.err.find("shct kinematics: ");
  ASSERT_NE(at, std::string::npos) << r.err;
  EXPECT_TRUE(at == 0 || r.err[at - 1] == '\n') << r.err;
  EXPECT_TRUE(Has(r.err, "bad_trial.csv:")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out + "/K.csv"));
}

TEST(ProgressHelp, SaysProgressIsForTerminalsOnly) {
  for (const char* cmd :
       {"kinematics", "dp-reference", "refine", "simulate", "demo", "inspect",
        "calibrate-so", "calibrate-mp", "calibrate-dp", "calibrate-gyro", "report"}) {
    const auto r = RunShct(std::string(cmd) + " --help");
    EXPECT_TRUE(Has(r.out, "only when it is a terminal")) << cmd << "\n" << r.out;
  }
  // A command without long work does not promise any.
  EXPECT_FALSE(Has(RunShct("verify --help").out, "only when it is a terminal"));
}

}  // namespace
}  // namespace shct
