// Progress of trial reading (TrialReadOptions::progress, TrialCsvStream::
// EstimatedFrames): what is reported is checked against the file itself (its size on
// disk, its row count as written), with a clock that advances a second per reading so
// that every report is drawn.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/progress.h"
#include "io/trial_csv.h"
#include "io/trial_reader.h"

namespace shct {
namespace {

std::string TestPath() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "shct_" + info->test_suite_name() + "_" + info->name() +
         ".csv";
}

// `rows` frames at 1 kHz, `t` and one channel; `wide` pads some rows' numbers so that
// row lengths vary (1 in 4 rows is ~20 bytes longer).
std::string WriteTrial(size_t rows, bool wide) {
  const std::string path = TestPath();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << "# a comment\nt,acc_1\n";
  for (size_t k = 0; k < rows; ++k) {
    out << k * 0.001 << "," << (wide && k % 4 == 0 ? "2.50000000000000000001" : "2.5")
        << "\n";
  }
  return path;
}

ProgressClock Ticking(double* now) {
  return [now] { return *now += 1.0; };
}

TEST(TrialReadProgress, CsvReportsBytesUpToTheFileSize) {
  const std::string path = WriteTrial(300000, false);  // ~4 MB: several 1 MiB blocks
  const size_t size = std::filesystem::file_size(path);
  std::ostringstream out;
  double now = 0.0;
  ProgressMeter meter(&out, Ticking(&now));
  TrialReadOptions options;
  options.progress = &meter;
  StatusOr<Trial> trial = ReadTrial(path, options, nullptr);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  EXPECT_EQ(trial->frames(), 300000u);
  EXPECT_FALSE(meter.active()) << "the phase is finished on return";
  EXPECT_EQ(meter.done(), size);
  const std::string s = out.str();
  const std::string label =
      "\rreading " + std::filesystem::path(path).filename().string();
  // The first line, one per block read (the clock ticks a second each time), the final.
  size_t lines = 0;
  for (size_t p = 0; (p = s.find(label, p)) != std::string::npos; ++p) ++lines;
  EXPECT_GE(lines, 2 + size / (size_t{1} << 20)) << s;
  EXPECT_EQ(s.back(), '\n');
}

TEST(TrialReadProgress, AFailedReadEndsThePhaseToo) {
  const std::string path = TestPath();
  std::ofstream(path, std::ios::trunc) << "t,acc_1\n0,1\n0.001,x\n";
  std::ostringstream out;
  double now = 0.0;
  ProgressMeter meter(&out, Ticking(&now));
  TrialReadOptions options;
  options.progress = &meter;
  EXPECT_FALSE(ReadTrial(path, options, nullptr).ok());
  EXPECT_FALSE(meter.active());
  EXPECT_EQ(out.str().back(), '\n');
}

// Rows of equal length: the estimate from the first chunk is the row count (to the
// rounding of one row); rows of varying length: within the variation of the mean row
// length over the part read; exact at the end either way.
TEST(TrialReadProgress, StreamEstimatesTheFrameCount) {
  for (const bool wide : {false, true}) {
    const size_t rows = 100000;
    const std::string path = WriteTrial(rows, wide);
    StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(path, {});
    ASSERT_TRUE(stream.ok()) << stream.status().message();
    Trial chunk;
    StatusOr<size_t> n = (*stream)->Next(10000, &chunk);
    ASSERT_TRUE(n.ok());
    // Rows lengthen as t gains digits (0.001 → 99.999); the estimate from the first
    // tenth is low by at most that growth: < 15 % here.
    const double estimate = static_cast<double>((*stream)->EstimatedFrames());
    EXPECT_GT(estimate, 0.85 * rows) << wide;
    EXPECT_LT(estimate, 1.15 * rows) << wide;
    while (*n > 0) {
      n = (*stream)->Next(10000, &chunk);
      ASSERT_TRUE(n.ok());
    }
    EXPECT_EQ((*stream)->EstimatedFrames(), rows) << wide;
  }
}

}  // namespace
}  // namespace shct
