// The command line on host-stamped timestamps: `inspect` states each trial's timing,
// and --max_time_jitter reaches the reader of every command that reads trials.

#include <gtest/gtest.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FreshDir;
using testing_util::ReadFile;
using testing_util::RunShct;

const std::string kXsens =
    std::string(SHCT_SOURCE_DIR) + "/tests/data/xsens/xsens_multipos.csv";

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(TimingCli, InspectStatesTheRateAndJitterOfARealRecording) {
  const auto r = RunShct("inspect --trial=" + kXsens);
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(Has(r.out, "rate 100.01 Hz")) << r.out;
  EXPECT_TRUE(
      Has(r.out,
          "  timing: nominal 9.99900 ms (100.010 Hz), intervals 9.00\u201310.4 ms, "
          "jitter 0.260 ms rms, 0.536 ms max (5.4 % of an interval)\n"))
      << r.out;
  EXPECT_TRUE(Has(r.out, "host-stamped timestamps")) << r.out;
  EXPECT_TRUE(Has(r.out, "all 1 trials valid")) << r.out;
}

TEST(TimingCli, TheFlagSetsTheTolerance) {
  // The recording deviates by up to 5.36 % of an interval (tests/io/trial_timing_test).
  const auto tight = RunShct("inspect --trial=" + kXsens + " --max_time_jitter=0.05");
  EXPECT_EQ(tight.exit_code, 1);
  EXPECT_TRUE(Has(tight.err, kXsens + ":10124:1: timestamp off the uniform grid: "))
      << tight.err;
  EXPECT_TRUE(Has(tight.err, "(5.3 % of an interval)")) << tight.err;
  EXPECT_EQ(RunShct("inspect --trial=" + kXsens + " --max_time_jitter=0.06").exit_code,
            0);
  const auto bad = RunShct("inspect --trial=" + kXsens + " --max_time_jitter=-1");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(bad.err,
            "shct inspect: --max_time_jitter=-1: expected a fraction of the sampling "
            "interval >= 0\n");
}

// Adds a seeded stamping jitter, uniform within ±5 % of the file's interval, to the
// `t` column of a CSV (trial or kinematics), keeping everything else as written.
void JitterTimes(const std::string& path, unsigned seed) {
  std::istringstream in(ReadFile(path));
  std::string out, line;
  int t_field = -1;
  double interval = 0.0, first = 0.0;
  size_t row = 0;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  while (std::getline(in, line)) {
    if (t_field < 0) {
      if (!line.empty() && line[0] != '#') {
        std::istringstream header(line);
        std::string name;
        for (int i = 0; std::getline(header, name, ','); ++i)
          if (name == "t") t_field = i;
      }
      out += line + "\n";
      continue;
    }
    std::vector<std::string> fields;
    std::istringstream cells(line);
    for (std::string f; std::getline(cells, f, ',');) fields.push_back(f);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    double t = std::stod(fields[t_field]);
    if (row == 0) first = t;
    if (row == 1) interval = t - first;
    if (row > 0)
      t += 0.05 * interval * unit(rng);  // row 0 kept: its interval is the scale
    char buf[64];
    fields[t_field] = std::string(buf, std::to_chars(buf, buf + sizeof buf, t).ptr);
    for (size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
    out += "\n";
    ++row;
  }
  std::ofstream(path, std::ios::trunc) << out;
}

TEST(TimingCli, EveryCommandThatReadsTrialsTakesTheTolerance) {
  const std::string dir = FreshDir("timing_cli_campaign");
  ASSERT_EQ(
      RunShct("simulate --quiet --seed=3 --duration_scale=0.2 --out=" + dir).exit_code,
      0);
  unsigned seed = 1;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == ".csv") JitterTimes(entry.path().string(), seed++);
  const std::string s = " --session=" + dir + "/session.yaml";
  const std::string truth = dir + "/truth.json";  // a calibration JSON (SPEC §5.4)
  const std::string out = FreshDir("timing_cli_out");

  // The default (25 %) reads every trial, stating the jitter (5 % of an interval).
  const auto inspect = RunShct("inspect" + s);
  EXPECT_EQ(inspect.exit_code, 0) << inspect.out << inspect.err;
  EXPECT_TRUE(Has(inspect.out, "host-stamped timestamps")) << inspect.out;
  EXPECT_TRUE(Has(inspect.out, "  timing: nominal ")) << inspect.out;
  const auto reference =
      RunShct("dp-reference --quiet --rig=" + dir + "/dp.yaml --trial=" + dir +
              "/dp_verify.csv --out=" + out + "/R.csv");
  EXPECT_EQ(reference.exit_code, 0) << reference.err;
  const auto verify = RunShct("verify --quiet --measured=" + dir +
                              "/dp_verify_truth.csv --reference=" + dir +
                              "/dp_verify_truth.csv --out=" + out + "/rmse.json");
  EXPECT_EQ(verify.exit_code, 0) << verify.err;

  // A tolerance below the jitter: each command refuses, naming the tolerance.
  const std::string tight = " --max_time_jitter=0.02";
  const std::vector<std::string> commands = {
      "inspect" + s,
      "calibrate-so" + s + " --out=" + out + "/A_so.json",
      "calibrate-mp" + s + " --positions=" + truth + " --out=" + out + "/A_mp.json",
      "calibrate-dp" + s + " --out=" + out + "/A_dp.json",
      "calibrate-gyro" + s + " --out=" + out + "/G.json",
      "kinematics --calibration=" + truth + " --rest=" + dir +
          "/rest.csv --trial=" + dir + "/dp_verify.csv --out=" + out + "/K.csv",
      "dp-reference --rig=" + dir + "/dp.yaml --trial=" + dir +
          "/dp_verify.csv --out=" + out + "/R2.csv",
      "verify --measured=" + dir + "/dp_verify_truth.csv --reference=" + out +
          "/R.csv --out=" + out + "/rmse2.json",
      "refine" + s + " --init=" + truth + " --out=" + out + "/refined.json",
      "report" + s + " --calibration=" + truth + " --out=" + out + "/report.html",
  };
  for (const std::string& c : commands) {
    const auto r = RunShct(c + tight);
    EXPECT_EQ(r.exit_code, 1) << c;
    EXPECT_TRUE(Has(r.err, "(max_time_jitter = 0.02)")) << c << "\n" << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/K.csv"));
  EXPECT_FALSE(std::filesystem::exists(out + "/report.html"));
}

TEST(TimingCli, HelpOfEveryCommandThatReadsTrialsListsTheFlag) {
  for (const char* c :
       {"calibrate-so", "calibrate-mp", "calibrate-dp", "calibrate-gyro", "kinematics",
        "dp-reference", "verify", "refine", "report", "inspect"}) {
    const auto r = RunShct(std::string(c) + " --help");
    EXPECT_TRUE(Has(r.out, "--max_time_jitter (largest deviation of a trial's timestamp"))
        << c << "\n"
        << r.out;
    EXPECT_TRUE(Has(r.out, "default: 0.25")) << c;
  }
}

}  // namespace
}  // namespace shct
