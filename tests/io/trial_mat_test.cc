// Tests of the .mat trial reader (SPEC §5.1, io/trial_mat.h): files are written here
// with libmatio itself (v5, v7 compressed, v7.3 when the library has HDF5) and read
// back; the checks must match those of the CSV reader.

#include "io/trial_mat.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/progress.h"
#include "io/trial_reader.h"
#include "io/trial_source.h"

namespace shct {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string TestPath(const std::string& suffix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "shct_" + info->test_suite_name() + "_" + info->name() +
         suffix;
}

struct Var {
  std::string name;
  std::vector<double> values;
  bool row = false;  // 1×n instead of n×1
};

// Writes doubles with libmatio; false if this version cannot be created (no HDF5).
bool WriteMat(const std::string& path,
              mat_ft version,
              const std::vector<Var>& vars,
              matio_compression compression = MAT_COMPRESSION_NONE) {
  std::remove(path.c_str());
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, version);
  if (mat == nullptr) return false;
  for (const Var& v : vars) {
    size_t dims[2] = {v.values.size(), 1};
    if (v.row) std::swap(dims[0], dims[1]);
    matvar_t* var = Mat_VarCreate(v.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                  const_cast<double*>(v.values.data()), 0);
    EXPECT_NE(var, nullptr);
    EXPECT_EQ(Mat_VarWrite(mat, var, compression), 0);
    Mat_VarFree(var);
  }
  Mat_Close(mat);
  return true;
}

// Adds a variable of another kind to an existing v5 file.
void AppendVar(const std::string& path, matvar_t* var) {
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDWR);
  ASSERT_NE(mat, nullptr);
  EXPECT_EQ(Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(var);
  Mat_Close(mat);
}

std::vector<std::string> Messages(const Warnings& w) {
  std::vector<std::string> m;
  for (const Warning& x : w) m.push_back(x.message);
  return m;
}

// 1000 frames at 1024 Hz (dt exact in binary), a random accelerometer, a marker with
// gaps (short ones, not warned about), a gyro stored as a row vector.
std::vector<Var> TypicalTrial() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> volts(0.5, 4.5);
  Var t{"t", {}}, acc{"acc_1", {}}, marker{"H1_x", {}}, gyro{"gyro_1", {}, true};
  for (int k = 0; k < 1000; ++k) {
    t.values.push_back(k / 1024.0);
    acc.values.push_back(volts(rng));
    marker.values.push_back(k % 100 == 3 ? kNaN : 100.0 + k);
    gyro.values.push_back(volts(rng));
  }
  return {t, acc, marker, gyro};
}

void ExpectMatches(const Trial& trial, const std::vector<Var>& vars) {
  ASSERT_EQ(trial.names.size(), vars.size());
  for (size_t k = 0; k < vars.size(); ++k) {
    ASSERT_TRUE(trial.Has(vars[k].name)) << vars[k].name;
    const std::vector<double>& got = trial.Column(vars[k].name);
    ASSERT_EQ(got.size(), vars[k].values.size()) << vars[k].name;
    for (size_t i = 0; i < got.size(); ++i) {
      const double want = vars[k].values[i];
      ASSERT_TRUE(std::isnan(want) ? std::isnan(got[i]) : got[i] == want)
          << vars[k].name << "[" << i << "]";
    }
  }
}

// Column order is the file's order: the order of writing in v5/v7, the order of names
// in v7.3 (HDF5 lists a group's members by name).
void ReadBack(mat_ft version, matio_compression compression, const char* suffix) {
  const std::string path = TestPath(suffix);
  const std::vector<Var> vars = TypicalTrial();
  if (!WriteMat(path, version, vars, compression))
    GTEST_SKIP() << "libmatio cannot create this .mat version here";
  Warnings w;
  StatusOr<Trial> trial = ReadTrialMat(path, {}, &w);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  ExpectMatches(*trial, vars);
  if (version == MAT_FT_MAT73) {
    EXPECT_THAT(trial->names, ElementsAre("H1_x", "acc_1", "gyro_1", "t"));
  } else {
    EXPECT_THAT(trial->names, ElementsAre("t", "acc_1", "H1_x", "gyro_1"));
  }
  EXPECT_EQ(trial->sample_rate_hz, 1024.0);  // 999 intervals of exactly 1/1024 s
  EXPECT_EQ(trial->path, path);
  EXPECT_TRUE(w.empty()) << w.front().message;
}

TEST(TrialMatTest, ReadsVersion5) { ReadBack(MAT_FT_MAT5, MAT_COMPRESSION_NONE, ".mat"); }
TEST(TrialMatTest, ReadsVersion7Compressed) {
  ReadBack(MAT_FT_MAT5, MAT_COMPRESSION_ZLIB, ".mat");
}
TEST(TrialMatTest, ReadsVersion73) {
  ReadBack(MAT_FT_MAT73, MAT_COMPRESSION_NONE, ".mat");
}

TEST(TrialMatTest, ReadTrialDispatchesOnExtension) {
  const std::string path = TestPath(".MAT");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", {0, 1, 2}}, {"enc_1", {5, 6, 7}}}));
  Warnings w;
  StatusOr<Trial> trial = ReadTrial(path, {}, &w);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  EXPECT_THAT(trial->Column("enc_1"), ElementsAre(5.0, 6.0, 7.0));
}

TEST(TrialMatTest, OtherNumericClassesAreConverted) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", {0, 0.5, 1}}}));
  size_t dims[2] = {3, 1};
  float f[3] = {1.5f, 2.25f, 3.0f};
  int16_t i[3] = {-2, 0, 7};
  AppendVar(path, Mat_VarCreate("acc_1", MAT_C_SINGLE, MAT_T_SINGLE, 2, dims, f, 0));
  AppendVar(path, Mat_VarCreate("enc_1", MAT_C_INT16, MAT_T_INT16, 2, dims, i, 0));
  Warnings w;
  StatusOr<Trial> trial = ReadTrialMat(path, {}, &w);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  // float and int16 values are exact in double.
  EXPECT_THAT(trial->Column("acc_1"), ElementsAre(1.5, 2.25, 3.0));
  EXPECT_THAT(trial->Column("enc_1"), ElementsAre(-2.0, 0.0, 7.0));
}

TEST(TrialMatTest, NonVectorVariablesAreSkippedWithAWarning) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", {0, 1, 2}}, {"acc_1", {1, 2, 3}}}));
  size_t one[2] = {1, 1};
  double fs = 1.0;
  AppendVar(path, Mat_VarCreate("fs", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, one, &fs, 0));
  size_t square[2] = {2, 2};
  double m[4] = {1, 2, 3, 4};
  AppendVar(path, Mat_VarCreate("calib", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, square, m, 0));
  Warnings w;
  StatusOr<Trial> trial = ReadTrialMat(path, {}, &w);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  EXPECT_THAT(trial->names, ElementsAre("t", "acc_1"));
  EXPECT_THAT(
      Messages(w),
      ElementsAre(path + ": ignoring variable(s) that are not numeric vectors: fs, "
                         "calib"));
  // Named, such a variable is an error.
  TrialReadOptions options;
  options.required_columns = {"calib"};
  EXPECT_EQ(
      ReadTrialMat(path, options, &w).status().message(),
      path +
          ": variable 'calib': expected a real numeric vector, found a 2\u00d72 array");
}

TEST(TrialMatTest, WantedColumnsAndWarningsAsInCsv) {
  const std::string path = TestPath(".mat");
  // acc_2 at the 5 V rail in frames 2–3; H1 missing in frames 1–8 at 10 Hz (0.9 s).
  std::vector<double> t, acc2, h1;
  for (int k = 0; k < 10; ++k) {
    t.push_back(k * 0.125);  // exact
    acc2.push_back(k == 2 || k == 3 ? 5.0 : 2.0);
    h1.push_back(k >= 1 && k <= 8 ? kNaN : 1.0);
  }
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5,
                       {{"t", t}, {"acc_1", t}, {"acc_2", acc2}, {"H1_x", h1}}));
  TrialReadOptions options;
  options.wanted_columns = {"acc_2", "H1_x"};
  Warnings w;
  StatusOr<Trial> trial = ReadTrialMat(path, options, &w);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  EXPECT_THAT(trial->names, ElementsAre("t", "acc_2", "H1_x"));
  EXPECT_THAT(Messages(w),
              ElementsAre(path + ": ignoring unknown column(s) acc_1",
                          path + ": acc_2 saturated at 5 V in frames 2\u20133",
                          path + ": marker H1 missing for longer than 0.1 s in frames "
                                 "1\u20138"));
}

// ---------------------------------------------------------------------------------
// Rejected input

TEST(TrialMatTest, MissingFile) {
  const std::string path = TestPath(".mat");
  std::remove(path.c_str());
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, {}, &w).status().message(),
            path + ": cannot open (No such file or directory)");
}

TEST(TrialMatTest, NotAMatFile) {
  const std::string path = TestPath(".mat");
  std::ofstream(path) << "t,acc_1\n0,1\n1,2\n";
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, {}, &w).status().message(),
            path + ": expected a MATLAB .mat file (v5, v7 or v7.3), cannot read it");
}

TEST(TrialMatTest, VectorsOfDifferentLengths) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", {0, 1, 2, 3}}, {"acc_1", {1, 2, 3}}}));
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, {}, &w).status().message(),
            path + ": variable 'acc_1' has 3 elements, expected 4 as 't'");
}

TEST(TrialMatTest, TimeNotIncreasing) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(
      WriteMat(path, MAT_FT_MAT5, {{"t", {0, 1, 0.5, 3}}, {"acc_1", {1, 2, 3, 4}}}));
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, {}, &w).status().message(),
            path +
                ": variable 't' element 3 (frame 2): timestamps go backwards: t = 0.50 s "
                "at frame 2 is 500 ms before t = 1.00 s of frame 1; expected t strictly "
                "increasing");
}

TEST(TrialMatTest, JitterBeyondTolerance) {
  const std::string path = TestPath(".mat");
  // Intervals 0.25 s, then 0.375 s before frame 3: frames 3–4 are half an interval
  // off the grid of frames 0–2. In 5 frames the step bends the fitted line (slope
  // 0.2875 s, through r = 0, 0, 0, 0.125, 0.125 s above the first grid): frame 2 is
  // furthest from it, 0.05 s = 17.4 % of an interval. The former check's 1 %:
  TrialReadOptions options;
  options.max_time_jitter = 0.01;
  ASSERT_TRUE(
      WriteMat(path, MAT_FT_MAT5,
               {{"t", {0, 0.25, 0.5, 0.875, 1.125}}, {"acc_1", {1, 2, 3, 4, 1}}}));
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, options, &w).status().message(),
            path +
                ": variable 't' element 3 (frame 2): timestamp off the uniform grid: t = "
                "0.500 s at frame 2 is 50.0 ms (17.4 % of an interval) earlier than the "
                "grid fitted to the first 5 frames predicts (nominal 287.5 ms); expected "
                "within \u00b11.0 % of an interval (max_time_jitter = 0.01); stamping "
                "jitter beyond the tolerance, or a change of rate?");
}

// The same timestamps as a .mat and as a CSV (shortest round-trip text: the same
// doubles): the same timing, warnings and refusals, only the location differs.
struct BothWays {
  StatusOr<Trial> mat = Status::Error("not read"), csv = Status::Error("not read");
  Warnings mat_warnings, csv_warnings;
  std::string mat_path, csv_path;
};

BothWays ReadBothWays(const std::vector<double>& t,
                      const TrialReadOptions& options = {}) {
  BothWays b;
  b.mat_path = TestPath(".mat");
  b.csv_path = TestPath(".csv");
  std::vector<double> acc(t.size(), 2.5);
  EXPECT_TRUE(WriteMat(b.mat_path, MAT_FT_MAT5, {{"t", t}, {"acc_1", acc}}));
  {
    std::ofstream out(b.csv_path, std::ios::trunc);
    out << "t,acc_1\n";
    char buf[64];
    for (double v : t)
      out << std::string(buf, std::to_chars(buf, buf + 64, v).ptr) << ",2.5\n";
  }
  b.mat = ReadTrial(b.mat_path, options, &b.mat_warnings);
  b.csv = ReadTrial(b.csv_path, options, &b.csv_warnings);
  return b;
}

// The message without its location ("file:line:col: " or "file: variable 't' ...: ").
std::string What(const Status& s, const std::string& location) {
  const std::string& m = s.message();
  EXPECT_EQ(m.rfind(location, 0), 0u) << m;
  return m.substr(std::min(m.size(), location.size()));
}

TEST(TrialMatTest, HostStampedTimesReadAsFromCsv) {
  // 100 Hz with a stamping jitter uniform within ±15 % of an interval (seeded).
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> jitter(-0.0015, 0.0015);
  std::vector<double> t(3000);
  for (size_t k = 0; k < t.size(); ++k)
    t[k] = 0.01 * static_cast<double>(k) + jitter(rng);
  const BothWays b = ReadBothWays(t);
  ASSERT_TRUE(b.mat.ok()) << b.mat.status().message();
  ASSERT_TRUE(b.csv.ok()) << b.csv.status().message();
  const TrialTiming& m = b.mat->timing;
  const TrialTiming& c = b.csv->timing;
  EXPECT_EQ(m.nominal_interval_s, c.nominal_interval_s);
  EXPECT_EQ(m.nominal_rate_hz, c.nominal_rate_hz);
  EXPECT_EQ(m.jitter_rms_s, c.jitter_rms_s);
  EXPECT_EQ(m.jitter_max_s, c.jitter_max_s);
  EXPECT_EQ(m.interval_min_s, c.interval_min_s);
  EXPECT_EQ(m.interval_max_s, c.interval_max_s);
  EXPECT_EQ(b.mat->sample_rate_hz, b.csv->sample_rate_hz);
  EXPECT_NEAR(m.nominal_interval_s, 0.01, 1e-7);  // σ_T = 0.87 ms·√(12/n³) = 1.8e-8 s
  ASSERT_EQ(b.mat_warnings.size(), 1u);
  ASSERT_EQ(b.csv_warnings.size(), 1u);
  EXPECT_EQ(b.mat_warnings[0].message.substr(b.mat_path.size()),
            b.csv_warnings[0].message.substr(b.csv_path.size()));
}

TEST(TrialMatTest, BrokenClocksRefusedAsFromCsv) {
  std::vector<double> grid(2000);
  for (size_t k = 0; k < grid.size(); ++k) grid[k] = static_cast<double>(k) / 100;
  std::vector<double> lost = grid, back = grid, repeat = grid, slower = grid;
  lost.erase(lost.begin() + 1200);
  back[700] = grid[698];
  repeat[700] = grid[699];
  for (size_t k = 1000; k < slower.size(); ++k) slower[k] += 0.01 * (k - 999);
  for (const std::vector<double>* t : {&lost, &back, &repeat, &slower}) {
    const BothWays b = ReadBothWays(*t);
    ASSERT_FALSE(b.mat.ok());
    ASSERT_FALSE(b.csv.ok());
    // Frame k: element k + 1 of the .mat, line k + 2 of the CSV.
    const size_t frame = t == &lost ? 1200 : t == &slower ? 1000 : 700;
    const std::string mat_at = b.mat_path + ": variable 't' element " +
                               std::to_string(frame + 1) + " (frame " +
                               std::to_string(frame) + "): ";
    const std::string csv_at = b.csv_path + ":" + std::to_string(frame + 2) + ":1: ";
    EXPECT_EQ(What(b.mat.status(), mat_at), What(b.csv.status(), csv_at));
  }
}

TEST(TrialMatTest, NaNOutsideMarkers) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5,
                       {{"t", {0, 1, 2, 3, 4}}, {"acc_1", {1, 2, 3, 4, kNaN}}}));
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, {}, &w).status().message(),
            path +
                ": variable 'acc_1' element 5 (frame 4): expected a finite number, found "
                "nan (only marker coordinates may have gaps)");
}

TEST(TrialMatTest, InfinityInMarker) {
  const std::string path = TestPath(".mat");
  const double inf = std::numeric_limits<double>::infinity();
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", {0, 1, 2}}, {"M_z", {1, inf, 3}}}));
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, {}, &w).status().message(),
            path +
                ": variable 'M_z' element 2 (frame 1): expected a finite number or a gap "
                "(NaN), found inf");
}

TEST(TrialMatTest, MissingTimeAndRequiredColumns) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"time", {0, 1, 2}}, {"acc_1", {1, 2, 3}}}));
  Warnings w;
  EXPECT_EQ(ReadTrialMat(path, {}, &w).status().message(),
            path + ": missing column 't' (time, s)");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", {0, 1, 2}}, {"acc_1", {1, 2, 3}}}));
  TrialReadOptions options;
  options.required_columns = {"enc_1", "enc_2"};
  EXPECT_EQ(ReadTrialMat(path, options, &w).status().message(),
            path + ": missing required column(s) enc_1, enc_2");
}

// A .mat cut short (a copy interrupted, a full disk) says so, with its size and where
// the cut variable should end, instead of "missing required column(s)".
std::string CutTo(const std::string& path, size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string data((std::istreambuf_iterator<char>(in)),
                   std::istreambuf_iterator<char>());
  EXPECT_GT(data.size(), bytes);
  const std::string cut = path + ".cut.mat";
  std::ofstream(cut, std::ios::binary) << data.substr(0, bytes);
  return cut;
}

TEST(TrialMatTest, TruncatedFileSaysItIsTruncated) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, TypicalTrial()));
  // The v5 layout (MATLAB "MAT-File Format"): a 128-byte header, then per variable an
  // 8-byte miMATRIX tag + array flags (16) + dimensions (16) + name (8 when ≤ 4
  // characters, packed; 16 for "acc_1", "gyro_1") + data tag (8) + 1000 doubles (8000):
  // t 8056, acc_1 8064, H1_x 8056, gyro_1 8064 bytes; variable 3 ends at byte
  // 128 + 8056 + 8064 + 8056 = 24304, the file at 32368.
  ASSERT_EQ(std::filesystem::file_size(path), 32368u);
  const std::string cut = CutTo(path, 20000);  // inside variable 3 (H1_x)
  TrialReadOptions options;
  options.required_columns = {"acc_1", "gyro_1"};
  Warnings w;
  EXPECT_EQ(ReadTrialMat(cut, options, &w).status().message(),
            cut +
                ": truncated or corrupt MATLAB file (20000 bytes, but variable 3 ends "
                "at byte 24304)");
  // Cut inside the header.
  const std::string head = CutTo(path, 100);
  EXPECT_EQ(ReadTrialMat(head, options, &w).status().message(),
            head +
                ": truncated or corrupt MATLAB file (100 bytes, but the 128-byte "
                "header ends at byte 128)");
}

TEST(TrialMatTest, TruncatedCompressedFileSaysItIsTruncated) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, TypicalTrial(), MAT_COMPRESSION_ZLIB));
  const size_t size = std::filesystem::file_size(path);
  const std::string cut = CutTo(path, size * 6 / 10);
  TrialReadOptions options;
  options.required_columns = {"acc_1", "gyro_1"};
  Warnings w;
  const std::string m = ReadTrialMat(cut, options, &w).status().message();
  EXPECT_THAT(m, ::testing::StartsWith(cut + ": truncated or corrupt MATLAB file (" +
                                       std::to_string(size * 6 / 10) +
                                       " bytes, but "
                                       "variable "));
  // The whole file still reads (the check accepts what matio writes).
  EXPECT_TRUE(ReadTrialMat(path, options, &w).ok());
}

// ---------------------------------------------------------------------------------
// Streamed (MatTrialStream, issue 19): the trial, warnings and errors of ReadTrialMat,
// chunk by chunk.

// The stream read to its end in chunks of `chunk` frames, concatenated (names, rate and
// timing the stream's at the end), its warnings in *w; *streamed whether Open streamed
// it (else the result is Open's error or an empty trial).
StatusOr<Trial> ReadStreamed(const std::string& path,
                             const TrialReadOptions& options,
                             size_t chunk,
                             Warnings* w,
                             bool* streamed) {
  StatusOr<std::unique_ptr<MatTrialStream>> s = MatTrialStream::Open(path, options);
  *streamed = s.ok() && *s != nullptr;
  if (!s.ok()) return s.status();
  if (*s == nullptr) return Trial();
  Trial all, part;
  all.path = path;
  all.names = (*s)->names();
  all.columns.resize(all.names.size());
  size_t chunks = 0;
  for (;;) {
    StatusOr<size_t> n = (*s)->Next(chunk, &part);
    if (!n.ok()) return n.status();
    if (*n == 0) break;
    EXPECT_LE(*n, chunk);
    ++chunks;
    for (size_t k = 0; k < all.columns.size(); ++k) {
      EXPECT_EQ(part.columns[k].size(), *n);
      all.columns[k].insert(all.columns[k].end(), part.columns[k].begin(),
                            part.columns[k].end());
    }
  }
  EXPECT_EQ((*s)->EstimatedFrames(), all.frames());
  all.sample_rate_hz = (*s)->sample_rate_hz();
  all.timing = (*s)->timing();
  *w = (*s)->TakeWarnings();
  return all;
}

// Streamed in chunks of 1, 7, 64, 65 (the head), 66 and 4096 frames: ReadTrialMat's
// trial (the values written, bit for bit), timing and warnings, or its error.
void ExpectStreamedAsWhole(const std::string& path, const TrialReadOptions& options) {
  Warnings whole_w;
  const StatusOr<Trial> whole = ReadTrialMat(path, options, &whole_w);
  for (size_t chunk : {1, 7, 64, 65, 66, 4096}) {
    SCOPED_TRACE("chunk " + std::to_string(chunk));
    Warnings w;
    bool streamed = false;
    const StatusOr<Trial> got = ReadStreamed(path, options, chunk, &w, &streamed);
    if (!whole.ok()) {
      EXPECT_EQ(got.status().message(), whole.status().message());
      continue;
    }
    ASSERT_TRUE(streamed);
    ASSERT_TRUE(got.ok()) << got.status().message();
    EXPECT_EQ(got->names, whole->names);
    ASSERT_EQ(got->columns.size(), whole->columns.size());
    for (size_t k = 0; k < got->columns.size(); ++k) {
      ASSERT_EQ(got->columns[k].size(), whole->columns[k].size());
      for (size_t i = 0; i < got->columns[k].size(); ++i) {
        const double a = got->columns[k][i], b = whole->columns[k][i];
        ASSERT_TRUE(std::isnan(b) ? std::isnan(a) : a == b) << got->names[k] << i;
      }
    }
    EXPECT_EQ(got->sample_rate_hz, whole->sample_rate_hz);
    EXPECT_EQ(got->timing.nominal_interval_s, whole->timing.nominal_interval_s);
    EXPECT_EQ(got->timing.jitter_rms_s, whole->timing.jitter_rms_s);
    EXPECT_EQ(got->timing.jitter_max_s, whole->timing.jitter_max_s);
    EXPECT_EQ(Messages(w), Messages(whole_w));
  }
}

TEST(TrialMatStreamTest, TypicalTrialAsReadWhole) {
  const std::string path = TestPath(".mat");
  const std::vector<Var> vars = TypicalTrial();  // 1000 frames, a row vector, a marker
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, vars));
  Warnings w;
  bool streamed = false;
  StatusOr<Trial> got = ReadStreamed(path, {}, 100, &w, &streamed);
  ASSERT_TRUE(streamed);
  ASSERT_TRUE(got.ok()) << got.status().message();
  ExpectMatches(*got, vars);  // the values written
  EXPECT_EQ(got->sample_rate_hz, 1024.0);
  EXPECT_TRUE(w.empty());
  ExpectStreamedAsWhole(path, {});
}

TEST(TrialMatStreamTest, WarningsAsReadWhole) {
  const std::string path = TestPath(".mat");
  // acc_2 at the 5 V rail in frames 2–3 and 150–400 (open across chunks); H1 missing in
  // frames 1–8 and from 900 to the end at 8 Hz; a scalar skipped; acc_1 not wanted.
  std::vector<double> t, acc2, h1;
  for (int k = 0; k < 1000; ++k) {
    t.push_back(k * 0.125);
    acc2.push_back((k == 2 || k == 3) || (k >= 150 && k <= 400) ? 5.0 : 2.0);
    h1.push_back((k >= 1 && k <= 8) || k >= 900 ? kNaN : 1.0);
  }
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5,
                       {{"t", t}, {"acc_1", t}, {"acc_2", acc2}, {"H1_x", h1}}));
  size_t one[2] = {1, 1};
  double fs = 8.0;
  AppendVar(path, Mat_VarCreate("fs", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, one, &fs, 0));
  TrialReadOptions options;
  options.wanted_columns = {"acc_2", "H1_x"};
  Warnings w;
  bool streamed = false;
  ASSERT_TRUE(ReadStreamed(path, options, 64, &w, &streamed).ok());
  EXPECT_THAT(
      Messages(w),
      ElementsAre(path + ": ignoring variable(s) that are not numeric vectors: fs",
                  path + ": ignoring unknown column(s) acc_1",
                  path + ": acc_2 saturated at 5 V in frames 2\u20133, 150\u2013400",
                  path + ": marker H1 missing for longer than 0.1 s in frames "
                         "1\u20138, 900\u2013999"));
  ExpectStreamedAsWhole(path, options);
}

TEST(TrialMatStreamTest, ShortTrialAndHostStampedTimes) {
  // 10 frames: the whole trial is the head.
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5,
                       {{"t", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}},
                        {"acc_1", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}}}));
  ExpectStreamedAsWhole(path, {});
  // 3000 frames at 1 kHz stamped with ±0.2 ms of uniform jitter: the jitter warning.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> e(-2e-4, 2e-4);
  std::vector<double> t, a;
  for (int k = 0; k < 3000; ++k) {
    t.push_back(1e-3 * k + e(rng));
    a.push_back(2.5);
  }
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", t}, {"acc_1", a}}));
  Warnings w;
  ASSERT_TRUE(ReadTrialMat(path, {}, &w).ok());
  ASSERT_EQ(w.size(), 1u);
  EXPECT_THAT(w[0].message, HasSubstr("host-stamped timestamps"));
  ExpectStreamedAsWhole(path, {});
}

TEST(TrialMatStreamTest, OneFaultReportedAsReadWhole) {
  const std::string path = TestPath(".mat");
  std::vector<double> t, a, m;
  for (int k = 0; k < 500; ++k) {
    t.push_back(k * 0.125);
    a.push_back(2.0);
    m.push_back(1.0);
  }
  // A NaN outside the markers, in a later chunk: located at its frame.
  std::vector<double> bad = a;
  bad[321] = kNaN;
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", t}, {"acc_1", bad}}));
  Warnings w;
  bool streamed = false;
  EXPECT_EQ(ReadStreamed(path, {}, 100, &w, &streamed).status().message(),
            path +
                ": variable 'acc_1' element 322 (frame 321): expected a finite number, "
                "found nan (only marker coordinates may have gaps)");
  ExpectStreamedAsWhole(path, {});
  // An infinity in a marker coordinate, in the head.
  bad = m;
  bad[20] = std::numeric_limits<double>::infinity();
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", t}, {"M_z", bad}}));
  ExpectStreamedAsWhole(path, {});
  // t going backwards after the head; a lost sample (a full interval off the grid).
  std::vector<double> tb = t;
  tb[200] = tb[198];
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", tb}, {"acc_1", a}}));
  EXPECT_THAT(ReadStreamed(path, {}, 100, &w, &streamed).status().message(),
              HasSubstr("variable 't' element 201 (frame 200): timestamps go backwards"));
  ExpectStreamedAsWhole(path, {});
  tb = t;
  for (size_t k = 300; k < tb.size(); ++k) tb[k] += 0.125;
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", tb}, {"acc_1", a}}));
  ExpectStreamedAsWhole(path, {});
  // Columns of different lengths: refused by Open.
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", t}, {"acc_1", {1, 2, 3}}}));
  ExpectStreamedAsWhole(path, {});
}

TEST(TrialMatStreamTest, SeveralFaultsTheFirstInFrameOrder) {
  // t goes backwards at frame 100, acc_1 is NaN at frame 50 and acc_2 at frame 30:
  // ReadTrialMat checks every value of every column first (acc_1's NaN); the stream,
  // as the CSV reader, reports the first faulty frame (acc_2's NaN) — io/trial_mat.h.
  const std::string path = TestPath(".mat");
  std::vector<double> t, a1, a2;
  for (int k = 0; k < 200; ++k) {
    t.push_back(k == 100 ? 0.0 : k * 0.125);
    a1.push_back(k == 50 ? kNaN : 2.0);
    a2.push_back(k == 30 ? kNaN : 2.0);
  }
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", t}, {"acc_1", a1}, {"acc_2", a2}}));
  Warnings w;
  EXPECT_THAT(ReadTrialMat(path, {}, &w).status().message(),
              HasSubstr("variable 'acc_1' element 51 (frame 50)"));
  bool streamed = false;
  EXPECT_THAT(ReadStreamed(path, {}, 16, &w, &streamed).status().message(),
              HasSubstr("variable 'acc_2' element 31 (frame 30)"));
}

// A double column stored compacted (class double, 16-bit integers on disk, as MATLAB
// saves integer-valued doubles): matio converts each slab; the values written.
TEST(TrialMatStreamTest, CompactedDoublesStreamed) {
  const std::string path = TestPath(".mat");
  std::vector<double> t;
  std::vector<int16_t> stored;
  for (int k = 0; k < 300; ++k) {
    t.push_back(k * 0.125);
    stored.push_back(static_cast<int16_t>(k * 7 - 1000));
  }
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", t}}));
  size_t dims[2] = {stored.size(), 1};
  AppendVar(path,
            Mat_VarCreate("enc_1", MAT_C_DOUBLE, MAT_T_INT16, 2, dims, stored.data(), 0));
  Warnings w;
  bool streamed = false;
  StatusOr<Trial> got = ReadStreamed(path, {}, 64, &w, &streamed);
  ASSERT_TRUE(got.ok()) << got.status().message();
  EXPECT_TRUE(streamed);
  ASSERT_EQ(got->Column("enc_1").size(), stored.size());
  for (size_t k = 0; k < stored.size(); ++k)
    ASSERT_EQ(got->Column("enc_1")[k], static_cast<double>(stored[k])) << k;
  ExpectStreamedAsWhole(path, {});
}

TEST(TrialMatStreamTest, WhatIsNotStreamedIsReadWhole) {
  const std::string path = TestPath(".mat");
  Warnings w;
  bool streamed = true;
  // v7 compressed: matio would inflate each variable from its start for every slab.
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, TypicalTrial(), MAT_COMPRESSION_ZLIB));
  EXPECT_TRUE(ReadStreamed(path, {}, 64, &w, &streamed).ok());
  EXPECT_FALSE(streamed);
  // Another numeric class kept.
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5, {{"t", {0, 0.5, 1}}}));
  size_t dims[2] = {3, 1};
  float f[3] = {1.5f, 2.25f, 3.0f};
  AppendVar(path, Mat_VarCreate("acc_1", MAT_C_SINGLE, MAT_T_SINGLE, 2, dims, f, 0));
  EXPECT_TRUE(ReadStreamed(path, {}, 64, &w, &streamed).ok());
  EXPECT_FALSE(streamed);
  // OpenTrialSource reads both kinds alike (held whole).
  StatusOr<std::unique_ptr<TrialSource>> source = OpenTrialSource(path, {});
  ASSERT_TRUE(source.ok()) << source.status().message();
  Trial chunk;
  StatusOr<size_t> n = (*source)->Next(10, &chunk);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 3u);
  EXPECT_EQ((*source)->format(), TrialFormat::kMat);
  EXPECT_THAT(chunk.Column("acc_1"), ElementsAre(1.5, 2.25, 3.0));
}

}  // namespace
}  // namespace shct

namespace shct {
namespace {

TEST(TrialMatProgress, CountsTheColumnsKept) {
  const std::string path = TestPath(".mat");
  ASSERT_TRUE(WriteMat(path, MAT_FT_MAT5,
                       {{"t", {0, 0.5, 1}}, {"enc_1", {5, 6, 7}}, {"acc_1", {1, 2, 3}}}));
  std::ostringstream out;
  double now = 0.0;
  ProgressMeter meter(&out, [&now] { return now += 1.0; });
  TrialReadOptions options;
  options.wanted_columns = {"enc_1"};  // t is always kept: 2 columns
  options.warn_ignored_columns = false;
  options.progress = &meter;
  ASSERT_TRUE(ReadTrial(path, options, nullptr).ok());
  EXPECT_FALSE(meter.active());
  EXPECT_EQ(meter.done(), 2u);
  EXPECT_NE(out.str().find("\rreading "), std::string::npos);
  EXPECT_NE(out.str().find(" columns"), std::string::npos);
}

}  // namespace
}  // namespace shct
