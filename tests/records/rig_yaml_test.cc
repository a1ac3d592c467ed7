// Tests of the rig description YAML (SPEC §4.2, §5.3): the SPEC's example, defaults,
// round trips, and one test per kind of bad input (file:line:col and the gist).

#include "records/rig_yaml.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace shct {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

class RigYamlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("shct_rig_yaml_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string ErrorOf(const std::string& text) {
    StatusOr<RigDescription> r = ParseRigYaml(text, "rig.yaml");
    return r.ok() ? "" : r.status().message();
  }
  // A valid rig with one joint whose line 2 is `joint` (for the joint error tests).
  static std::string OneJoint(const std::string& joint) {
    return "joints:\n" + joint +
           "\nmount:\n  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
           "  origin_mm: [0, 0, 0]\n";
  }
  static std::string WithRotation(const std::string& rotation) {
    return "joints: []\nmount:\n  rotation: " + rotation + "\n  origin_mm: [0, 0, 0]\n";
  }

  fs::path dir_;
};

TEST_F(RigYamlTest, SpecExampleParses) {
  const std::string text =
      "gravity_mm_s2: 9810\n"
      "joints:                       # empty for SO\n"
      "  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1, zero_deg: 0}\n"
      "  - {axis: [0, 0, 1], point_mm: [0, 0, -600], encoder: enc_2, zero_deg: 0}\n"
      "mount:                        # helmet frame in the last link\n"
      "  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
      "  origin_mm: [80, 0, -700]\n";
  StatusOr<RigDescription> r = ParseRigYaml(text, "dp.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->path, "dp.yaml");
  EXPECT_EQ(r->gravity_mm_s2, 9810.0);
  ASSERT_EQ(r->joints.size(), 2u);
  EXPECT_EQ(r->joints[0].axis, Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(r->joints[0].point_mm, Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(r->joints[0].encoder, "enc_1");
  EXPECT_EQ(r->joints[0].zero_deg, 0.0);
  EXPECT_EQ(r->joints[1].axis, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(r->joints[1].point_mm, Eigen::Vector3d(0, 0, -600));
  EXPECT_EQ(r->joints[1].encoder, "enc_2");
  EXPECT_EQ(r->mount.rotation, Eigen::Matrix3d::Identity());
  EXPECT_EQ(r->mount.origin_mm, Eigen::Vector3d(80, 0, -700));
}

TEST_F(RigYamlTest, DefaultsAndEmptyChainForSo) {
  StatusOr<RigDescription> r = ParseRigYaml(
      "joints: []\nmount: {rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], origin_mm: [1, "
      "2, 3]}\nowner: lab 2\n",
      "so.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->gravity_mm_s2, 9810.0);  // SPEC §2 default
  EXPECT_TRUE(r->joints.empty());
  EXPECT_EQ(r->mount.origin_mm, Eigen::Vector3d(1, 2, 3));
}

TEST_F(RigYamlTest, ZeroDegDefaultsToZeroAndNumbersTakeAnyDecimalForm) {
  StatusOr<RigDescription> r = ParseRigYaml(
      OneJoint("  - {axis: [0, -1, 0], point_mm: [+1.5, -2e2, 3.25E1], encoder: enc_3}"),
      "rig.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->joints.size(), 1u);
  EXPECT_EQ(r->joints[0].zero_deg, 0.0);
  EXPECT_EQ(r->joints[0].point_mm, Eigen::Vector3d(1.5, -200, 32.5));
  EXPECT_EQ(r->joints[0].axis, Eigen::Vector3d(0, -1, 0));
}

TEST_F(RigYamlTest, AxisWithinToleranceIsAcceptedAndNormalised) {
  // |axis| = 1 + 5e-7 is inside the 1e-6 tolerance; after normalising, 1 exactly
  // (sqrt(x * x) == x and x / x == 1 are exact in IEEE arithmetic).
  StatusOr<RigDescription> r = ParseRigYaml(
      OneJoint("  - {axis: [1.0000005, 0, 0], point_mm: [0, 0, 0], encoder: enc_1}"),
      "rig.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->joints[0].axis, Eigen::Vector3d(1, 0, 0));
}

TEST_F(RigYamlTest, RoundTrip) {
  RigDescription rig;
  rig.gravity_mm_s2 = 9806.65;
  RevoluteJoint j1;
  j1.axis = Eigen::Vector3d(0, 0, -1);
  j1.point_mm = Eigen::Vector3d(0.1, -12.25, 1e-3);
  j1.encoder = "enc_1";
  j1.zero_deg = -3.7;
  RevoluteJoint j2;
  j2.axis = Eigen::Vector3d(0, 1, 0);
  j2.point_mm = Eigen::Vector3d(0, 0, -600.5);
  j2.encoder = "enc_2";
  j2.zero_deg = 1.0 / 3.0;  // needs all 17 digits to round-trip
  rig.joints = {j1, j2};
  rig.mount.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // 90° about z
  rig.mount.origin_mm = Eigen::Vector3d(80, 0.2, -700);
  const std::string path = (dir_ / "dp.yaml").string();
  ASSERT_TRUE(WriteRigYaml(path, rig).ok());

  StatusOr<RigDescription> back = ReadRigYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->path, path);
  // Exact equality: numbers are written in shortest round-trip form.
  EXPECT_EQ(back->gravity_mm_s2, 9806.65);
  ASSERT_EQ(back->joints.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(back->joints[k].axis, rig.joints[k].axis);
    EXPECT_EQ(back->joints[k].point_mm, rig.joints[k].point_mm);
    EXPECT_EQ(back->joints[k].encoder, rig.joints[k].encoder);
    EXPECT_EQ(back->joints[k].zero_deg, rig.joints[k].zero_deg);
  }
  EXPECT_EQ(back->mount.rotation, rig.mount.rotation);
  EXPECT_EQ(back->mount.origin_mm, rig.mount.origin_mm);

  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_THAT(text, HasSubstr("  - {axis: [0, 0, -1], point_mm: [0.1, -12.25, 0.001], "
                              "encoder: enc_1, zero_deg: -3.7}\n"));
  EXPECT_THAT(text, HasSubstr("  rotation: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]\n"));
}

TEST_F(RigYamlTest, RoundTripOfSoRig) {
  RigDescription rig;
  const std::string path = (dir_ / "so.yaml").string();
  ASSERT_TRUE(WriteRigYaml(path, rig).ok());
  StatusOr<RigDescription> back = ReadRigYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(back->joints.empty());
  EXPECT_EQ(back->mount.rotation, Eigen::Matrix3d::Identity());
}

TEST_F(RigYamlTest, NonUnitAxis) {
  // "  - {axis: " is 11 characters: the list starts at column 12.
  const std::string e =
      ErrorOf(OneJoint("  - {axis: [1, 1, 0], point_mm: [0, 0, 0], encoder: enc_1}"));
  EXPECT_THAT(e, StartsWith("rig.yaml:2:12: joints[0].axis: expected a unit vector"));
  EXPECT_THAT(e, HasSubstr("within 1e-6"));
  EXPECT_THAT(e, HasSubstr("|axis| = 1.414"));
}

TEST_F(RigYamlTest, AxisJustOutsideTolerance) {
  EXPECT_THAT(ErrorOf(OneJoint(
                  "  - {axis: [1.000002, 0, 0], point_mm: [0, 0, 0], encoder: enc_1}")),
              StartsWith("rig.yaml:2:12: joints[0].axis: expected a unit vector"));
}

TEST_F(RigYamlTest, ZeroAxis) {
  EXPECT_EQ(
      ErrorOf(OneJoint("  - {axis: [0, 0, 0], point_mm: [0, 0, 0], encoder: enc_1}")),
      "rig.yaml:2:12: joints[0].axis: expected a unit vector, got zero");
}

TEST_F(RigYamlTest, AxisWithTwoNumbers) {
  EXPECT_EQ(
      ErrorOf(OneJoint("  - {axis: [1, 0], point_mm: [0, 0, 0], encoder: enc_1}")),
      "rig.yaml:2:12: joints[0].axis: expected 3 numbers [x, y, z], got a list of 2");
}

TEST_F(RigYamlTest, NonOrthonormalMountRotation) {
  const std::string e = ErrorOf(WithRotation("[[1, 0, 0], [0, 1, 0.01], [0, 0, 1]]"));
  EXPECT_THAT(e, StartsWith("rig.yaml:3:13: mount.rotation: expected a rotation matrix "
                            "(orthonormal within 1e-6)"));
}

TEST_F(RigYamlTest, ReflectionIsNotARotation) {
  const std::string e = ErrorOf(WithRotation("[[1, 0, 0], [0, 1, 0], [0, 0, -1]]"));
  EXPECT_THAT(e, StartsWith("rig.yaml:3:13: mount.rotation: expected a rotation matrix "
                            "(det +1), got det = -1"));
  EXPECT_THAT(e, HasSubstr("reflection"));
}

TEST_F(RigYamlTest, RotationWithTwoRows) {
  EXPECT_THAT(ErrorOf(WithRotation("[[1, 0, 0], [0, 1, 0]]")),
              StartsWith("rig.yaml:3:13: mount.rotation: expected 3 rows of 3 numbers"));
}

TEST_F(RigYamlTest, StringWhereANumberIsExpected) {
  // "  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1, zero_deg: " is 69 long.
  EXPECT_EQ(ErrorOf(OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1, "
                             "zero_deg: ten}")),
            "rig.yaml:2:70: joints[0].zero_deg: expected a number, got 'ten'");
}

TEST_F(RigYamlTest, QuotedNumberIsAString) {
  EXPECT_EQ(
      ErrorOf("gravity_mm_s2: \"9810\"\njoints: []\n"),
      "rig.yaml:1:16: gravity_mm_s2: expected a number, got the quoted string '9810'");
}

TEST_F(RigYamlTest, InfinityIsRefused) {
  EXPECT_THAT(ErrorOf("gravity_mm_s2: 1e999\njoints: []\n"),
              StartsWith("rig.yaml:1:16: gravity_mm_s2: expected a finite number"));
}

TEST_F(RigYamlTest, NonPositiveGravity) {
  EXPECT_THAT(ErrorOf("gravity_mm_s2: -9810\njoints: []\n"),
              StartsWith("rig.yaml:1:16: gravity_mm_s2: expected a positive magnitude"));
}

TEST_F(RigYamlTest, MissingEncoder) {
  EXPECT_EQ(ErrorOf(OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0]}")),
            "rig.yaml:2:5: joints[0]: missing required key 'encoder'");
}

TEST_F(RigYamlTest, MissingMount) {
  EXPECT_EQ(ErrorOf("joints: []\n"), "rig.yaml:1:1: missing required key 'mount'");
}

TEST_F(RigYamlTest, MissingValue) {
  // A key with nothing after it: the message points at the key.
  EXPECT_EQ(ErrorOf("joints: []\nmount:\n  rotation:\n  origin_mm: [0, 0, 0]\n"),
            "rig.yaml:3:3: mount.rotation: expected 3 rows of 3 numbers, got nothing");
}

TEST_F(RigYamlTest, EncoderMustBeAnEncoderColumn) {
  EXPECT_EQ(
      ErrorOf(OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: acc_1}")),
      "rig.yaml:2:53: joints[0].encoder: expected an encoder column name enc_<N>, got "
      "'acc_1'");
}

TEST_F(RigYamlTest, DuplicateEncoder) {
  EXPECT_EQ(ErrorOf("joints:\n"
                    "  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1}\n"
                    "  - {axis: [0, 0, 1], point_mm: [0, 0, 0], encoder: enc_1}\n"
                    "mount: {rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], origin_mm: "
                    "[0, 0, 0]}\n"),
            "rig.yaml:3:53: joints[1].encoder: encoder 'enc_1' already used by the joint "
            "at line 2");
}

TEST_F(RigYamlTest, MalformedYaml) {
  const std::string e = ErrorOf("joints: [\n  - {axis: [1, 0, 0]\n");
  EXPECT_THAT(e, StartsWith("rig.yaml:"));
  EXPECT_THAT(e, HasSubstr(": malformed YAML: "));
  // The location is a real line:col, not the bare file name.
  EXPECT_THAT(e, ::testing::MatchesRegex("rig\\.yaml:[0-9]+:[0-9]+: malformed YAML: .*"));
}

TEST_F(RigYamlTest, FailedWriteLeavesNoFile) {
  const fs::path target = dir_ / "missing" / "rig.yaml";
  const Status s = WriteRigYaml(target.string(), RigDescription());
  EXPECT_FALSE(s.ok());
  EXPECT_FALSE(fs::exists(target.parent_path()));
}

TEST_F(RigYamlTest, InvalidRigIsNotWritten) {
  RigDescription rig;
  RevoluteJoint j;
  j.axis = Eigen::Vector3d(1, 1, 0);  // not unit
  j.encoder = "enc_1";
  rig.joints = {j};
  const Status s = WriteRigYaml((dir_ / "rig.yaml").string(), rig);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("expected a unit vector"));
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace shct

namespace shct {
namespace {

// Issue 18: the optional 1-σ of the description.
TEST_F(RigYamlTest, UncertaintiesDefaultToExactAndRoundTrip) {
  StatusOr<RigDescription> plain = ParseRigYaml(
      OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1}"), "rig.yaml");
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_EQ(plain->gravity_std_mm_s2, 0.0);
  EXPECT_EQ(plain->joints[0].axis_std_deg, 0.0);
  EXPECT_EQ(plain->joints[0].point_std_mm, 0.0);
  EXPECT_EQ(plain->joints[0].zero_std_deg, 0.0);
  EXPECT_FALSE(plain->joints[0].resolution_deg.has_value());
  EXPECT_EQ(plain->mount.rotation_std_deg, 0.0);
  EXPECT_EQ(plain->mount.origin_std_mm, 0.0);

  StatusOr<RigDescription> r = ParseRigYaml(
      "gravity_std_mm_s2: 0.5\n"
      "joints:\n"
      "  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1, axis_std_deg: 0.01,\n"
      "     point_std_mm: 0.2, zero_std_deg: 0.02, resolution_deg: 0.005}\n"
      "mount:\n  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n  origin_mm: [0, 0, 0]\n"
      "  rotation_std_deg: 0.03\n  origin_std_mm: 0.4\n",
      "rig.yaml");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->gravity_std_mm_s2, 0.5);
  EXPECT_EQ(r->joints[0].axis_std_deg, 0.01);
  EXPECT_EQ(r->joints[0].point_std_mm, 0.2);
  EXPECT_EQ(r->joints[0].zero_std_deg, 0.02);
  ASSERT_TRUE(r->joints[0].resolution_deg.has_value());
  EXPECT_EQ(*r->joints[0].resolution_deg, 0.005);
  EXPECT_EQ(r->mount.rotation_std_deg, 0.03);
  EXPECT_EQ(r->mount.origin_std_mm, 0.4);

  const std::string path = (dir_ / "rig.yaml").string();
  ASSERT_TRUE(WriteRigYaml(path, *r).ok());
  StatusOr<RigDescription> back = ReadRigYaml(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->gravity_std_mm_s2, 0.5);
  EXPECT_EQ(back->joints[0].zero_std_deg, 0.02);
  EXPECT_EQ(*back->joints[0].resolution_deg, 0.005);
  EXPECT_EQ(back->mount.origin_std_mm, 0.4);
  // A rig without them is written without them (old readers see the old file).
  const std::string plain_path = (dir_ / "plain.yaml").string();
  ASSERT_TRUE(WriteRigYaml(plain_path, *plain).ok());
  std::ifstream in(plain_path);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_THAT(text, ::testing::Not(HasSubstr("_std")));
  EXPECT_THAT(text, ::testing::Not(HasSubstr("resolution")));
}

TEST_F(RigYamlTest, NegativeOrNonFiniteUncertaintiesAreRefusedNamingTheLine) {
  // "  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: enc_1, axis_std_deg: " is
  // 73 characters: the value is at column 74.
  EXPECT_THAT(ErrorOf(OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: "
                               "enc_1, axis_std_deg: -0.1}")),
              StartsWith("rig.yaml:2:74: joints[0].axis_std_deg: expected a 1-sigma >= 0 "
                         "(deg), got -0.1"));
  EXPECT_THAT(
      ErrorOf(OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: "
                       "enc_1, point_std_mm: .nan}")),
      StartsWith("rig.yaml:2:74: joints[0].point_std_mm: expected a number, got '.nan'"));
  EXPECT_THAT(ErrorOf(OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: "
                               "enc_1, zero_std_deg: -1}")),
              StartsWith("rig.yaml:2:74: joints[0].zero_std_deg: expected a 1-sigma"));
  EXPECT_THAT(ErrorOf(OneJoint("  - {axis: [1, 0, 0], point_mm: [0, 0, 0], encoder: "
                               "enc_1, resolution_deg: 0}")),
              StartsWith("rig.yaml:2:76: joints[0].resolution_deg: expected a value > 0 "
                         "(deg per count), got 0"));
  EXPECT_THAT(ErrorOf("gravity_std_mm_s2: -2\njoints: []\n"),
              StartsWith("rig.yaml:1:20: gravity_std_mm_s2: expected a 1-sigma >= 0"));
  EXPECT_THAT(ErrorOf("joints: []\nmount:\n  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, "
                      "1]]\n  origin_mm: [0, 0, 0]\n  rotation_std_deg: -0.01\n"),
              StartsWith("rig.yaml:5:21: mount.rotation_std_deg: expected a 1-sigma"));
  EXPECT_THAT(
      ErrorOf("joints: []\nmount:\n  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, "
              "1]]\n  origin_mm: [0, 0, 0]\n  origin_std_mm: .inf\n"),
      StartsWith("rig.yaml:5:18: mount.origin_std_mm: expected a number, got '.inf'"));
}

}  // namespace
}  // namespace shct
