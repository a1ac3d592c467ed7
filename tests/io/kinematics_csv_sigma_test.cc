// The optional σ columns of `kinematics --sigma` (io/kinematics_csv.h).

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"

namespace shct {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string TestPath() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "shct_" + info->test_suite_name() + "_" + info->name() +
         ".csv";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

KinematicsSample Sample(double t) {
  KinematicsSample s;
  s.t = t;
  s.wdot = {1.5, -2.25, 3};
  s.a = {100, 200, 9810};
  s.w = {0.5, 0.25, -0.125};
  return s;
}

TEST(KinematicsCsvSigmaTest, WritesAfterSaturatedAndReadsBack) {
  const std::string path = TestPath();
  KinematicsCsvWriter w;
  ASSERT_TRUE(w.Open(path, KinematicsNumberFormat::kFixed, true, true).ok());
  const double sigma[9] = {1.0929, 1.0446,    0.8423,    144.419,  157.484,
                           80.485, 0.0038729, 0.0040415, 0.0039623};
  w.Append(Sample(0.0), 0, sigma);
  w.Append(Sample(0.001), 2, sigma);
  ASSERT_TRUE(w.Commit().ok());
  const std::string text = Slurp(path);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,saturated,sigma_wdot_x,"
            "sigma_wdot_y,sigma_wdot_z,sigma_a_x,sigma_a_y,sigma_a_z,sigma_w_x,sigma_w_y,"
            "sigma_w_z");
  // Fixed decimals as the values' own: ω̇ 1e-4, a 1e-3, ω 1e-7.
  EXPECT_NE(text.find(",2,1.0929,1.0446,0.8423,144.419,157.484,80.485,0.0038729,"
                      "0.0040415,0.0039623\n"),
            std::string::npos)
      << text;
  std::vector<int> saturated;
  KinematicsSeries back;
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(path, kInf, &saturated, &back);
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(back.size(), 2u);
  for (int i = 0; i < 9; ++i)
    EXPECT_DOUBLE_EQ(KinematicsComponent(back[1], i), sigma[i]) << i;
  EXPECT_EQ(saturated, (std::vector<int>{0, 2}));
  std::remove(path.c_str());
}

TEST(KinematicsCsvSigmaTest, FilesWithoutSigmaStillRead) {
  const std::string path = TestPath();
  std::ofstream(path) << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n"
                         "0,0,0,0,0,0,9810,0,0,0\n0.001,0,0,0,0,0,9810,0,0,0\n";
  KinematicsSeries sigma(3);
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(path, kInf, nullptr, &sigma);
  ASSERT_TRUE(k.ok()) << k.status().message();
  EXPECT_EQ(k->size(), 2u);
  EXPECT_TRUE(sigma.empty());
  std::remove(path.c_str());
}

TEST(KinematicsCsvSigmaTest, RefusesSomeSigmaColumnsOrNegativeValues) {
  const std::string path = TestPath();
  std::ofstream(path) << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,sigma_wdot_x\n"
                         "0,0,0,0,0,0,9810,0,0,0,1\n0.001,0,0,0,0,0,9810,0,0,0,1\n";
  KinematicsSeries sigma;
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(path, kInf, nullptr, &sigma);
  ASSERT_FALSE(k.ok());
  EXPECT_EQ(k.status().message(),
            path +
                ": has sigma_wdot_x but not sigma_wdot_y, sigma_wdot_z, sigma_a_x, "
                "sigma_a_y, sigma_a_z, sigma_w_x, sigma_w_y, sigma_w_z (the per-frame "
                "sigma columns come all nine or none)");
  // Without asking for σ the extra column is ignored (SPEC §5: extend, never break).
  EXPECT_TRUE(ReadKinematicsCsv(path).ok());

  std::ofstream(path) << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,sigma_wdot_x,"
                         "sigma_wdot_y,sigma_wdot_z,sigma_a_x,sigma_a_y,sigma_a_z,"
                         "sigma_w_x,sigma_w_y,sigma_w_z\n"
                         "0,0,0,0,0,0,9810,0,0,0,1,1,1,1,1,1,1,1,1\n"
                         "0.001,0,0,0,0,0,9810,0,0,0,1,1,1,1,-2,1,1,1,1\n";
  k = ReadKinematicsCsv(path, kInf, nullptr, &sigma);
  ASSERT_FALSE(k.ok());
  EXPECT_EQ(
      k.status().message(),
      path + ": frame 1: sigma_a_y = -2, expected a standard deviation (finite, >= 0)");
  std::remove(path.c_str());
}

TEST(KinematicsCsvSigmaTest, WriterRefusesANegativeSigma) {
  const std::string path = TestPath();
  KinematicsCsvWriter w;
  ASSERT_TRUE(w.Open(path, KinematicsNumberFormat::kRoundTrip, false, true).ok());
  const double good[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  const double bad[9] = {1, 1, 1, 1, 1, 1, 1, -1, 1};
  w.Append(Sample(0.0), 0, good);
  w.Append(Sample(0.001), 0, bad);
  const Status s = w.Commit();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), path + ": not written: frame 1 has sigma_w_y = -1");
  EXPECT_FALSE(std::ifstream(path).good());
}

// The split columns (issue 18): after the nine σ, the calibration part, the noise part
// and the calibration part's correlations; the σ file's comments before the header.
TEST(KinematicsCsvSigmaTest, SplitColumnsAndCommentsRoundTrip) {
  const std::string path = TestPath();
  KinematicsCsvWriter w;
  ASSERT_TRUE(w.Open(path, KinematicsNumberFormat::kFixed, true, true, true,
                     {"kinematics: a warning", "two\nlines"})
                  .ok());
  const double sigma[9] = {5, 5, 5, 5, 5, 5, 5, 5, 5};
  double split[27];
  for (int i = 0; i < 18; ++i) split[i] = i < 9 ? 3.0 + 0.25 * i : 4.0;
  for (int i = 18; i < 27; ++i) split[i] = -0.5 + 0.125 * (i - 18);
  w.Append(Sample(0.0), 1, sigma, split);
  w.Append(Sample(0.001), 0, sigma, split);
  ASSERT_TRUE(w.Commit().ok());
  const std::string text = Slurp(path);
  EXPECT_EQ(text.rfind("# kinematics: a warning\n# two lines\nt,wdot_x,", 0), 0u) << text;
  const size_t h = text.find("t,wdot_x,");
  const std::string header = text.substr(h, text.find('\n', h) - h);
  EXPECT_NE(header.find(",sigma_w_z,sigma_cal_wdot_x,"), std::string::npos) << header;
  EXPECT_NE(header.find(",sigma_cal_w_z,sigma_noise_wdot_x,"), std::string::npos);
  EXPECT_NE(header.find(",sigma_noise_w_z,corr_cal_wdot_xy,corr_cal_wdot_xz,"
                        "corr_cal_wdot_yz,corr_cal_a_xy,"),
            std::string::npos);
  EXPECT_EQ(header.substr(header.size() - 14), ",corr_cal_w_yz");

  KinematicsSeries back;
  KinematicsSigmaSplit parts;
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(path, kInf, nullptr, &back, &parts);
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(parts.calibration.size(), 2u);
  ASSERT_EQ(parts.noise.size(), 2u);
  ASSERT_EQ(parts.correlation.size(), 2u);
  for (int i = 0; i < 9; ++i) {
    EXPECT_DOUBLE_EQ(KinematicsComponent(parts.calibration[1], i), split[i]) << i;
    EXPECT_DOUBLE_EQ(KinematicsComponent(parts.noise[1], i), split[9 + i]) << i;
    EXPECT_DOUBLE_EQ(KinematicsComponent(parts.correlation[1], i), split[18 + i]) << i;
  }
  StatusOr<std::vector<std::string>> comments = ReadKinematicsCsvComments(path);
  ASSERT_TRUE(comments.ok());
  EXPECT_EQ(*comments, (std::vector<std::string>{"kinematics: a warning", "two lines"}));
  // Readers that do not ask for the split (verify, report) read the file as before.
  EXPECT_TRUE(ReadKinematicsCsv(path).ok());
  // A file without the split leaves it empty.
  std::ofstream(path) << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n"
                         "0,0,0,0,0,0,9810,0,0,0\n0.001,0,0,0,0,0,9810,0,0,0\n";
  ASSERT_TRUE(ReadKinematicsCsv(path, kInf, nullptr, nullptr, &parts).ok());
  EXPECT_TRUE(parts.empty());
  ASSERT_TRUE(ReadKinematicsCsvComments(path).ok());
  EXPECT_TRUE(ReadKinematicsCsvComments(path)->empty());
  std::remove(path.c_str());
}

TEST(KinematicsCsvSigmaTest, RefusesSomeSplitColumnsOrBadValues) {
  const std::string path = TestPath();
  std::ofstream(path) << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z,sigma_cal_a_x\n"
                         "0,0,0,0,0,0,9810,0,0,0,1\n0.001,0,0,0,0,0,9810,0,0,0,1\n";
  KinematicsSigmaSplit parts;
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(path, kInf, nullptr, nullptr, &parts);
  ASSERT_FALSE(k.ok());
  EXPECT_EQ(k.status().message().rfind(path + ": has sigma_cal_a_x but not "
                                              "sigma_cal_wdot_x, sigma_cal_wdot_y",
                                       0),
            0u)
      << k.status().message();
  EXPECT_NE(k.status().message().find("(the sigma_cal_*, sigma_noise_*, corr_cal_* "
                                      "columns come all 27 or none)"),
            std::string::npos);
  // A correlation outside [−1, 1] (written by hand: the writer refuses it too).
  {
    std::ofstream out(path);
    out << "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z";
    for (const char* c : kKinematicsSigmaSplitColumns) out << "," << c;
    out << "\n";
    for (int f = 0; f < 2; ++f) {
      out << f * 0.001 << ",0,0,0,0,0,9810,0,0,0";
      for (int i = 0; i < 27; ++i) out << "," << (f == 1 && i == 22 ? "1.5" : "0.5");
      out << "\n";
    }
  }
  k = ReadKinematicsCsv(path, kInf, nullptr, nullptr, &parts);
  ASSERT_FALSE(k.ok());
  EXPECT_EQ(k.status().message(),
            path +
                ": frame 1: corr_cal_a_xz = 1.5, expected a correlation coefficient "
                "(in [-1, 1])");
  KinematicsCsvWriter w;
  ASSERT_TRUE(w.Open(path, KinematicsNumberFormat::kRoundTrip, false, true, true).ok());
  const double sigma[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  double split[27];
  for (double& v : split) v = 0.5;
  w.Append(Sample(0.0), 0, sigma, split);
  split[19] = -1.25;
  w.Append(Sample(0.001), 0, sigma, split);
  const Status s = w.Commit();
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), path + ": not written: frame 1 has corr_cal_wdot_xz = -1.25");
  std::remove(path.c_str());
}

}  // namespace
}  // namespace shct
