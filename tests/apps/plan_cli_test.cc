// `shct plan` on the command line: the default plan written and predicted, a
// hand-written plan, bad input refused in one line with nothing written.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/apps/cli_util.h"

namespace shct::testing_util {
namespace {

TEST(PlanCli, DefaultPlanWrittenThenPredicted) {
  const std::string dir = FreshDir("plan_cli");
  const auto w = RunShct("plan --write_default=" + dir + "/plan.yaml --quiet");
  ASSERT_EQ(w.exit_code, 0) << w.err;
  // A short version of it, so that the test stays short.
  std::string text = ReadFile(dir + "/plan.yaml");
  text.replace(text.find("seed: 1\n"), 8, "seed: 1\nduration_scale: 0.25\n");
  std::ofstream(dir + "/short.yaml") << text;
  const auto r = RunShct("plan --plan=" + dir + "/short.yaml --out=" + dir + "/p.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("acc_sensitivity_rel"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("unobservable: none"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadFile(dir + "/p.json"));
  EXPECT_EQ(j["format"], "shct-plan-prediction/1");
  EXPECT_GT(j["channels"]["acc_1"]["sensitivity_rel"].get<double>(), 0.0);
  EXPECT_EQ(j["channels"].size(), 23u);
  // The linear commands' prediction (default --linear): the four, each with its classes
  // and budget; their σ against a noisy recording is tests/plan/plan_linear_test.cc's.
  EXPECT_NE(r.out.find("calibrate-gyro  gyro_sensitivity_rel"), std::string::npos)
      << r.out;
  ASSERT_TRUE(j.contains("linear")) << j.dump();
  for (const char* c :
       {"calibrate-so", "calibrate-mp", "calibrate-dp", "calibrate-gyro"}) {
    ASSERT_TRUE(j["linear"].contains(c)) << c;
    EXPECT_FALSE(j["linear"][c].contains("error")) << j["linear"][c].dump();
    EXPECT_TRUE(j["linear"][c].contains("uncertainty_budget")) << c;
  }
  EXPECT_GT(
      j["linear"]["calibrate-dp"]["classes"]["acc_position_mm"]["median"].get<double>(),
      0.0);
  // --linear=false: refine's prediction alone.
  const auto q = RunShct("plan --plan=" + dir +
                         "/short.yaml --linear=false --out=" + dir + "/q.json");
  ASSERT_EQ(q.exit_code, 0) << q.err;
  EXPECT_FALSE(nlohmann::json::parse(ReadFile(dir + "/q.json")).contains("linear"));
}

TEST(PlanCli, BadPlansRefusedInOneLineWritingNothing) {
  const std::string dir = FreshDir("plan_cli_bad");
  std::ofstream(dir + "/typo.yaml")
      << "format: shct-plan/1\ntrials:\n  mp: {amplitude: 40}\n";
  std::ofstream(dir + "/range.yaml")
      << "format: shct-plan/1\nrigs: {range: {mp_max_deg: 30}}\n"
         "trials:\n  mp: {amplitude_deg: 40}\n";
  const struct {
    const char* file;
    const char* message;
  } cases[] = {
      {"typo.yaml", "typo.yaml:3:19: trials.mp.amplitude: unknown key 'amplitude'"},
      {"range.yaml",
       "range.yaml:4:7: trial mp: swings to 40 deg, beyond the rig's range mp_max_deg "
       "30"},
  };
  for (const auto& c : cases) {
    const auto r =
        RunShct("plan --plan=" + dir + "/" + c.file + " --out=" + dir + "/p.json");
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(FileExists(dir + "/p.json"));
  }
  const auto none = RunShct("plan --out=" + dir + "/p.json");
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.err.find("--plan=P.yaml is required"), std::string::npos) << none.err;
}

}  // namespace
}  // namespace shct::testing_util
