// Tests of the kinematics CSV (SPEC §5.5, io/kinematics_csv.h).

#include "io/kinematics_csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>

namespace shct {
namespace {

using ::testing::HasSubstr;

std::string TestPath() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "shct_" + info->test_suite_name() + "_" + info->name() +
         ".csv";
}

std::string WriteTemp(const std::string& content) {
  const std::string path = TestPath();
  std::ofstream(path, std::ios::binary | std::ios::trunc) << content;
  return path;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

KinematicsSeries RandomSeries(size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> wdot(0, 500), a(0, 2e4), w(0, 10);
  KinematicsSeries s(n);
  for (size_t k = 0; k < n; ++k) {
    s[k].t = 0.25 + k * 1e-4;  // not exact in binary, on purpose
    s[k].wdot = {wdot(rng), wdot(rng), wdot(rng)};
    s[k].a = {a(rng), a(rng), a(rng)};
    s[k].w = {w(rng), w(rng), w(rng)};
  }
  return s;
}

void ExpectSameSeries(const KinematicsSeries& a, const KinematicsSeries& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    // Shortest round-trip formatting: every double comes back bit for bit.
    ASSERT_EQ(a[k].t, b[k].t) << k;
    ASSERT_EQ(a[k].wdot, b[k].wdot) << k;
    ASSERT_EQ(a[k].a, b[k].a) << k;
    ASSERT_EQ(a[k].w, b[k].w) << k;
  }
}

TEST(KinematicsCsvTest, HeaderIsTheSpecColumnsInOrder) {
  KinematicsSeries s(2);
  s[0].t = 0;
  s[1].t = 0.5;
  s[1].wdot = {1, 2, 3};
  s[1].a = {-4, 5.5, 6};
  s[1].w = {7, 8, 0.125};
  const std::string path = TestPath();
  ASSERT_TRUE(WriteKinematicsCsv(path, s).ok());
  EXPECT_EQ(Slurp(path),
            "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n"
            "0,0,0,0,0,0,0,0,0,0\n"
            "0.5,1,2,3,-4,5.5,6,7,8,0.125\n");
}

TEST(KinematicsCsvTest, RoundTripIsBitExact) {
  const KinematicsSeries s = RandomSeries(200000, 3);  // > 1 MiB: several flushes, chunks
  const std::string path = TestPath();
  ASSERT_TRUE(WriteKinematicsCsv(path, s).ok());
  StatusOr<KinematicsSeries> back = ReadKinematicsCsv(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ExpectSameSeries(*back, s);
}

TEST(KinematicsCsvTest, FixedFormatWritesTheStatedDecimals) {
  KinematicsSeries s(2);
  s[0].t = 0.001;
  s[0].wdot = {-1.2345678, 0.00004, 30};    // 1e-4 rad/s²: rounds to −1.2346, 0
  s[0].a = {-12345.6789012, 9810, 0.5};     // 1e-3 mm/s²
  s[0].w = {1.25e-5, -3.00000000004, 2.5};  // 1e-7 rad/s
  s[1].t = 0.002;
  const std::string path = TestPath();
  KinematicsCsvWriter writer;
  ASSERT_TRUE(writer.Open(path, KinematicsNumberFormat::kFixed).ok());
  for (const auto& x : s) writer.Append(x);
  ASSERT_TRUE(writer.Commit().ok());
  EXPECT_EQ(Slurp(path),
            "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n"
            "0.001,-1.2346,0,30,-12345.679,9810,0.5,0.0000125,-3,2.5\n"
            "0.002,0,0,0,0,0,0,0,0,0\n");
}

TEST(KinematicsCsvTest, FixedFormatReadsBackWithinHalfTheLastDecimal) {
  const KinematicsSeries s = RandomSeries(20000, 5);
  const std::string path = TestPath();
  KinematicsCsvWriter writer;
  ASSERT_TRUE(writer.Open(path, KinematicsNumberFormat::kFixed).ok());
  for (const auto& x : s) writer.Append(x);
  ASSERT_TRUE(writer.Commit().ok());
  StatusOr<KinematicsSeries> back = ReadKinematicsCsv(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), s.size());
  for (size_t k = 0; k < s.size(); ++k) {
    // Half a unit of the last decimal, plus the double's own rounding of the scaled
    // value.
    EXPECT_NEAR((*back)[k].t, s[k].t, 0.5e-7 + 1e-15);
    EXPECT_LE(((*back)[k].wdot - s[k].wdot).cwiseAbs().maxCoeff(), 0.5e-4 + 1e-10);
    EXPECT_LE(((*back)[k].a - s[k].a).cwiseAbs().maxCoeff(), 0.5e-3 + 1e-9);
    EXPECT_LE(((*back)[k].w - s[k].w).cwiseAbs().maxCoeff(), 0.5e-7 + 1e-14);
  }
}

TEST(KinematicsCsvTest, ColumnsInAnyOrderExtraColumnsAndIrregularSampling) {
  const std::string path = WriteTemp(
      "# from another tool\r\n"
      "w_z,w_y,w_x,a_z,a_y,a_x,wdot_z,wdot_y,wdot_x,t,note\r\n"
      "9,8,7,6,5,4,3,2,1,0,x\r\n"
      "19,18,17,16,15,14,13,12,11,0.1,y\r\n"
      "29,28,27,26,25,24,23,22,21,0.35,z\r\n");
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(path);
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(k->size(), 3u);
  EXPECT_EQ((*k)[2].t, 0.35);
  EXPECT_EQ((*k)[1].wdot, Eigen::Vector3d(11, 12, 13));
  EXPECT_EQ((*k)[1].a, Eigen::Vector3d(14, 15, 16));
  EXPECT_EQ((*k)[1].w, Eigen::Vector3d(17, 18, 19));
}

TEST(KinematicsCsvTest, MissingColumn) {
  const std::string path = WriteTemp("t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y\n");
  EXPECT_EQ(ReadKinematicsCsv(path).status().message(),
            path + ":1:1: missing required column(s) w_z");
}

TEST(KinematicsCsvTest, EmptyFieldIsNotAGap) {
  // wdot_x is named like a marker coordinate but must be finite: field 2, character 3.
  const std::string path = WriteTemp(
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n"
      "0,0,0,0,0,0,0,0,0,0\n"
      "1,,0,0,0,0,0,0,0,0\n");
  EXPECT_EQ(ReadKinematicsCsv(path).status().message(),
            path +
                ":3:3: expected a finite number in column 'wdot_x' (field 2), found an "
                "empty field (only marker coordinates may have gaps)");
}

TEST(KinematicsCsvTest, NonNumericAndTimeChecks) {
  const std::string bad = WriteTemp(
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n"
      "0,0,0,0,0,0,0,0,0,0\n"
      "1,0,0,0,0,0,0,0,0,zero\n");
  EXPECT_EQ(ReadKinematicsCsv(bad).status().message(),
            bad + ":3:19: expected a number in column 'w_z' (field 10), found 'zero'");
  const std::string back = WriteTemp(
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n"
      "0,0,0,0,0,0,0,0,0,0\n"
      "1,0,0,0,0,0,0,0,0,0\n"
      "1,0,0,0,0,0,0,0,0,0\n");
  EXPECT_EQ(ReadKinematicsCsv(back).status().message(),
            back +
                ":4:1: repeated timestamp: t = 1.00 s at frame 2, the same as frame 1; "
                "expected t strictly increasing");
}

TEST(KinematicsCsvTest, MissingFile) {
  const std::string path = TestPath();
  std::remove(path.c_str());
  EXPECT_EQ(ReadKinematicsCsv(path).status().message(),
            path + ": cannot open (No such file or directory)");
}

TEST(KinematicsCsvWriterTest, NothingAppearsBeforeCommit) {
  const std::string path = TestPath();
  std::remove(path.c_str());
  {
    KinematicsCsvWriter writer;
    ASSERT_TRUE(writer.Open(path).ok());
    for (const KinematicsSample& s : RandomSeries(10, 1)) writer.Append(s);
    EXPECT_FALSE(FileExists(path));
    // Destroyed without Commit: the temporary file goes too.
  }
  EXPECT_FALSE(FileExists(path));
  KinematicsCsvWriter writer;
  ASSERT_TRUE(writer.Open(path).ok());
  const KinematicsSeries s = RandomSeries(10, 1);
  for (const KinematicsSample& x : s) writer.Append(x);
  EXPECT_EQ(writer.rows(), 10u);
  ASSERT_TRUE(writer.Commit().ok());
  StatusOr<KinematicsSeries> back = ReadKinematicsCsv(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ExpectSameSeries(*back, s);
}

TEST(KinematicsCsvWriterTest, NonFiniteSampleFailsCommitAndWritesNothing) {
  const std::string path = TestPath();
  std::remove(path.c_str());
  KinematicsSeries s = RandomSeries(5, 2);
  s[3].a.y() = std::numeric_limits<double>::quiet_NaN();
  const Status status = WriteKinematicsCsv(path, s);
  EXPECT_EQ(status.message(), path + ": not written: frame 3 has a_y = nan");
  EXPECT_FALSE(FileExists(path));
}

TEST(KinematicsCsvWriterTest, TimeNotIncreasingFailsCommit) {
  const std::string path = TestPath();
  KinematicsSeries s(3);
  s[0].t = 0;
  s[1].t = 0.5;
  s[2].t = 0.5;
  EXPECT_EQ(WriteKinematicsCsv(path, s).message(),
            path + ": not written: frame 2 has t = 0.5 s, not after 0.5 s");
  EXPECT_FALSE(FileExists(path));
}

TEST(KinematicsCsvWriterTest, FailsInAMissingFolder) {
  const Status s =
      WriteKinematicsCsv(::testing::TempDir() + "no_such_dir/K.csv", RandomSeries(3, 1));
  EXPECT_THAT(s.message(), HasSubstr("cannot create output file"));
}

// The extra `saturated` column of `kinematics` (io/kinematics_csv.h).
TEST(KinematicsCsvTest, SaturatedColumnIsWrittenAfterTheSpecColumnsAndReadBack) {
  const std::string path = TestPath();
  KinematicsCsvWriter writer;
  ASSERT_TRUE(writer.Open(path, KinematicsNumberFormat::kFixed, true).ok());
  KinematicsSample s;
  writer.Append(s, 0);
  s.t = 0.001;
  s.a = {1.5, 0, 0};
  writer.Append(s, 3);
  ASSERT_TRUE(writer.Commit().ok());
  EXPECT_EQ(Slurp(path),
            "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,saturated\n"
            "0,0,0,0,0,0,0,0,0,0,0\n"
            "0.001,0,0,0,1.5,0,0,0,0,0,3\n");
  std::vector<int> saturated;
  StatusOr<KinematicsSeries> back =
      ReadKinematicsCsv(path, std::numeric_limits<double>::infinity(), &saturated);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->size(), 2u);
  EXPECT_EQ(saturated, (std::vector<int>{0, 3}));
  EXPECT_TRUE(ReadKinematicsCsv(path).ok());  // readers that ignore it (verify, report)
  // An old file (no column): read as before, no counts.
  const std::string old = WriteTemp(
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n0,0,0,0,0,0,0,0,0,0\n"
      "1,0,0,0,0,0,0,0,0,0\n");
  saturated = {7};
  ASSERT_TRUE(
      ReadKinematicsCsv(old, std::numeric_limits<double>::infinity(), &saturated).ok());
  EXPECT_TRUE(saturated.empty());
  // Without the option the writer's output is the SPEC's ten columns (dp-reference).
  ASSERT_TRUE(WriteKinematicsCsv(path, *back).ok());
  EXPECT_EQ(Slurp(path).substr(0, Slurp(path).find('\n')),
            "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z");
  std::remove(path.c_str());
}

TEST(KinematicsCsvTest, SaturatedMustBeACount) {
  const std::string path = WriteTemp(
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,saturated\n"
      "0,0,0,0,0,0,0,0,0,0,0\n1,0,0,0,0,0,0,0,0,0,1.5\n");
  std::vector<int> saturated;
  StatusOr<KinematicsSeries> k =
      ReadKinematicsCsv(path, std::numeric_limits<double>::infinity(), &saturated);
  ASSERT_FALSE(k.ok());
  EXPECT_EQ(k.status().message(),
            path +
                ": frame 1: saturated = 1.5, expected a count of channels (an integer "
                ">= 0)");
  std::remove(path.c_str());
}

TEST(KinematicsCsvTest, SigmaColumnsAreReadWhenAllNineArePresent) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::string header =
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,saturated,sigma_wdot_x,"
      "sigma_wdot_y,sigma_wdot_z,sigma_a_x,sigma_a_y,sigma_a_z,sigma_w_x,sigma_w_y,"
      "sigma_w_z\n";
  const std::string path = WriteTemp(header +
                                     "0,0,0,0,0,0,0,0,0,0,0,1,2,3,40,50,60,0.7,0.8,0.9\n"
                                     "0.5,1,0,0,0,0,0,0,0,0,0,1.5,2,3,4,5,6,7,8,9\n");
  KinematicsSeries sigma;
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(path, kInf, nullptr, &sigma);
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(sigma.size(), 2u);
  EXPECT_EQ(sigma[0].wdot, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(sigma[0].a, Eigen::Vector3d(40, 50, 60));
  EXPECT_EQ(sigma[0].w, Eigen::Vector3d(0.7, 0.8, 0.9));
  EXPECT_EQ(sigma[1].t, 0.5);
  EXPECT_EQ(sigma[1].wdot.x(), 1.5);
  EXPECT_EQ((*k)[1].wdot.x(), 1.0);  // the values are not the σ
  // None: left empty.
  const std::string none = WriteTemp(
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n0,0,0,0,0,0,0,0,0,0\n"
      "1,0,0,0,0,0,0,0,0,0\n");
  sigma.resize(3);
  ASSERT_TRUE(ReadKinematicsCsv(none, kInf, nullptr, &sigma).ok());
  EXPECT_TRUE(sigma.empty());
  // Some but not all: refused, naming them.
  const std::string some = WriteTemp(
      "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,sigma_a_x\n0,0,0,0,0,0,0,0,0,0,1\n"
      "1,0,0,0,0,0,0,0,0,0,1\n");
  k = ReadKinematicsCsv(some, kInf, nullptr, &sigma);
  ASSERT_FALSE(k.ok());
  EXPECT_THAT(k.status().message(), HasSubstr(": has sigma_a_x but not sigma_wdot_x"));
  // A negative σ.
  const std::string negative = WriteTemp(header +
                                         "0,0,0,0,0,0,0,0,0,0,0,1,2,3,4,5,6,7,8,9\n"
                                         "1,0,0,0,0,0,0,0,0,0,0,1,2,3,4,-5,6,7,8,9\n");
  k = ReadKinematicsCsv(negative, kInf, nullptr, &sigma);
  ASSERT_FALSE(k.ok());
  EXPECT_EQ(
      k.status().message(),
      negative +
          ": frame 1: sigma_a_y = -5, expected a standard deviation (finite, >= 0)");
  std::remove(path.c_str());
}

}  // namespace
}  // namespace shct
