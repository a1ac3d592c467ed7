// Tests of the trial CSV reader, stream and writer (SPEC §5.1, io/trial_csv.h).
//
// Every validation test reads the same text four ways — ReadTrialCsv on a file,
// ParseTrialCsv in memory, TrialCsvStream in chunks of 3 frames, and TrialCsvStream's
// blocks (io/trial_block.h: reads of 1 byte, 64 bytes and the default, the blocks
// decoded last first, checked in file order) — and requires them to agree exactly
// (message, values, warnings, rate), then checks the message against the file:line:col
// worked out by hand from the text of the test.

#include "io/trial_csv.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace shct {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::string TestPath(const std::string& suffix = ".csv") {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "shct_" + info->test_suite_name() + "_" + info->name() +
         suffix;
}

std::string WriteTemp(const std::string& content, const std::string& suffix = ".csv") {
  const std::string path = TestPath(suffix);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  return path;
}

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

std::string Num(double v) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof(buf), v).ptr);
}

// n rows "t,<rest(k)>" with t = k·dt.
std::string Rows(size_t n, double dt, const std::function<std::string(size_t)>& rest) {
  std::string s;
  for (size_t k = 0; k < n; ++k)
    s += Num(static_cast<double>(k) * dt) + "," + rest(k) + "\n";
  return s;
}

bool SameValue(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

void ExpectSameTrial(const Trial& a, const Trial& b, const std::string& what) {
  EXPECT_EQ(a.names, b.names) << what;
  ASSERT_EQ(a.columns.size(), b.columns.size()) << what;
  for (size_t k = 0; k < a.columns.size(); ++k) {
    ASSERT_EQ(a.columns[k].size(), b.columns[k].size()) << what << " " << a.names[k];
    for (size_t i = 0; i < a.columns[k].size(); ++i)
      ASSERT_TRUE(SameValue(a.columns[k][i], b.columns[k][i]))
          << what << " " << a.names[k] << "[" << i << "]";
  }
}

std::vector<std::string> Messages(const Warnings& w) {
  std::vector<std::string> m;
  for (const Warning& x : w) m.push_back(x.message);
  return m;
}

struct Result {
  StatusOr<Trial> trial = Status::Error("not read");
  Warnings warnings;
  std::string path;
  std::string message() const { return trial.ok() ? "" : trial.status().message(); }
};

// The trial at `path` read through TrialCsvStream::Blocks(block_bytes): every block
// read first, then decoded from the last to the first (as threads may, a later block
// before an earlier one), then checked in file order up to the first error; the
// decoded rows concatenated. *rate: the stream's rate at the end; *count: the blocks.
StatusOr<Trial> ReadInBlocks(const std::string& path,
                             const TrialReadOptions& options,
                             size_t block_bytes,
                             Warnings* warnings,
                             double* rate,
                             size_t* count) {
  StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(path, options);
  if (!stream.ok()) return stream.status();
  TrialBlockReader* blocks = (*stream)->Blocks(block_bytes);
  std::vector<TrialBlock> read;
  for (;;) {
    read.emplace_back();
    StatusOr<bool> more = blocks->Read(&read.back());
    if (!more.ok()) return more.status();
    if (!*more) {
      read.pop_back();
      break;
    }
  }
  EXPECT_TRUE(!read.empty() && read.front().head) << path;
  *count = read.size();
  std::vector<Trial> chunks(read.size());
  std::vector<size_t> frames(read.size());
  for (size_t i = read.size(); i-- > 0;) {
    frames[i] = blocks->Decode(&read[i], &chunks[i]);
    EXPECT_EQ(frames[i], read[i].frames);
    EXPECT_EQ(chunks[i].frames(), frames[i]);
  }
  Trial all;
  all.names = (*stream)->names();
  all.columns.resize(all.names.size());
  for (size_t i = 0; i < read.size(); ++i) {
    SHCT_RETURN_IF_ERROR(blocks->Check(read[i], chunks[i]));
    EXPECT_EQ(chunks[i].names, all.names);
    for (size_t k = 0; k < all.columns.size(); ++k)
      all.columns[k].insert(all.columns[k].end(), chunks[i].columns[k].begin(),
                            chunks[i].columns[k].begin() + frames[i]);
  }
  SHCT_RETURN_IF_ERROR(blocks->Finish());
  *warnings = (*stream)->TakeWarnings();
  *rate = (*stream)->sample_rate_hz();
  return all;
}

// Reads `content` four ways and checks they agree; returns the ReadTrialCsv result.
Result ReadAllWays(const std::string& content, const TrialReadOptions& options = {}) {
  Result r;
  r.path = WriteTemp(content);
  r.trial = ReadTrialCsv(r.path, options, &r.warnings);

  Warnings parsed_warnings;
  StatusOr<Trial> parsed = ParseTrialCsv(content, r.path, options, &parsed_warnings);
  EXPECT_EQ(parsed.ok(), r.trial.ok());
  EXPECT_EQ(parsed.status().message(), r.trial.status().message());
  EXPECT_EQ(Messages(parsed_warnings), Messages(r.warnings));
  if (parsed.ok() && r.trial.ok()) {
    ExpectSameTrial(*parsed, *r.trial, "ParseTrialCsv");
    EXPECT_EQ(parsed->sample_rate_hz, r.trial->sample_rate_hz);
  }

  StatusOr<std::unique_ptr<TrialCsvStream>> stream =
      TrialCsvStream::Open(r.path, options);
  Status stream_status = stream.status();
  Trial streamed;
  if (stream.ok()) {
    streamed.names = (*stream)->names();
    streamed.columns.resize(streamed.names.size());
    Trial chunk;
    for (;;) {
      StatusOr<size_t> n = (*stream)->Next(3, &chunk);
      if (!n.ok()) {
        stream_status = n.status();
        break;
      }
      if (*n == 0) break;
      EXPECT_LE(*n, 3u);
      EXPECT_EQ(chunk.frames(), *n);
      EXPECT_EQ(chunk.names, streamed.names);
      for (size_t k = 0; k < chunk.columns.size(); ++k)
        streamed.columns[k].insert(streamed.columns[k].end(), chunk.columns[k].begin(),
                                   chunk.columns[k].end());
    }
    if (stream_status.ok()) {
      EXPECT_EQ(Messages((*stream)->TakeWarnings()), Messages(r.warnings));
    }
  }
  EXPECT_EQ(stream_status.message(), r.trial.status().message());
  if (stream_status.ok() && r.trial.ok()) ExpectSameTrial(streamed, *r.trial, "stream");

  for (size_t block_bytes : {size_t{1}, size_t{64}, kTrialBlockBytes}) {
    const std::string what = "blocks of " + std::to_string(block_bytes) + " bytes";
    Warnings block_warnings;
    double rate = 0.0;
    size_t count = 0;
    StatusOr<Trial> blocks =
        ReadInBlocks(r.path, options, block_bytes, &block_warnings, &rate, &count);
    EXPECT_EQ(blocks.status().message(), r.trial.status().message()) << what;
    if (blocks.ok() && r.trial.ok()) {
      // Reads of 1 byte grow to the first line end: a block is a few rows at most.
      const size_t after_head =
          r.trial->frames() - std::min<size_t>(r.trial->frames(), 65);
      if (block_bytes == 1) EXPECT_GE(count, 1 + after_head / 8) << what;
      ExpectSameTrial(*blocks, *r.trial, what);
      EXPECT_EQ(Messages(block_warnings), Messages(r.warnings)) << what;
      EXPECT_EQ(rate, r.trial->sample_rate_hz) << what;
    }
  }
  return r;
}

// ---------------------------------------------------------------------------------
// Accepted input

TEST(TrialCsvTest, ReadsColumnsInFileOrderWithValues) {
  const Result r = ReadAllWays(
      "t,acc_2,acc_1,gyro_1,enc_1,H1_x\n"
      "0,1.5,2.5,+0.25,-90,100\n"
      "0.5, 1e-3 ,-0,2.5E2,45.125,\n"
      "1,2,3,4,5,nan\n");
  ASSERT_TRUE(r.trial.ok()) << r.message();
  const Trial& t = *r.trial;
  EXPECT_EQ(t.path, r.path);
  EXPECT_THAT(t.names, ElementsAre("t", "acc_2", "acc_1", "gyro_1", "enc_1", "H1_x"));
  ASSERT_EQ(t.frames(), 3u);
  // Values are decimal literals converted exactly as the compiler converts them.
  EXPECT_THAT(t.Column("t"), ElementsAre(0.0, 0.5, 1.0));
  EXPECT_THAT(t.Column("acc_2"), ElementsAre(1.5, 1e-3, 2.0));
  EXPECT_THAT(t.Column("acc_1"), ElementsAre(2.5, -0.0, 3.0));
  EXPECT_TRUE(std::signbit(t.Column("acc_1")[1]));
  EXPECT_THAT(t.Column("gyro_1"), ElementsAre(0.25, 250.0, 4.0));
  EXPECT_THAT(t.Column("enc_1"), ElementsAre(-90.0, 45.125, 5.0));
  EXPECT_EQ(t.Column("H1_x")[0], 100.0);
  EXPECT_TRUE(std::isnan(t.Column("H1_x")[1]));  // empty field = gap
  EXPECT_TRUE(std::isnan(t.Column("H1_x")[2]));  // NaN = gap
  // dt = 0.5 s exactly, so the rate is exactly 2 Hz.
  EXPECT_EQ(t.sample_rate_hz, 2.0);
  // Frame 1 is at a rail in three channels: 1e-3 V and −0 V are within 1 mV of 0 V,
  // 250 V is beyond 5 V. H1 is unseen from frame 0 (t = 0) to the end (t = 1 s), more
  // than 0.1 s. Saturation comes first, in column order, then gaps.
  EXPECT_THAT(Messages(r.warnings),
              ElementsAre(r.path + ": acc_2 saturated at 0 V in frames 1",
                          r.path + ": acc_1 saturated at 0 V in frames 1",
                          r.path + ": gyro_1 saturated at 5 V in frames 1",
                          r.path + ": marker H1 missing for longer than 0.1 s in frames "
                                   "1\u20132"));
}

TEST(TrialCsvTest, SampleRateIsOneOverMeanInterval) {
  // 1001 frames over 0.9765625 s (dt = 1/1024 s, exact in binary) → 1024 Hz exactly.
  const Result r =
      ReadAllWays("t,acc_1\n" + Rows(1001, 1.0 / 1024, [](size_t) { return "2.5"; }));
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_EQ(r.trial->frames(), 1001u);
  EXPECT_EQ(r.trial->sample_rate_hz, 1024.0);
}

TEST(TrialCsvTest, CommentsBeforeHeaderCrlfBomAndBlankLines) {
  const Result r = ReadAllWays(
      "\xEF\xBB\xBF# helmet 3, day 2\r\n"
      "#\r\n"
      "\r\n"
      "\"t\", acc_1 \r\n"
      "0,1.5\r\n"
      "\r\n"
      "0.25,2.5\r\n"
      "0.5,3.5");  // no line ending at the end
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(r.trial->names, ElementsAre("t", "acc_1"));
  EXPECT_THAT(r.trial->Column("acc_1"), ElementsAre(1.5, 2.5, 3.5));
  EXPECT_EQ(r.trial->sample_rate_hz, 4.0);  // dt = 0.25 s exactly
}

TEST(TrialCsvTest, LineNumbersCountCommentsAndCrlf) {
  // Lines 1–2 comments, 3 header, 4–5 rows, 6 the bad row "2,1," whose extra ',' is
  // character 4.
  const Result r = ReadAllWays("# a\r\n# b\r\nt,acc_1\r\n0,1\r\n1,1\r\n2,1,\r\n");
  EXPECT_EQ(r.message(), r.path + ":6:4: expected 2 fields as in the header, found 3");
}

TEST(TrialCsvTest, IgnoredColumnsCanBeSkippedSilently) {
  TrialReadOptions options;
  options.wanted_columns = {"enc_1"};
  options.warn_ignored_columns = false;
  const Result r = ReadAllWays(
      "t,acc_1,enc_1\n"
      "0,1,3\n"
      "1,2,7\n",
      options);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(r.trial->names, ElementsAre("t", "enc_1"));
  EXPECT_TRUE(r.warnings.empty());
}

TEST(TrialCsvTest, WantedColumnsKeepTimeAndRequiredAndWarnOnceAboutTheRest) {
  TrialReadOptions options;
  options.wanted_columns = {"acc_1", "absent"};
  options.required_columns = {"enc_1"};
  // `foo` holds text: skipped columns are counted, not parsed.
  const Result r = ReadAllWays(
      "foo,t,acc_1,H1_x,enc_1,acc_2\n"
      "x,0,1,2,3,4\n"
      "y,1,2,6,7,8\n",
      options);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(r.trial->names, ElementsAre("t", "acc_1", "enc_1"));
  EXPECT_THAT(r.trial->Column("enc_1"), ElementsAre(3.0, 7.0));
  EXPECT_THAT(Messages(r.warnings),
              ElementsAre(r.path + ": ignoring unknown column(s) foo, H1_x, acc_2"));
}

TEST(TrialCsvTest, NoIgnoredWarningWhenKeepingAll) {
  const Result r = ReadAllWays("t,foo\n0,1\n1,2\n");
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(r.trial->names, ElementsAre("t", "foo"));
  EXPECT_TRUE(r.warnings.empty());
}

TEST(TrialCsvTest, JitterWithinToleranceIsAccepted) {
  // Frame 80 moved by 1/2^17 s = 0.78% of dt = 1/1024 s, below the 1% default.
  const double dt = 1.0 / 1024;
  std::string rows;
  for (size_t k = 0; k < 100; ++k)
    rows += Num(k * dt + (k == 80 ? 1.0 / 131072 : 0.0)) + ",1\n";
  const Result r = ReadAllWays("t,acc_1\n" + rows);
  EXPECT_TRUE(r.trial.ok()) << r.message();
}

TEST(TrialCsvTest, InfiniteToleranceAcceptsIrregularSampling) {
  TrialReadOptions options;
  options.max_time_jitter = std::numeric_limits<double>::infinity();
  const Result r = ReadAllWays("t,acc_1\n0,1\n1,1\n1.5,1\n10,1\n", options);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  // The least-squares slope of t on k = 0…3: Σ(k − 1.5)(t − 3.125) / Σ(k − 1.5)² =
  // (4.6875 + 1.0625 − 0.8125 + 10.3125) / 5 = 3.05 s, so 1/3.05 Hz.
  EXPECT_DOUBLE_EQ(r.trial->sample_rate_hz, 1 / 3.05);
}

// ---------------------------------------------------------------------------------
// Rejected input, each with its location worked out from the text

TEST(TrialCsvTest, MissingFile) {
  const std::string path = TestPath();
  std::remove(path.c_str());
  Warnings w;
  EXPECT_EQ(ReadTrialCsv(path, {}, &w).status().message(),
            path + ": cannot open (No such file or directory)");
  EXPECT_EQ(TrialCsvStream::Open(path, {}).status().message(),
            path + ": cannot open (No such file or directory)");
}

TEST(TrialCsvTest, EmptyFile) {
  const Result r = ReadAllWays("");
  EXPECT_EQ(
      r.message(),
      r.path + ":1:1: expected a header row of column names, found the end of the file");
}

TEST(TrialCsvTest, OnlyComments) {
  const Result r = ReadAllWays("# one\n# two\n");
  EXPECT_EQ(
      r.message(),
      r.path + ":3:1: expected a header row of column names, found the end of the file");
}

TEST(TrialCsvTest, HeaderOnly) {
  const Result r = ReadAllWays("t,acc_1\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":2:1: expected at least 2 frames (rows after the header) to "
                "derive the sample rate from t, found 0");
}

TEST(TrialCsvTest, SingleFrame) {
  const Result r = ReadAllWays("# c\nt,acc_1\n0,1\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":4:1: expected at least 2 frames (rows after the header) to "
                "derive the sample rate from t, found 1");
}

TEST(TrialCsvTest, RowWithTooFewFields) {
  // Line 3 "0.001,1" has 7 characters: the missing field is expected at column 8.
  const Result r = ReadAllWays("t,acc_1,acc_2\n0,1,2\n0.001,1\n0.002,1,2\n");
  EXPECT_EQ(r.message(), r.path + ":3:8: expected 3 fields as in the header, found 2");
}

TEST(TrialCsvTest, RowWithTooManyFields) {
  // Line 3 "0.001,1,2,3": the extra ',' is character 10.
  const Result r = ReadAllWays("t,acc_1,acc_2\n0,1,2\n0.001,1,2,3\n");
  EXPECT_EQ(r.message(), r.path + ":3:10: expected 3 fields as in the header, found 4");
}

TEST(TrialCsvTest, TooManyFieldsAfterSkippedLastColumn) {
  TrialReadOptions options;
  options.wanted_columns = {"acc_1"};
  const Result r = ReadAllWays("t,acc_1,foo\n0,1,a\n1,1,b,c\n", options);
  EXPECT_EQ(r.message(), r.path + ":3:6: expected 3 fields as in the header, found 4");
}

TEST(TrialCsvTest, TruncatedLastRow) {
  // The file stops in the middle of line 4: "0.002,1" (7 characters), no line ending.
  const Result r = ReadAllWays("t,acc_1,acc_2\n0,1,2\n0.001,1,2\n0.002,1");
  EXPECT_EQ(r.message(), r.path + ":4:8: expected 3 fields as in the header, found 2");
}

TEST(TrialCsvTest, NonNumericCell) {
  // "0.001,abc,2": the field of acc_1 starts at character 7.
  const Result r = ReadAllWays("t,acc_1,acc_2\n0,1,2\n0.001,abc,2\n");
  EXPECT_EQ(r.message(),
            r.path + ":3:7: expected a number in column 'acc_1' (field 2), found 'abc'");
}

TEST(TrialCsvTest, NumberWithTrailingGarbage) {
  const Result r = ReadAllWays("t,acc_1,acc_2\n0,1,2\n0.001,2,1.5V\n");
  EXPECT_EQ(r.message(),
            r.path + ":3:9: expected a number in column 'acc_2' (field 3), found '1.5V'");
}

TEST(TrialCsvTest, NumberOutOfRange) {
  const Result r = ReadAllWays("t,acc_1\n0,1\n1,1e999\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":3:3: expected a number within the range of double in column "
                "'acc_1' (field 2), found '1e999'");
}

TEST(TrialCsvTest, NaNInSensorChannel) {
  const Result r = ReadAllWays("t,acc_1,acc_2\n0,1,2\n0.001,1,NaN\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":3:9: expected a finite number in column 'acc_2' (field 3), "
                "found 'NaN' (only marker coordinates may have gaps)");
}

TEST(TrialCsvTest, EmptyFieldInGyro) {
  const Result r = ReadAllWays("t,gyro_1,acc_2\n0,1,2\n0.001,,2\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":3:7: expected a finite number in column 'gyro_1' (field 2), "
                "found an empty field (only marker coordinates may have gaps)");
}

TEST(TrialCsvTest, EmptyTime) {
  const Result r = ReadAllWays("t,acc_1\n0,1\n,1\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":3:1: expected a finite number in column 't' (field 1), found "
                "an empty field (only marker coordinates may have gaps)");
}

TEST(TrialCsvTest, NaNInEncoder) {
  const Result r = ReadAllWays("t,enc_1\n0,1\n0.5,nan\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":3:5: expected a finite number in column 'enc_1' (field 2), "
                "found 'nan' (only marker coordinates may have gaps)");
}

TEST(TrialCsvTest, InfinityInMarker) {
  const Result r = ReadAllWays("t,H1_x\n0,1\n0.5,inf\n");
  EXPECT_EQ(r.message(), r.path +
                             ":3:5: expected a finite number or a gap (empty or NaN) in "
                             "column 'H1_x' (field 2), found 'inf'");
}

TEST(TrialCsvTest, FiniteColumnsOverrideMarkerGaps) {
  TrialReadOptions options;
  options.finite_columns = {"a_x"};
  const Result r = ReadAllWays("t,a_x\n0,1\n0.5,\n", options);
  EXPECT_EQ(r.message(),
            r.path +
                ":3:5: expected a finite number in column 'a_x' (field 2), "
                "found an empty field (only marker coordinates may have gaps)");
}

TEST(TrialCsvTest, DuplicatedColumnName) {
  // Header "t,acc_1,acc_1": the second acc_1 starts at character 9.
  const Result r = ReadAllWays("t,acc_1,acc_1\n0,1,2\n1,1,2\n");
  EXPECT_EQ(r.message(),
            r.path + ":1:9: duplicated column name 'acc_1' (first as field 2)");
}

TEST(TrialCsvTest, ControlCharactersInMessagesAreMasked) {
  // Messages stay on one line: a '\r' inside a field is shown as '?'.
  const Result r = ReadAllWays("t,a\rb,a\rb\n0,1,2\n1,1,2\n");
  EXPECT_EQ(r.message(),
            r.path + ":1:7: duplicated column name 'a?b' (first as field 2)");
  const Result v = ReadAllWays("t,acc_1\n0,1\n1,x\ry\n");
  EXPECT_EQ(v.message(),
            v.path + ":3:3: expected a number in column 'acc_1' (field 2), found 'x?y'");
}

TEST(TrialCsvTest, EmptyColumnName) {
  const Result r = ReadAllWays("# c\nt,,acc_1\n0,1,2\n1,1,2\n");
  EXPECT_EQ(r.message(), r.path + ":2:3: expected a column name, found an empty field");
}

TEST(TrialCsvTest, MissingRequiredColumns) {
  TrialReadOptions options;
  options.required_columns = {"acc_1", "acc_2", "enc_1"};
  const Result r = ReadAllWays("# c\nt,acc_1\n0,1\n1,1\n", options);
  EXPECT_EQ(r.message(), r.path + ":2:1: missing required column(s) acc_2, enc_1");
}

TEST(TrialCsvTest, MissingTime) {
  const Result r = ReadAllWays("time,acc_1\n0,1\n1,1\n");
  EXPECT_EQ(r.message(), r.path + ":1:1: missing column 't' (time, s)");
}

TEST(TrialCsvTest, TimeNotStrictlyIncreasing) {
  const Result r = ReadAllWays("t,acc_1\n0,1\n0.25,1\n0.25,1\n");
  EXPECT_EQ(r.message(), r.path +
                             ":4:1: repeated timestamp: t = 0.250 s at frame 2, the same "
                             "as frame 1; expected t strictly increasing");
}

TEST(TrialCsvTest, TimeGoingBackAfterManyFrames) {
  // Past the first 64 intervals the check is immediate: frame 100 on line 102.
  std::string rows = Rows(100, 0.25, [](size_t) { return "1"; });
  const Result r = ReadAllWays("t,acc_1\n" + rows + "3,1\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":102:1: timestamps go backwards: t = 3.000 s at frame 100 is "
                "21.8 s before t = 24.750 s of frame 99; expected t strictly "
                "increasing");
}

TEST(TrialCsvTest, TimeIntervalMustBeFinite) {
  const Result r = ReadAllWays("t,acc_1\n-1e308,1\n1e308,1\n");
  EXPECT_EQ(r.message(),
            r.path +
                ":3:1: expected a finite sampling interval, found t = 1e+308 s "
                "at frame 1 after t = -1e+308 s");
}

TEST(TrialCsvTest, SampleRateOfAHugeButFiniteSpan) {
  // Intervals of 1e308 s are finite, their sum is not: the mean is still 1e308 s.
  TrialReadOptions options;
  options.max_time_jitter = std::numeric_limits<double>::infinity();
  const Result r = ReadAllWays("t\n-1e308\n0\n1e308\n", options);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_DOUBLE_EQ(r.trial->sample_rate_hz, 1e-308);  // within rounding of 1/1e308
}

// dt = 1/1024 s and a shift of 1/32768 s are exact in binary: the grid of the frames
// before the shifted one is exact, so it is 1/32768 s = 30.5 µs = 3.125 % of the
// nominal 1/1024 s = 976.6 µs off it.
std::string JitteryRows(size_t n, size_t shifted) {
  std::string rows;
  for (size_t k = 0; k < n; ++k)
    rows += Num(k / 1024.0 + (k == shifted ? 1.0 / 32768 : 0.0)) + ",1\n";
  return rows;
}

TEST(TrialCsvTest, JitterBeyondTolerance) {
  // Frame 80 is on line 82 (header on line 1). The tolerance of the former check, 1 %.
  TrialReadOptions options;
  options.max_time_jitter = 0.01;
  const Result r = ReadAllWays("t,acc_1\n" + JitteryRows(100, 80), options);
  EXPECT_EQ(
      r.message(),
      r.path +
          ":82:1: timestamp off the uniform grid: t = 0.07816 s at frame 80 is "
          "30.5 \u00b5s (3.1 % of an interval) later than the grid of the frames before "
          "it predicts (nominal 976.6 \u00b5s); expected within \u00b11.0 % of an "
          "interval (max_time_jitter = 0.01); stamping jitter beyond the tolerance, or a "
          "change of rate?");
}

TEST(TrialCsvTest, JitterAmongTheFirstFramesPointsAtItsOwnLine) {
  // Frame 10 is checked once the grid is known (fitted to the first 65 frames), but the
  // message still points at its line, 13 (comment on line 1, header on line 2).
  TrialReadOptions options;
  options.max_time_jitter = 0.01;
  const Result r = ReadAllWays("# c\nt,acc_1\n" + JitteryRows(100, 10), options);
  EXPECT_THAT(r.message(), HasSubstr(r.path + ":13:1: timestamp off the uniform grid: "
                                              "t = 0.00980 s at frame 10 is "));
}

TEST(TrialCsvTest, JitterInAShortTrialIsCheckedAtTheEnd) {
  // 6 intervals: 0.25 s ×5 and 0.5 s. Median 0.25 s; frame 6 (line 8) is 2 intervals
  // after frame 5: a lost sample.
  const Result r =
      ReadAllWays("t,acc_1\n0,1\n0.25,1\n0.5,1\n0.75,1\n1,1\n1.25,1\n1.75,1\n");
  EXPECT_EQ(
      r.message(),
      r.path +
          ":8:1: gap in the timestamps: t = 1.750 s at frame 6 is 2.00 intervals after "
          "the previous sample (nominal 250.0 ms); expected one interval, each timestamp "
          "within \u00b125.0 % of an interval of the uniform grid (max_time_jitter = "
          "0.25); missing samples (or a lower rate)?");
}

TEST(TrialCsvTest, InvalidOptions) {
  TrialReadOptions options;
  options.rail_low_v = 5;
  options.rail_high_v = 0;
  const Result r = ReadAllWays("t\n0\n1\n", options);
  EXPECT_EQ(r.message(), "trial options: rail_low_v (5) must be below rail_high_v (0)");
}

TEST(TrialCsvTest, ReadTrialPicksTheReaderByExtension) {
  const std::string csv = WriteTemp("t,acc_1\n0,1\n1,2\n", ".CSV");
  Warnings w;
  StatusOr<Trial> t = ReadTrial(csv, {}, &w);
  ASSERT_TRUE(t.ok()) << t.status().message();
  EXPECT_THAT(t->Column("acc_1"), ElementsAre(1.0, 2.0));
  const std::string txt = WriteTemp("t,acc_1\n0,1\n1,2\n", ".txt");
  EXPECT_EQ(ReadTrial(txt, {}, &w).status().message(),
            txt +
                ": expected a trial file: CSV (.csv), MATLAB (.mat) or C3D (.c3d, or any "
                "file with the C3D signature)");
}

// ---------------------------------------------------------------------------------
// Warnings

TEST(TrialCsvTest, SaturationReportedWithFrameRanges) {
  // acc_3 at the 5 V rail in frames 120–180 and 300–301 (4.9995 V is within the 1 mV
  // margin, 4.998 V is not), at the 0 V rail in frame 5; gyro_1 never.
  const std::string rows = Rows(400, 0.001, [](size_t k) {
    std::string acc3 = "2.5";
    if ((k >= 120 && k <= 180) || k == 300) acc3 = "5";
    if (k == 301) acc3 = "4.9995";
    if (k == 302) acc3 = "4.998";
    if (k == 5) acc3 = "0.0005";
    return acc3 + ",2.5";
  });
  const Result r = ReadAllWays("t,acc_3,gyro_1\n" + rows);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(
      Messages(r.warnings),
      ElementsAre(
          r.path + ": acc_3 saturated at 0 V in frames 5",
          r.path + ": acc_3 saturated at 5 V in frames 120\u2013180, 300\u2013301"));
}

TEST(TrialCsvTest, SaturationAtTheLastFrameAndCustomRails) {
  TrialReadOptions options;
  options.rail_low_v = -10;
  options.rail_high_v = 10;
  const Result r = ReadAllWays("t,gyro_2\n0,0\n1,0\n2,10\n3,10\n", options);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(Messages(r.warnings),
              ElementsAre(r.path + ": gyro_2 saturated at 10 V in frames 2\u20133"));
}

TEST(TrialCsvTest, ManySaturationRunsAreSummarised) {
  // Every even frame of 40 at the rail: 20 runs, the first 10 listed.
  const Result r = ReadAllWays(
      "t,acc_1\n" + Rows(40, 0.001, [](size_t k) { return k % 2 == 0 ? "5" : "3"; }));
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(
      Messages(r.warnings),
      ElementsAre(r.path +
                  ": acc_1 saturated at 5 V in frames 0, 2, 4, 6, 8, 10, 12, 14, 16, "
                  "18 and 10 more (20 frames in all)"));
}

TEST(TrialCsvTest, LongMarkerGapsReportedWithFrameRanges) {
  // dt = 1/128 s. H1 is missing in frames 20–35 (seen at 19 and 36: 17/128 = 0.133 s),
  // 50–52 (4/128 = 0.031 s, short) and 85–99 (from frame 84 to the end, frame 99:
  // 15/128 = 0.117 s). H2 is missing only in frame 0 (0 s). Default threshold 0.1 s.
  const std::string rows = Rows(100, 1.0 / 128, [](size_t k) {
    const bool gap = (k >= 20 && k <= 35) || (k >= 50 && k <= 52) || k >= 85;
    // H1_y alone is empty in 20–35: one coordinate is enough to make a gap.
    std::string h1 = gap ? (k <= 35 ? "1,,3" : "NaN,NaN,NaN") : "1,2,3";
    return h1 + "," + (k == 0 ? "" : "4") + ",5,6";
  });
  const Result r = ReadAllWays("t,H1_x,H1_y,H1_z,H2_x,H2_y,H2_z\n" + rows);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(Messages(r.warnings),
              ElementsAre(r.path + ": marker H1 missing for longer than 0.1 s in frames "
                                   "20\u201335, 85\u201399"));
  EXPECT_TRUE(std::isnan(r.trial->Column("H1_y")[20]));
  EXPECT_EQ(r.trial->Column("H1_x")[20], 1.0);
}

TEST(TrialCsvTest, MarkerGapAtTheStart) {
  // Missing from frame 0 to 29 (first seen at frame 30: 30 × 0.01 s − 0 = 0.3 s).
  const Result r =
      ReadAllWays("t,M_x\n" + Rows(50, 0.01, [](size_t k) { return k < 30 ? "" : "7"; }));
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_THAT(Messages(r.warnings),
              ElementsAre(r.path + ": marker M missing for longer than 0.1 s in frames "
                                   "0\u201329"));
}

// ---------------------------------------------------------------------------------
// Stream

TEST(TrialCsvStreamTest, ChunksCoverTheFileAndErrorsKeepFileLines) {
  // 10000 frames at 1 kHz, one non-numeric cell on frame 9000 (line 9004: two comment
  // lines, the header, then frame k on line k + 4).
  std::string rows = Rows(10000, 0.001, [](size_t k) {
    return k == 9000 ? std::string("oops") : Num(k * 0.5);
  });
  const std::string path = WriteTemp("# a\n# b\nt,acc_1\n" + rows);
  StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(path, {});
  ASSERT_TRUE(stream.ok()) << stream.status().message();
  // t = k·0.001 is printed rounded to the nearest double: the intervals are off by a
  // few 1e-17 s at most, i.e. the rate by a few 1e-11 Hz.
  EXPECT_NEAR((*stream)->sample_rate_hz(), 1000.0, 1e-9);
  Trial chunk;
  size_t frames = 0;
  Status error;
  for (;;) {
    StatusOr<size_t> n = (*stream)->Next(1000, &chunk);
    if (!n.ok()) {
      error = n.status();
      break;
    }
    ASSERT_GT(*n, 0u);
    for (size_t i = 0; i < *n; ++i)
      ASSERT_EQ(chunk.Column("acc_1")[i], (frames + i) * 0.5);
    frames += *n;
  }
  EXPECT_EQ(frames, 9000u);  // the first 9 chunks; the tenth fails
  EXPECT_EQ(error.message(),
            path + ":9004:" + std::to_string(Num(9000 * 0.001).size() + 2) +
                ": expected a number in column 'acc_1' (field 2), found 'oops'");
  // The error is sticky.
  EXPECT_EQ((*stream)->Next(10, &chunk).status().message(), error.message());
}

TEST(TrialCsvStreamTest, WarningsAsTheyAreFound) {
  const std::string path = WriteTemp("t,acc_1,x\n" + Rows(300, 0.001, [](size_t k) {
                                       return k >= 100 && k < 110 ? "5,0" : "1,0";
                                     }));
  TrialReadOptions options;
  options.wanted_columns = {"acc_1"};
  StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(path, options);
  ASSERT_TRUE(stream.ok()) << stream.status().message();
  Trial chunk;
  ASSERT_EQ(*(*stream)->Next(105, &chunk), 105u);
  // The run 100–109 is still open; only the ignored column is known.
  EXPECT_THAT(Messages((*stream)->TakeWarnings()),
              ElementsAre(path + ": ignoring unknown column(s) x"));
  ASSERT_EQ(*(*stream)->Next(1000, &chunk), 195u);
  EXPECT_THAT(Messages((*stream)->TakeWarnings()),
              ElementsAre(path + ": acc_1 saturated at 5 V in frames 100\u2013109"));
  EXPECT_EQ(*(*stream)->Next(1000, &chunk), 0u);
  EXPECT_EQ(chunk.frames(), 0u);
  EXPECT_TRUE((*stream)->TakeWarnings().empty());
}

// ---------------------------------------------------------------------------------
// Blocks (io/trial_block.h): ReadAllWays reads every text in blocks too; these trials
// are long enough for many blocks (of 1 byte, 64 bytes) and hold what a block boundary
// could break.

// 3000 frames at 1 kHz (line k + 3 holds frame k: a comment, the header) with CRLF on
// odd frames, a blank line (spaces) after every 97th, spaces and '+' around numbers,
// acc_1 at the 5 V rail in frames 300–420, marker H1 missing (NaN, or empty fields) in
// frames 500–899 (0.4 s), a skipped column, and no line end after the last row.
std::string AwkwardTrial() {
  std::string s = "# an awkward trial\r\nt,acc_1,skip,H1_x,H1_y,H1_z\n";
  for (size_t k = 0; k < 3000; ++k) {
    const std::string acc = k >= 300 && k <= 420 ? " 5 " : "+" + Num(1.0 + 1e-4 * k);
    const bool gap = k >= 500 && k < 900;
    const std::string h1 = !gap ? Num(0.5 * k) + ", 2,3" : k % 2 ? "NaN,,1" : ",,";
    s += Num(k * 0.001) + "," + acc + ",x y," + h1;
    if (k + 1 < 3000) s += k % 2 ? "\r\n" : "\n";
    if (k % 97 == 96) s += "  \t \n";
  }
  return s;
}

TEST(TrialCsvBlocksTest, AwkwardTextReadsAsRowByRow) {
  TrialReadOptions options;
  options.wanted_columns = {"acc_1", "H1_x", "H1_y", "H1_z"};
  const Result r = ReadAllWays(AwkwardTrial(), options);
  ASSERT_TRUE(r.trial.ok()) << r.message();
  ASSERT_EQ(r.trial->frames(), 3000u);
  EXPECT_EQ(r.trial->Column("acc_1")[2999], 1.0 + 1e-4 * 2999);
  EXPECT_TRUE(std::isnan(r.trial->Column("H1_y")[700]));
  EXPECT_THAT(Messages(r.warnings),
              ElementsAre(r.path + ": ignoring unknown column(s) skip",
                          r.path + ": acc_1 saturated at 5 V in frames 300\u2013420",
                          r.path + ": marker H1 missing for longer than 0.1 s in frames "
                                   "500\u2013899"));
}

TEST(TrialCsvBlocksTest, ALineLongerThanTheReadGrowsTheBlock) {
  // Rows of ~2.4 kB (200 columns) read 64 bytes and 1 byte at a time (ReadAllWays).
  std::string header = "t";
  for (int c = 0; c < 200; ++c) header += ",acc_" + std::to_string(c + 1);
  const Result r = ReadAllWays(header + "\n" + Rows(150, 0.01, [](size_t k) {
                                 std::string row = Num(1.0 + 1e-3 * k);
                                 for (int c = 1; c < 200; ++c) row += ",1.234567890";
                                 return row;
                               }));
  ASSERT_TRUE(r.trial.ok()) << r.message();
  EXPECT_EQ(r.trial->frames(), 150u);
  EXPECT_EQ(r.trial->Column("acc_1")[149], 1.0 + 1e-3 * 149);
}

TEST(TrialCsvBlocksTest, TheFirstBadRowOfTheFileIsReportedWhicheverIsDecodedFirst) {
  // Two bad rows: frame 1200 (line 1203) and frame 2500; ReadAllWays decodes the blocks
  // last first, so with small blocks the later one is found first and must wait.
  const std::string text = "# c\nt,acc_1\n" + Rows(3000, 0.001, [](size_t k) {
                             return k == 1200   ? std::string("1.2.3")
                                    : k == 2500 ? std::string("zz")
                                                : Num(0.5 + 1e-4 * k);
                           });
  const Result r = ReadAllWays(text);
  EXPECT_EQ(r.message(), r.path + ":1203:" + std::to_string(Num(1.2).size() + 2) +
                             ": expected a number in column 'acc_1' (field 2), found "
                             "'1.2.3'");
}

TEST(TrialCsvBlocksTest, ATimestampOffItsGridBeforeABadRowIsReportedFirst) {
  // Frame 2000 repeats frame 1999's t (line 2002), frame 2001 has too few fields: the
  // row-by-row reader refuses the timestamp first, and so must the blocks, which find
  // the bad row when decoding but check the timestamps of its block before it.
  const std::string text = "t,acc_1\n" + Rows(3000, 0.001, [](size_t k) {
                             return k == 2001 ? std::string("") : Num(0.5);
                           });
  std::string repeated = text;
  const std::string from = "\n" + Num(2.0) + ",", to = "\n" + Num(1.999) + ",";
  ASSERT_NE(repeated.find(from), std::string::npos);
  repeated.replace(repeated.find(from), from.size(), to);
  const Result r = ReadAllWays(repeated);
  EXPECT_THAT(r.message(), HasSubstr(r.path + ":2002:1: repeated timestamp"));
  // And without the repeat, the bad row (empty acc_1) is the first error.
  const Result bad = ReadAllWays(text);
  EXPECT_THAT(bad.message(), HasSubstr(bad.path + ":2003:"));
}

TEST(TrialCsvBlocksTest, TimestampErrorsInLaterBlocksKeepTheirColumn) {
  // `t` as the third column: a timestamp going backwards at frame 2600 (line 2602) is
  // located at the start of its field, after two others.
  const std::string text = "acc_1,acc_2,t\n" + [] {
    std::string s;
    for (size_t k = 0; k < 3000; ++k)
      s += "1.5,2.25," + Num((k == 2600 ? 2.0 : static_cast<double>(k)) * 0.001) + "\n";
    return s;
  }();
  const Result r = ReadAllWays(text);
  EXPECT_THAT(r.message(), HasSubstr(r.path + ":2602:10: timestamps go backwards"));
}

// ---------------------------------------------------------------------------------
// Writer

TEST(WriteTrialCsvTest, RoundTripIsBitExact) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> volts(0.1, 4.9), mm(-1e3, 1e3);
  Trial trial;
  const size_t n = 500;
  std::vector<double> t(n), acc(n), marker(n);
  for (size_t k = 0; k < n; ++k) {
    t[k] = k * 1e-4;  // not exact in binary: the round trip must keep every bit
    acc[k] = volts(rng);
    marker[k] = (k % 50 == 7) ? std::numeric_limits<double>::quiet_NaN() : mm(rng);
  }
  trial.SetColumn("t", t);
  trial.SetColumn("acc_1", acc);
  trial.SetColumn("H1_x", marker);
  const std::string path = TestPath();
  ASSERT_TRUE(WriteTrialCsv(path, trial, {"made by a test", "two\nlines"}).ok());
  Warnings w;
  StatusOr<Trial> back = ReadTrialCsv(path, {}, &w);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ExpectSameTrial(*back, trial, "round trip");
  EXPECT_TRUE(w.empty());
  // The comments and the gap as an empty field, read as text.
  std::ifstream in(path);
  std::string l1, l2, l3, l4;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  std::getline(in, l4);
  EXPECT_EQ(l1, "# made by a test");
  EXPECT_EQ(l2, "# two");
  EXPECT_EQ(l3, "# lines");
  EXPECT_EQ(l4, "t,acc_1,H1_x");
  for (int k = 0; k <= 7; ++k) std::getline(in, l1);
  EXPECT_EQ(l1.back(), ',');  // frame 7: H1_x empty
}

TEST(WriteTrialCsvTest, RefusesNaNOutsideMarkersAndWritesNothing) {
  Trial trial;
  trial.SetColumn("t", {0.0, 1.0});
  trial.SetColumn("acc_1", {1.0, std::numeric_limits<double>::quiet_NaN()});
  const std::string path = TestPath();
  std::remove(path.c_str());
  const Status s = WriteTrialCsv(path, trial);
  EXPECT_EQ(s.message(), path +
                             ": not written: column 'acc_1' frame 1 holds nan (only "
                             "marker coordinates may have gaps)");
  EXPECT_FALSE(FileExists(path));
}

TEST(WriteTrialCsvTest, FailsCleanlyInAMissingFolder) {
  Trial trial;
  trial.SetColumn("t", {0.0, 1.0});
  const Status s = WriteTrialCsv(::testing::TempDir() + "no_such_dir/x.csv", trial);
  EXPECT_THAT(s.message(), HasSubstr("cannot create output file"));
}

}  // namespace
}  // namespace shct
