// `shct calibrate-static` (issue 11) on the command line: the real Xsens recording in
// raw counts end to end, a refusal that writes nothing, and the drift verdict on the
// simulated helmet (`simulate --multipos`), and that the output does not depend on
// the heap.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::ReadFile;
using testing_util::RunShct;

std::string XsensSession(const std::string& dir, const std::string& gravity) {
  std::ofstream(dir + "/helmet.yaml") << "accelerometers: [acc_1, acc_2, acc_3]\n"
                                         "gyroscopes: [gyro_1, gyro_2, gyro_3]\n";
  std::ofstream(dir + "/session.yaml")
      << "session: xsens\nhelmet: helmet.yaml\ngravity_mm_s2: " << gravity
      << "\ntrials:\n  - {kind: multipos, file: \"" << SHCT_SOURCE_DIR
      << "/tests/data/xsens/xsens_multipos.csv\", unit: counts}\n";
  return dir + "/session.yaml";
}

TEST(CalibrateStaticCli, CalibratesTheXsensRecordingAndPrintsTheHolds) {
  const std::string dir = FreshDir("calibrate_static_xsens");
  const std::string session = XsensSession(dir, "9817.44");
  const auto r =
      RunShct("calibrate-static --session=" + session + " --out=" + dir + "/C.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("holds found: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frame: fixed by the channels"), std::string::npos);
  EXPECT_EQ(r.err.find("saturat"), std::string::npos) << r.err;  // counts: no rails
  const nlohmann::json c = nlohmann::json::parse(ReadFile(dir + "/C.json"));
  EXPECT_EQ(c["accelerometers"].size(), 3u);
  EXPECT_EQ(c["gyroscopes"].size(), 3u);
  EXPECT_TRUE(c["accelerometers"][2].contains("std"));
  EXPECT_GE(c["provenance"]["holds"].size(), 36u);
  EXPECT_EQ(c["provenance"]["channel_unit"], "counts");
  EXPECT_TRUE(c.contains("covariance"));
  // The table printed is in the trial's unit, never volts: S in counts per mm/s² and
  // per rad/s, offsets and their σ in counts (not "mV").
  EXPECT_NE(r.out.find("S counts/(mm/s²)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("S counts/(rad/s)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("σ_O counts"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("V/("), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("mV"), std::string::npos) << r.out;
}

// --reference: the drift verdict is printed and kept in the provenance ("drift"), so
// that `shct report` can show it. The reference is this recording's own calibration
// with acc_2's sensitivity raised by 1 %: the recalibration is the same data, so acc_2
// alone drifts, by ΔS/S = 1/1.01 − 1 = −0.990 % (hand-derived), which is ~300 of its
// σ (0.0033 %), and no other channel moves (the gauge by the reference's axes is the
// channels' own frame: the rotation is the identity up to the solver's tolerance).
TEST(CalibrateStaticCli, TheDriftVerdictIsKeptInTheProvenance) {
  const std::string dir = FreshDir("calibrate_static_drift");
  const std::string session = XsensSession(dir, "9817.44");
  const auto first =
      RunShct("calibrate-static --session=" + session + " --out=" + dir + "/C0.json");
  ASSERT_EQ(first.exit_code, 0) << first.err;
  nlohmann::json c0 = nlohmann::json::parse(ReadFile(dir + "/C0.json"));
  EXPECT_FALSE(c0["provenance"].contains("drift"));  // no reference, no verdict
  ASSERT_EQ(c0["accelerometers"][1]["channel"], "acc_2");
  const double s2 = c0["accelerometers"][1]["sensitivity"].get<double>();
  c0["accelerometers"][1]["sensitivity"] = 1.01 * s2;
  std::ofstream(dir + "/C0_changed.json") << c0.dump(2);
  const auto r = RunShct("calibrate-static --session=" + session + " --out=" + dir +
                         "/C.json --reference=" + dir + "/C0_changed.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json c = nlohmann::json::parse(ReadFile(dir + "/C.json"));
  ASSERT_TRUE(c["provenance"].contains("drift"));
  const nlohmann::json& d = c["provenance"]["drift"];
  EXPECT_EQ(d["reference"], dir + "/C0_changed.json");
  EXPECT_EQ(d["max_sigmas"].get<double>(), 3.0);
  EXPECT_EQ(d["flagged"].get<int>(), 1);
  ASSERT_EQ(d["channels"].size(), 6u);  // 3 accelerometers, 3 gyros
  for (const nlohmann::json& ch : d["channels"]) {
    const bool acc2 = ch["channel"] == "acc_2";
    EXPECT_EQ(ch["flagged"].get<bool>(), acc2) << ch.dump();
    if (acc2) {
      EXPECT_NEAR(ch["relative_sensitivity"].get<double>(), 1.0 / 1.01 - 1.0, 1e-6);
      EXPECT_LT(ch["z_sensitivity"].get<double>(), -100.0);
    }
  }
  EXPECT_NE(r.out.find("1 channel(s) flagged"), std::string::npos) << r.out;
}

// `shct report` of the calibration with its session (no rig trial, no rest trial):
// before issue 11's report it stopped on the missing rest trial.
TEST(CalibrateStaticCli, TheCalibrationIsReported) {
  const std::string dir = FreshDir("calibrate_static_report");
  const std::string session = XsensSession(dir, "9817.44");
  const auto c = RunShct("calibrate-static --quiet --session=" + session +
                         " --out=" + dir + "/C.json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto r = RunShct("report --session=" + session + " --calibration=" + dir +
                         "/C.json --out=" + dir + "/R.html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 3 + 3 channel plots, 6 of the section (signal, m(t), 3 per hold, gyro moves).
  EXPECT_NE(r.out.find("12 plots, 1 trials"), std::string::npos) << r.out;
  const std::string html = ReadFile(dir + "/R.html");
  EXPECT_NE(html.find("\"multipos\":{\"id\":\"multipos\""), std::string::npos);
  EXPECT_NE(html.find("\"unit\":\"counts\""), std::string::npos);
}

TEST(CalibrateStaticCli, WithoutAMultiposTrialFailsAndWritesNothing) {
  const std::string dir = FreshDir("calibrate_static_none");
  std::ofstream(dir + "/helmet.yaml") << "accelerometers: [acc_1, acc_2, acc_3]\n";
  std::ofstream(dir + "/rest.csv") << "t,acc_1,acc_2,acc_3\n0,1,1,1\n0.01,1,1,1\n";
  std::ofstream(dir + "/session.yaml")
      << "session: s\nhelmet: helmet.yaml\ntrials:\n  - {kind: rest, file: rest.csv}\n";
  const auto r = RunShct("calibrate-static --session=" + dir +
                         "/session.yaml --out=" + dir + "/C.json");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("multipos"), std::string::npos) << r.err;
  EXPECT_FALSE(FileExists(dir + "/C.json"));
}

// The drift verdict through the simulator, on the command line (issue 11 "Done
// when"): one helmet (--helmet_seed=1), a first field check calibrated without a
// reference, then two more of the same helmet (other attitudes and noise): one with
// acc_5's sensitivity changed by +1 % (--sensitivity_change=acc_5:1), one unchanged,
// each checked with --reference. Short trials (--duration_scale=0.05: multipos rest
// 5 s, 16 holds of 2.5 s). 69 quantities at 3σ: a false flag has a chance of ~15 %
// per check for Gaussian errors; the seeds are fixed.
TEST(CalibrateStaticCli, DriftVerdictOnTheSimulatedHelmetFlagsTheChangedChannelOnly) {
  const std::string dir = FreshDir("calibrate_static_drift");
  const std::string sim =
      "simulate --quiet --multipos --duration_scale=0.05 --helmet_seed=1 ";
  auto r = RunShct(sim + "--seed=1 --out=" + dir + "/a");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_NE(ReadFile(dir + "/a/session.yaml").find("kind: multipos"), std::string::npos);
  r = RunShct("calibrate-static --session=" + dir + "/a/session.yaml --out=" + dir +
              "/a/C.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("holds found: 17"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frame: fixed by the channels"), std::string::npos) << r.out;

  r = RunShct(sim + "--seed=2 --sensitivity_change=acc_5:1 --out=" + dir + "/b");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunShct("calibrate-static --session=" + dir + "/b/session.yaml --reference=" + dir +
              "/a/C.json --out=" + dir + "/b/C.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("frame: frame of the reference calibration"), std::string::npos);
  EXPECT_NE(r.out.find("1 channel(s) flagged"), std::string::npos) << r.out;
  size_t flagged_lines = 0;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.find("DRIFT") == std::string::npos) continue;
    ++flagged_lines;
    EXPECT_EQ(line.rfind("  acc_5 ", 0), 0u) << line;
    // dS/S printed as a percentage: +1 % within ~0.2 % (σ_S/S ≈ 0.07 % combined).
    std::istringstream fields(line);
    std::string channel, ds;
    fields >> channel >> ds;
    EXPECT_NEAR(std::stod(ds), 1.0, 0.25) << line;
  }
  EXPECT_EQ(flagged_lines, 1u) << r.out;

  r = RunShct(sim + "--seed=3 --out=" + dir + "/c");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunShct("calibrate-static --session=" + dir + "/c/session.yaml --reference=" + dir +
              "/a/C.json --out=" + dir + "/c/C.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("0 channel(s) flagged"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("DRIFT"), std::string::npos) << r.out;
}

// The output does not depend on the heap's history. ceres::Covariance orders its
// Jacobian's columns by the parameter blocks' addresses; while the accelerometer
// solve's blocks were separate allocations, glibc without its thread cache
// (GLIBC_TUNABLES=glibc.malloc.tcache_count=0) put them in another order and the
// covariance, hence every std, changed in its last digits (~1e-10 relative on this
// trial): the same data gave another file. Now they share one buffer in a fixed order.
// (Outside glibc the variable is ignored and both runs are alike anyway.)
TEST(CalibrateStaticCli, TheCalibrationDoesNotDependOnTheHeap) {
  const std::string dir = FreshDir("calibrate_static_heap");
  auto r = RunShct(
      "simulate --quiet --multipos --duration_scale=0.05 --helmet_seed=1 --seed=1 "
      "--out=" +
      dir + "/a");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string calibrate =
      "calibrate-static --quiet --session=" + dir + "/a/session.yaml --out=" + dir;
  r = RunShct(calibrate + "/C1.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const char* previous = std::getenv("GLIBC_TUNABLES");
  const std::string saved = previous ? previous : "";
  ::setenv("GLIBC_TUNABLES", "glibc.malloc.tcache_count=0", 1);
  r = RunShct(calibrate + "/C2.json");
  if (previous)
    ::setenv("GLIBC_TUNABLES", saved.c_str(), 1);
  else
    ::unsetenv("GLIBC_TUNABLES");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string c1 = ReadFile(dir + "/C1.json"), c2 = ReadFile(dir + "/C2.json");
  ASSERT_FALSE(c1.empty());
  EXPECT_TRUE(c1 == c2) << "the two runs' calibrations differ";
}

TEST(CalibrateStaticCli, SimulateRefusesABadSensitivityChange) {
  const std::string dir = FreshDir("calibrate_static_bad_change");
  auto r = RunShct("simulate --multipos --sensitivity_change=acc_5 --out=" + dir + "/x");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--sensitivity_change: \"acc_5\" is not CHANNEL:PERCENT"),
            std::string::npos)
      << r.err;
  r = RunShct("simulate --multipos --sensitivity_change=acc_99:1 --out=" + dir + "/y");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no channel acc_99"), std::string::npos) << r.err;
  EXPECT_FALSE(FileExists(dir + "/y/session.yaml"));
}

}  // namespace
}  // namespace shct
