#include "records/calibration_mat.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace shct {
namespace {

Calibration TwoClusters() {
  Calibration c;
  c.gravity_mm_s2 = 9806.65;
  for (int i = 0; i < 5; ++i) {
    AccelerometerCalibration a;
    a.channel = "acc_" + std::to_string(i + 3);  // names not 1..N: carried, not assumed
    a.sensitivity = 2.04e-6 + 1e-8 * i;
    a.axis = Eigen::Vector3d(1.0, 0.1 * i, -0.05 * i).normalized();
    a.offset = 2.5 + 0.01 * i;
    a.position_mm = Eigen::Vector3d(100.0 - i, 3.0 * i, 40.0 + 0.5 * i);
    c.accelerometers.push_back(a);
  }
  for (int j = 0; j < 3; ++j) {
    GyroscopeCalibration g;
    g.channel = "gyro_" + std::to_string(j + 1);
    g.sensitivity = 0.076 + 0.001 * j;
    g.axis = Eigen::Vector3d::Unit(j) + Eigen::Vector3d(0.01, -0.02, 0.005);
    g.axis.normalize();
    g.offset = 2.49 + 0.003 * j;
    c.gyroscopes.push_back(g);
  }
  return c;
}

const double* Field(matvar_t* s, const char* name, size_t rows, size_t cols) {
  matvar_t* f = Mat_VarGetStructFieldByName(s, name, 0);
  EXPECT_NE(f, nullptr) << name;
  if (f == nullptr) return nullptr;
  EXPECT_EQ(f->class_type, MAT_C_DOUBLE) << name;
  EXPECT_EQ(f->rank, 2) << name;
  EXPECT_EQ(f->dims[0], rows) << name;
  EXPECT_EQ(f->dims[1], cols) << name;
  return static_cast<const double*>(f->data);
}

TEST(CalibrationMatTest, WritesTheSeedStructsWithEveryField) {
  const Calibration c = TwoClusters();
  const std::string path = ::testing::TempDir() + "/calibration_mat_fields.mat";
  ASSERT_TRUE(WriteCalibrationMat(path, c).ok());
  // Read with libmatio directly, as a MATLAB user's `load` would see it.
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  EXPECT_EQ(Mat_GetVersion(mat), MAT_FT_MAT5);
  matvar_t* a = Mat_VarRead(mat, "A");
  ASSERT_NE(a, nullptr);
  const size_t n = 5;
  const double* S = Field(a, "S", n, 3);
  const double* Svers = Field(a, "Svers", n, 3);
  const double* Smod = Field(a, "Smod", n, 1);
  const double* pacc1 = Field(a, "pacc1", n, 3);
  const double* O = Field(a, "O", n, 1);
  ASSERT_TRUE(S && Svers && Smod && pacc1 && O);
  for (size_t i = 0; i < n; ++i) {
    const AccelerometerCalibration& x = c.accelerometers[i];
    for (int k = 0; k < 3; ++k) {
      // Column-major N×3: element (i, k) at i + N·k. Stored doubles: exact.
      EXPECT_EQ(Svers[i + n * k], x.axis[k]);
      EXPECT_EQ(S[i + n * k], x.sensitivity * x.axis[k]);
      EXPECT_EQ(pacc1[i + n * k], x.position_mm[k]);
    }
    EXPECT_EQ(Smod[i], x.sensitivity);
    EXPECT_EQ(O[i], x.offset);
  }
  matvar_t* names = Mat_VarGetStructFieldByName(a, "channel", 0);
  ASSERT_NE(names, nullptr);
  ASSERT_EQ(names->class_type, MAT_C_CELL);
  matvar_t* first = Mat_VarGetCell(names, 0);
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(std::string(static_cast<const char*>(first->data), first->dims[1]), "acc_3");
  Mat_VarFree(a);
  Mat_Rewind(mat);
  matvar_t* g = Mat_VarRead(mat, "G");
  ASSERT_NE(g, nullptr);
  const double* gS = Field(g, "S", 3, 3);
  const double* gSmod = Field(g, "Smod", 3, 1);
  Field(g, "Svers", 3, 3);
  Field(g, "O", 3, 1);
  EXPECT_EQ(Mat_VarGetStructFieldByName(g, "pacc1", 0), nullptr);
  ASSERT_TRUE(gS && gSmod);
  EXPECT_EQ(gSmod[1], c.gyroscopes[1].sensitivity);
  EXPECT_EQ(gS[1 + 3 * 2], c.gyroscopes[1].sensitivity * c.gyroscopes[1].axis[2]);
  Mat_VarFree(g);
  Mat_Close(mat);
}

TEST(CalibrationMatTest, RoundTripsEveryField) {
  const Calibration c = TwoClusters();
  const std::string path = ::testing::TempDir() + "/calibration_mat_round_trip.mat";
  ASSERT_TRUE(WriteCalibrationMat(path, c).ok());
  StatusOr<Calibration> back = ReadCalibrationMat(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->gravity_mm_s2, c.gravity_mm_s2);
  ASSERT_EQ(back->accelerometers.size(), c.accelerometers.size());
  ASSERT_EQ(back->gyroscopes.size(), c.gyroscopes.size());
  for (size_t i = 0; i < c.accelerometers.size(); ++i) {
    const auto &x = c.accelerometers[i], &y = back->accelerometers[i];
    EXPECT_EQ(y.channel, x.channel);
    EXPECT_EQ(y.sensitivity, x.sensitivity);
    // The reader renormalises a unit axis: one rounding at most.
    EXPECT_LT((y.axis - x.axis).norm(), 1e-15);
    EXPECT_EQ(y.offset, x.offset);
    EXPECT_EQ(y.position_mm, x.position_mm);
  }
  for (size_t j = 0; j < c.gyroscopes.size(); ++j) {
    const auto &x = c.gyroscopes[j], &y = back->gyroscopes[j];
    EXPECT_EQ(y.channel, x.channel);
    EXPECT_EQ(y.sensitivity, x.sensitivity);
    EXPECT_LT((y.axis - x.axis).norm(), 1e-15);
    EXPECT_EQ(y.offset, x.offset);
  }
}

// A file as the original scripts wrote it: A.S, A.Svers, A.Smod, A.pacc1 only.
TEST(CalibrationMatTest, ReadsOriginalScriptsFiles) {
  const std::string path = ::testing::TempDir() + "/calibration_mat_seed.mat";
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  const char* fields[] = {"S", "Svers", "Smod", "pacc1", nullptr};
  size_t one[2] = {1, 1};
  matvar_t* a = Mat_VarCreateStruct2("A", 2, one, fields);
  // Two channels: n = x and n = z, S = 2e-6 and 3e-6 (S given consistently).
  double S[6] = {2e-6, 0, 0, 0, 0, 3e-6}, Svers[6] = {1, 0, 0, 0, 0, 1},
         Smod[2] = {2e-6, 3e-6}, pacc1[6] = {100, 0, 0, 5, 40, -20};  // column-major
  size_t n3[2] = {2, 3}, n1[2] = {2, 1};
  Mat_VarSetStructFieldByName(
      a, "S", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, n3, S, 0));
  Mat_VarSetStructFieldByName(
      a, "Svers", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, n3, Svers, 0));
  Mat_VarSetStructFieldByName(
      a, "Smod", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, n1, Smod, 0));
  Mat_VarSetStructFieldByName(
      a, "pacc1", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, n3, pacc1, 0));
  ASSERT_EQ(Mat_VarWrite(mat, a, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(a);
  Mat_Close(mat);
  StatusOr<Calibration> c = ReadCalibrationMat(path);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->accelerometers.size(), 2u);
  EXPECT_EQ(c->accelerometers[1].channel, "acc_2");
  EXPECT_EQ(c->accelerometers[1].sensitivity, 3e-6);
  EXPECT_EQ(c->accelerometers[1].axis, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(c->accelerometers[1].position_mm, Eigen::Vector3d(0, 5, -20));
  EXPECT_EQ(c->accelerometers[0].offset, 0.0);
  EXPECT_EQ(c->gravity_mm_s2, 9810.0);
  EXPECT_TRUE(c->gyroscopes.empty());
}

TEST(CalibrationMatTest, RefusesBadShapesAndWritesNothingOnError) {
  // pacc1 transposed (3×2 instead of 2×3): refused, naming the field.
  const std::string path = ::testing::TempDir() + "/calibration_mat_bad.mat";
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  const char* fields[] = {"Svers", "Smod", "pacc1", nullptr};
  size_t one[2] = {1, 1};
  matvar_t* a = Mat_VarCreateStruct2("A", 2, one, fields);
  double Svers[6] = {1, 0, 0, 0, 0, 1}, Smod[2] = {2e-6, 3e-6}, pacc1[6] = {0};
  size_t n3[2] = {2, 3}, n1[2] = {2, 1}, t3[2] = {3, 2};
  Mat_VarSetStructFieldByName(
      a, "Svers", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, n3, Svers, 0));
  Mat_VarSetStructFieldByName(
      a, "Smod", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, n1, Smod, 0));
  Mat_VarSetStructFieldByName(
      a, "pacc1", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, t3, pacc1, 0));
  ASSERT_EQ(Mat_VarWrite(mat, a, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(a);
  Mat_Close(mat);
  StatusOr<Calibration> c = ReadCalibrationMat(path);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().message().rfind(path + ": A.pacc1: expected a 2\u00d73", 0), 0u)
      << c.status().message();

  // Not a .mat at all.
  const std::string text = ::testing::TempDir() + "/calibration_mat_text.mat";
  FILE* f = std::fopen(text.c_str(), "w");
  std::fputs("hello\n", f);
  std::fclose(f);
  EXPECT_FALSE(ReadCalibrationMat(text).ok());

  // A calibration that would not read back (zero sensitivity) is not written.
  Calibration bad = TwoClusters();
  bad.accelerometers[2].sensitivity = 0.0;
  const std::string out = ::testing::TempDir() + "/calibration_mat_never.mat";
  std::remove(out.c_str());
  const Status st = WriteCalibrationMat(out, bad);
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(std::fopen(out.c_str(), "r"), nullptr);
  // Into a folder that does not exist: an error naming the file.
  const Status st2 = WriteCalibrationMat("/nonexistent/dir/x.mat", TwoClusters());
  ASSERT_FALSE(st2.ok());
  EXPECT_NE(st2.message().find("/nonexistent/dir/x.mat"), std::string::npos);
}

TEST(CalibrationMatTest, AccelerometerOnlyClusterRoundTrips) {
  Calibration c = TwoClusters();
  c.gyroscopes.clear();
  const std::string path = ::testing::TempDir() + "/calibration_mat_a_only.mat";
  ASSERT_TRUE(WriteCalibrationMat(path, c).ok());
  StatusOr<Calibration> back = ReadCalibrationMat(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->accelerometers.size(), 5u);
  EXPECT_TRUE(back->gyroscopes.empty());
}

// A full disk, honestly without root mounts: in a child, RLIMIT_FSIZE caps every file
// (SIGXFSZ ignored, so writes fail with EFBIG). matio 1.5 reports none of it (its
// fwrite results are unchecked and Mat_Close returned 0 here): the writer must see the
// short file itself. The child sends the message through a pipe.
std::string WriteMatWithFileSizeLimit(const std::string& path, rlim_t bytes) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{bytes, bytes};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    const Status s = WriteCalibrationMat(path, TwoClusters());
    const std::string m = s.ok() ? "written" : s.message();
    if (::write(fds[1], m.data(), m.size()) < 0) ::_exit(2);
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string m;
  char buf[1024];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) m.append(buf, n);
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  return m;
}

TEST(CalibrationMatTest, FullDiskIsAnErrorAndLeavesNoFile) {
  const std::string dir =
      ::testing::TempDir() + "/calibration_mat_full_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/helmet.mat";
  // The whole file is 2168 bytes (5 + 3 channels): 1 KiB cuts it inside A, 2 KiB near
  // its end.
  for (rlim_t limit : {rlim_t{1024}, rlim_t{2048}}) {
    const std::string m = WriteMatWithFileSizeLimit(path, limit);
    EXPECT_THAT(m, ::testing::StartsWith(path + ": writing the .mat file failed (")) << m;
    EXPECT_THAT(m, ::testing::EndsWith("); not written")) << m;
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "limit " << limit;
  }
  EXPECT_EQ(WriteMatWithFileSizeLimit(path, 1 << 20), "written");
  EXPECT_TRUE(ReadCalibrationMat(path).ok());
  std::filesystem::remove_all(dir);
}

TEST(CalibrationMatTest, TruncatedFileSaysItIsTruncated) {
  const std::string path = ::testing::TempDir() + "/calibration_mat_cut.mat";
  ASSERT_TRUE(WriteCalibrationMat(path, TwoClusters()).ok());
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
  StatusOr<Calibration> c = ReadCalibrationMat(path);
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.status().message(),
              ::testing::StartsWith(path + ": truncated or corrupt MATLAB file (" +
                                    std::to_string(size / 2) + " bytes, but variable "));
}

}  // namespace
}  // namespace shct
