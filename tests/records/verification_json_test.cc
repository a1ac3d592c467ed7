// Tests of the verification result JSON (SPEC §5.6): the SPEC's shape, exact round
// trip, layout, and bad input.

#include "records/verification_json.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

namespace shct {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

class VerificationJsonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("shct_verification_json_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string ErrorOf(const std::string& text) {
    StatusOr<VerificationResult> r = ParseVerificationJson(text, "rmse.json");
    return r.ok() ? "" : r.status().message();
  }
  fs::path dir_;
};

TEST_F(VerificationJsonTest, SpecShapeParses) {
  StatusOr<VerificationResult> r = ParseVerificationJson(
      R"({"frames": 5000, "rmse": {"wdot_norm": 12.5, "a_norm": 310, "w_norm": 0.02,
          "wdot_xyz": [7, 8, 9], "a_xyz": [100, 200, 300.5], "w_xyz": [0.01, 0.02, 0.03]}})",
      "rmse.json");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->frames, 5000u);
  EXPECT_EQ(r->wdot_norm, 12.5);
  EXPECT_EQ(r->a_norm, 310.0);
  EXPECT_EQ(r->w_norm, 0.02);
  EXPECT_EQ(r->wdot_xyz, Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(r->a_xyz, Eigen::Vector3d(100, 200, 300.5));
  EXPECT_EQ(r->w_xyz, Eigen::Vector3d(0.01, 0.02, 0.03));
}

TEST_F(VerificationJsonTest, RoundTripIsExactAndLaidOutAsTheSpec) {
  VerificationResult r;
  r.frames = 12345;
  r.wdot_norm = 1.0 / 3.0;
  r.a_norm = 250.75;
  r.w_norm = 1e-3;
  r.wdot_xyz = Eigen::Vector3d(0.1, 0.2, 0.3);
  r.a_xyz = Eigen::Vector3d(100, 0, 2e5);
  r.w_xyz = Eigen::Vector3d(1.0 / 7.0, 0, 5e-324);  // down to the smallest subnormal
  const std::string path = Path("rmse.json");
  ASSERT_TRUE(WriteVerificationJson(path, r).ok());
  StatusOr<VerificationResult> back = ReadVerificationJson(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  // Exact: doubles are written in shortest round-trip form.
  EXPECT_EQ(back->frames, 12345u);
  EXPECT_EQ(back->wdot_norm, 1.0 / 3.0);
  EXPECT_EQ(back->a_norm, 250.75);
  EXPECT_EQ(back->w_norm, 1e-3);
  EXPECT_EQ(back->wdot_xyz, r.wdot_xyz);
  EXPECT_EQ(back->a_xyz, r.a_xyz);
  EXPECT_EQ(back->w_xyz, r.w_xyz);

  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(text,
            "{\n"
            "  \"frames\": 12345,\n"
            "  \"rmse\": {\n"
            "    \"wdot_norm\": 0.3333333333333333,\n"
            "    \"a_norm\": 250.75,\n"
            "    \"w_norm\": 0.001,\n"
            "    \"wdot_xyz\": [0.1, 0.2, 0.3],\n"
            "    \"a_xyz\": [100.0, 0.0, 200000.0],\n"
            "    \"w_xyz\": [0.14285714285714285, 0.0, 5e-324]\n"
            "  }\n"
            "}\n");
}

TEST_F(VerificationJsonTest, MissingKey) {
  EXPECT_EQ(ErrorOf(R"({"frames": 3, "rmse": {"wdot_norm": 1, "a_norm": 2,
      "wdot_xyz": [0, 0, 0], "a_xyz": [0, 0, 0], "w_xyz": [0, 0, 0]}})"),
            "rmse.json: rmse: missing required key \"w_norm\"");
}

TEST_F(VerificationJsonTest, NegativeFrameCount) {
  EXPECT_EQ(
      ErrorOf(R"({"frames": -3, "rmse": {}})"),
      "rmse.json: frames: expected a frame count (integer >= 0), got the number -3");
}

TEST_F(VerificationJsonTest, StringWhereANumberIsExpected) {
  EXPECT_EQ(ErrorOf(R"({"frames": 3, "rmse": {"wdot_norm": "big"}})"),
            "rmse.json: rmse.wdot_norm: expected a number, got the string \"big\"");
}

TEST_F(VerificationJsonTest, MalformedJsonGivesLineAndColumn) {
  // The lexer stops at the first byte that cannot continue `tru`: the '}' at column 19.
  EXPECT_EQ(ErrorOf("{\"frames\": 3,\n \"rmse\": {\"a\": tru}}"),
            "rmse.json:2:19: malformed JSON: syntax error while parsing value - invalid "
            "literal; last read: '\"a\": tru}'");
}

TEST_F(VerificationJsonTest, FailedWriteLeavesNoFile) {
  const fs::path target = dir_ / "no_folder" / "rmse.json";
  EXPECT_FALSE(WriteVerificationJson(target.string(), VerificationResult()).ok());
  EXPECT_FALSE(fs::exists(target.parent_path()));
}

TEST_F(VerificationJsonTest, NonFiniteResultIsNotWritten) {
  VerificationResult r;
  r.a_xyz.y() = std::numeric_limits<double>::infinity();
  const Status s = WriteVerificationJson(Path("rmse.json"), r);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("rmse.a_xyz[1]: expected a finite number"));
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace shct
