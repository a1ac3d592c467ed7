// `shct simulate --fault=SPEC` on the real binary (sim/faults.h): the flag repeated, the
// records in truth.json, and the refusals (one line, exit non-zero, nothing written).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "tests/apps/cli_util.h"

namespace shct {
namespace {

using testing_util::FileExists;
using testing_util::FreshDir;
using testing_util::ListDir;
using testing_util::ReadFile;
using testing_util::RunShct;

TEST(SimulateFaultsCli, RepeatedFlagsAreAllAppliedAndRecorded) {
  const std::string dir = FreshDir("simulate_faults");
  const auto r = RunShct(
      "simulate --quiet --duration_scale=0.05 --fault=acc_7:gain=1.05 "
      "--fault='acc_3,acc_4:swap;rest:acc_2:step=0.01' --fault acc_9:stuck@1.5 --out=" +
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json truth = nlohmann::json::parse(ReadFile(dir + "/truth.json"));
  const nlohmann::json& records = truth["provenance"]["faults"];
  ASSERT_EQ(records.size(), 4u) << records.dump(1);
  EXPECT_EQ(records[0]["spec"], "rest:acc_2:step=0.01");  // rest comes before dp_verify
  EXPECT_EQ(records[1]["spec"], "dp_verify:acc_7:gain=1.05");
  EXPECT_EQ(records[2]["spec"], "dp_verify:acc_3,acc_4:swap");
  EXPECT_EQ(records[3]["spec"], "dp_verify:acc_9:stuck@1.5");
  EXPECT_EQ(records[3]["start_frame"], 1500);
}

TEST(SimulateFaultsCli, RefusesMalformedSpecsWritingNothing) {
  for (const auto& [flag, expected] : std::vector<std::pair<std::string, std::string>>{
           {"--fault=acc_7:gain=x", "gain needs a number"},
           {"--fault=acc_77:gain=2", "the helmet has no channel acc_77"},
           {"--fault=acc_7:stuck@9", "t = 9 s is outside dp_verify.csv"},
           {"--fault=acc_7:gain=2 --fault=acc_1:melt", "unknown fault \"melt\""},
       }) {
    const std::string dir = FreshDir("simulate_faults_bad");
    const auto r = RunShct("simulate --duration_scale=0.05 " + flag + " --out=" + dir);
    EXPECT_NE(r.exit_code, 0) << flag;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
    EXPECT_EQ(ListDir(dir), "") << flag;
  }
}

}  // namespace
}  // namespace shct
