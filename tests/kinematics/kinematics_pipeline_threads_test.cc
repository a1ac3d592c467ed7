// kinematics/kinematics.cc ComputeKinematicsFile on threads (io/trial_pipeline.h, issue
// 19 "Speed"): on one thread the trial is read row by row (TrialCsvStream::Next); on
// several its text is cut into blocks parsed on every thread (io/trial_block.h) while
// the threads also check, estimate and format the chunks. On a trial of many chunks
// the output is, byte for byte, the one-thread path's (pinv; ml with σ and a point;
// CRLF and blank lines), the values are those of the known motion, bad input mid-file
// gives the reader's one-line file:line error with nothing written — the first of the
// file whichever block was parsed first, a bad timestamp before a bad row of its block
// — and a dead channel is found over the whole trial (the chunks' checks combined). A
// .mat trial (streamed, io/trial_mat.h) gives the CSV's bytes and names its bad value.
// Part of the ThreadSanitizer program too (a *_threads_test.cc, scripts/tsan.sh).
#include <glog/logging.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"
#include "io/trial_csv.h"
#include "io/trial_reader.h"
#include "kinematics/kinematics.h"
#include "models/geometry.h"
#include "sim/campaign.h"

namespace shct {
namespace {

std::string Dir() {
  static const std::string d = [] {
    const std::string p = ::testing::TempDir() + "/kinematics_pipeline_test";
    std::remove((p + "/x").c_str());
    std::system(("mkdir -p " + p).c_str());
    return p;
  }();
  return d;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool Exists(const std::string& path) { return std::ifstream(path).good(); }

// The simulated helmet in this test's own world, g₀ = 9810 mm/s² exactly (the voltages
// below are written with it; the campaign's truth carries its drawn g₀ instead).
const Calibration& Helmet() {
  static const Calibration c = [] {
    Calibration h = sim::TrueCalibration(sim::CampaignOptions());
    h.gravity_mm_s2 = 9810.0;
    return h;
  }();
  return c;
}

// A known rigid motion at frame time t (rad/s, rad/s², a₀ − g in mm/s²).
struct Motion {
  Eigen::Vector3d w, wdot, a;
};
Motion At(double t) {
  const double s = std::sin(2 * M_PI * 0.9 * t), co = std::cos(2 * M_PI * 1.7 * t);
  return {Eigen::Vector3d(2.0 * s, 1.5 * co, 0.3 * s * co),
          Eigen::Vector3d(11.3 * co, -16.0 * s, 4.0 * s),
          Eigen::Vector3d(3000.0 * s, -2000.0 * co, 9810.0 + 1500.0 * s * co)};
}

// Noise-free voltages of the helmet (SPEC §3) for `frames` frames at 1 kHz; still and
// upright (a₀ − g = (0, 0, g₀)) unless `moving`.
Trial Voltages(size_t frames, bool moving) {
  const Calibration& c = Helmet();
  Trial trial;
  std::vector<double> t(frames);
  std::vector<std::vector<double>> acc(c.accelerometers.size(),
                                       std::vector<double>(frames)),
      gyro(c.gyroscopes.size(), std::vector<double>(frames));
  for (size_t f = 0; f < frames; ++f) {
    t[f] = 1e-3 * static_cast<double>(f);
    Motion m = At(t[f]);
    if (!moving) m = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {0, 0, 9810.0}};
    const Eigen::Matrix3d W = Skew(m.wdot) + Skew(m.w) * Skew(m.w);
    for (size_t i = 0; i < acc.size(); ++i) {
      const AccelerometerCalibration& x = c.accelerometers[i];
      acc[i][f] = x.sensitivity * x.axis.dot(m.a + W * x.position_mm) + x.offset;
    }
    for (size_t j = 0; j < gyro.size(); ++j) {
      const GyroscopeCalibration& x = c.gyroscopes[j];
      gyro[j][f] = x.sensitivity * x.axis.dot(m.w) + x.offset;
    }
  }
  trial.SetColumn("t", t);
  for (size_t i = 0; i < acc.size(); ++i)
    trial.SetColumn(c.accelerometers[i].channel, acc[i]);
  for (size_t j = 0; j < gyro.size(); ++j)
    trial.SetColumn(c.gyroscopes[j].channel, gyro[j]);
  return trial;
}

// Many chunks and a partial last one.
const size_t kFrames = 5 * kKinematicsChunkFrames + 321;

struct Files {
  std::string rest, trial;
};
const Files& Written() {
  static const Files f = [] {
    Files out{Dir() + "/rest.csv", Dir() + "/trial.csv"};
    CHECK(WriteTrialCsv(out.rest, Voltages(500, false)).ok());
    CHECK(WriteTrialCsv(out.trial, Voltages(kFrames, true)).ok());
    return out;
  }();
  return f;
}

Status Kinematics(const std::string& trial,
                  const std::string& out,
                  KinematicsFileOptions options,
                  int threads) {
  options.threads = threads;
  Warnings warnings;
  return ComputeKinematicsFile(Helmet(), Written().rest, Eigen::Vector3d(0, 0, -1), trial,
                               out, &warnings, nullptr, kDefaultMaxTimeJitter,
                               RestCheckOptions(), options);
}

TEST(KinematicsPipelineTest, ThreadsWriteTheOneThreadBytes) {
  const std::string one = Dir() + "/K1.csv";
  ASSERT_TRUE(Kinematics(Written().trial, one, {}, 1).ok());
  const std::string bytes = Slurp(one);
  for (int threads : {2, 3}) {
    const std::string out = Dir() + "/K" + std::to_string(threads) + ".csv";
    const Status st = Kinematics(Written().trial, out, {}, threads);
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_TRUE(Slurp(out) == bytes) << threads << " threads";
  }
  // And the values are the motion's: noise-free voltages, so round-off plus the fixed
  // decimals (io/kinematics_csv.h: half a unit of 1e-4 rad/s², 1e-3 mm/s², 1e-7 rad/s
  // per component; the tolerances of kinematics_test.cc's streamed test).
  StatusOr<KinematicsSeries> k = ReadKinematicsCsv(one);
  ASSERT_TRUE(k.ok()) << k.status().message();
  ASSERT_EQ(k->size(), kFrames);
  const double r3 = std::sqrt(3.0);
  for (size_t f = 0; f < kFrames; f += 1013) {
    const Motion m = At(1e-3 * static_cast<double>(f));
    EXPECT_LT(((*k)[f].wdot - m.wdot).norm(), r3 * 0.5e-4 + 1e-6) << f;
    EXPECT_LT(((*k)[f].a - m.a).norm(), r3 * 0.5e-3 + 1e-5) << f;
    EXPECT_LT(((*k)[f].w - m.w).norm(), r3 * 0.5e-7 + 1e-9) << f;
  }
}

TEST(KinematicsPipelineTest, MlWithSigmaAndPointSameBytesOnThreads) {
  KinematicsFileOptions o;
  o.method = KinematicsMethod::kMl;
  o.sigma = true;
  o.point_mm = Eigen::Vector3d(10, -20, 60);
  const std::string one = Dir() + "/Kml1.csv", two = Dir() + "/Kml2.csv";
  ASSERT_TRUE(Kinematics(Written().trial, one, o, 1).ok());
  const Status st = Kinematics(Written().trial, two, o, 2);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_TRUE(Slurp(two) == Slurp(one));
}

// `trial` as a v5 .mat: uncompressed doubles, one column vector per channel (what
// MatTrialStream streams, io/trial_mat.h).
void WriteMatTrial(const std::string& mat, const Trial& trial) {
  std::remove(mat.c_str());
  mat_t* m = Mat_CreateVer(mat.c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(m, nullptr);
  for (size_t k = 0; k < trial.names.size(); ++k) {
    size_t dims[2] = {trial.columns[k].size(), 1};
    matvar_t* v =
        Mat_VarCreate(trial.names[k].c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                      const_cast<double*>(trial.columns[k].data()), MAT_F_DONT_COPY_DATA);
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(Mat_VarWrite(m, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
  }
  Mat_Close(m);
}

// The trial as a .mat holding the CSV's values as read back: the kinematics from it are
// the CSV's, byte for byte, on 1 and 2 threads (pinv, ml); a bad value mid-file is
// named, nothing written.
TEST(KinematicsPipelineTest, StreamedMatWritesTheCsvBytes) {
  StatusOr<Trial> csv = ReadTrialCsv(Written().trial, TrialReadOptions(), nullptr);
  ASSERT_TRUE(csv.ok()) << csv.status().message();
  const std::string mat = Dir() + "/trial.mat";
  WriteMatTrial(mat, *csv);
  KinematicsFileOptions ml;
  ml.method = KinematicsMethod::kMl;
  for (const KinematicsFileOptions& o : {KinematicsFileOptions(), ml}) {
    const std::string from_csv = Dir() + "/Kcsv.csv";
    ASSERT_TRUE(Kinematics(Written().trial, from_csv, o, 1).ok());
    const std::string bytes = Slurp(from_csv);
    for (int threads : {1, 2}) {
      const std::string out = Dir() + "/Kmat" + std::to_string(threads) + ".csv";
      const Status st = Kinematics(mat, out, o, threads);
      ASSERT_TRUE(st.ok()) << st.message();
      EXPECT_TRUE(Slurp(out) == bytes) << threads << " threads";
    }
  }
  // A NaN in acc_3 at a frame of the fourth chunk, read while earlier chunks are being
  // estimated and written: the variable and element named, nothing written.
  const size_t frame = 3 * kKinematicsChunkFrames + 100;
  csv->MutableColumn("acc_3")[frame] = std::nan("");
  const std::string bad = Dir() + "/bad.mat";
  WriteMatTrial(bad, *csv);
  for (int threads : {1, 2}) {
    const std::string out = Dir() + "/Kbadmat.csv";
    const Status st = Kinematics(bad, out, {}, threads);
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.message().rfind(
                  bad + ": variable 'acc_3' element " + std::to_string(frame + 1) +
                      " (frame " + std::to_string(frame) + "): expected a finite number",
                  0),
              0u)
        << st.message();
    EXPECT_FALSE(Exists(out)) << threads << " threads";
  }
}

// The trial's text with field `field` (0-based) of the row at file line `line` replaced.
std::string Corrupt(const std::string& text,
                    size_t line,
                    int field,
                    const std::string& by) {
  size_t at = 0;
  for (size_t l = 1; l < line; ++l) at = text.find('\n', at) + 1;
  for (int k = 0; k < field; ++k) at = text.find(',', at) + 1;
  const size_t end = text.find_first_of(",\n", at);
  return text.substr(0, at) + by + text.substr(end);
}

TEST(KinematicsPipelineTest, BadRowMidFileNamesTheLineAndWritesNothing) {
  // Line 3·chunk + 100 (the header is line 1): a frame of the fourth chunk, read while
  // earlier chunks are being estimated and written.
  const size_t line = 3 * kKinematicsChunkFrames + 100;
  const std::string bad = Dir() + "/bad.csv";
  {
    std::ofstream out(bad, std::ios::binary);
    out << Corrupt(Slurp(Written().trial), line, 5, "1.2.3");
  }
  for (int threads : {1, 2}) {
    const std::string out = Dir() + "/Kbad.csv";
    const Status st = Kinematics(bad, out, {}, threads);
    ASSERT_FALSE(st.ok());
    const std::string where = bad + ":" + std::to_string(line) + ":";
    EXPECT_EQ(st.message().rfind(where, 0), 0u) << st.message();
    EXPECT_EQ(st.message().find('\n'), std::string::npos) << st.message();
    EXPECT_FALSE(Exists(out)) << threads << " threads";
  }
}

// Field `field` of file line `line` of `text`.
std::string FieldAt(const std::string& text, size_t line, int field) {
  size_t at = 0;
  for (size_t l = 1; l < line; ++l) at = text.find('\n', at) + 1;
  for (int k = 0; k < field; ++k) at = text.find(',', at) + 1;
  return text.substr(at, text.find_first_of(",\n", at) - at);
}

TEST(KinematicsPipelineTest, TheFirstErrorOfTheFileWhicheverBlockIsParsedFirst) {
  // With threads, the trial's blocks (~1 MB, ~2400 rows here) are parsed on any thread
  // (io/trial_block.h): two bad rows ~6 blocks apart, the later one may be parsed
  // first; the message must be the first one's, as on one thread.
  const std::string text = Slurp(Written().trial);
  const size_t first = 2 * kKinematicsChunkFrames + 7, later = 4 * kKinematicsChunkFrames;
  const std::string bad = Dir() + "/bad2.csv";
  {
    std::ofstream out(bad, std::ios::binary);
    out << Corrupt(Corrupt(text, later, 3, "x"), first, 9, "");
  }
  // And a timestamp repeated on the row before a bad one (one block): the timestamp
  // is refused first, as the row-by-row reader does.
  const size_t repeat = 3 * kKinematicsChunkFrames + 11;
  const std::string timed = Dir() + "/timed.csv";
  {
    std::ofstream out(timed, std::ios::binary);
    out << Corrupt(Corrupt(text, repeat + 1, 2, "1e999"), repeat, 0,
                   FieldAt(text, repeat - 1, 0));
  }
  for (int threads : {1, 2, 3}) {
    const std::string out = Dir() + "/Kbad2.csv";
    Status st = Kinematics(bad, out, {}, threads);
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.message().rfind(bad + ":" + std::to_string(first) + ":", 0), 0u)
        << threads << " threads: " << st.message();
    EXPECT_NE(st.message().find("expected a finite number in column"), std::string::npos)
        << st.message();
    EXPECT_FALSE(Exists(out));
    st = Kinematics(timed, out, {}, threads);
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(
        st.message().rfind(timed + ":" + std::to_string(repeat) + ":1: repeated", 0), 0u)
        << threads << " threads: " << st.message();
    EXPECT_FALSE(Exists(out));
  }
}

TEST(KinematicsPipelineTest, BlankLinesAndCrlfSameBytesOnThreads) {
  // The trial's rows with CRLF line ends and a blank line every 1000 rows: a block
  // boundary may fall anywhere; the output is still the one-thread path's, and the
  // clean file's.
  const std::string text = Slurp(Written().trial);
  std::string awkward;
  size_t line = 0;
  for (size_t at = 0; at < text.size();) {
    const size_t nl = text.find('\n', at);
    awkward += text.substr(at, nl - at) + "\r\n";
    if (++line % 1000 == 0) awkward += "\r\n";
    at = nl + 1;
  }
  const std::string path = Dir() + "/awkward.csv";
  {
    std::ofstream out(path, std::ios::binary);
    out << awkward;
  }
  const std::string clean = Dir() + "/Kclean.csv";
  ASSERT_TRUE(Kinematics(Written().trial, clean, {}, 1).ok());
  for (int threads : {1, 2}) {
    const std::string out = Dir() + "/Kawk" + std::to_string(threads) + ".csv";
    const Status st = Kinematics(path, out, {}, threads);
    ASSERT_TRUE(st.ok()) << st.message();
    EXPECT_TRUE(Slurp(out) == Slurp(clean)) << threads << " threads";
  }
}

TEST(KinematicsPipelineTest, DeadChannelIsFoundOverEveryChunk) {
  // acc_7 constant over the whole trial: the chunks' checks, combined in order, see a
  // channel that never moved over all kFrames frames.
  Trial t = Voltages(kFrames, true);
  std::vector<double>& acc7 = t.columns[t.ColumnIndex("acc_7")];
  acc7.assign(acc7.size(), 2.5);
  const std::string dead = Dir() + "/dead.csv";
  ASSERT_TRUE(WriteTrialCsv(dead, t).ok());
  for (int threads : {1, 2}) {
    const std::string out = Dir() + "/Kdead.csv";
    const Status st = Kinematics(dead, out, {}, threads);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("acc_7 is dead (constant 2.5000 V over " +
                                std::to_string(kFrames) + " frames)"),
              std::string::npos)
        << st.message();
    EXPECT_FALSE(Exists(out));
  }
}

}  // namespace
}  // namespace shct
