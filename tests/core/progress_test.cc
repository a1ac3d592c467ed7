// The progress meter's lines (core/progress.h), with an injected clock: every expected
// text below is worked out by hand from the rules in the header.

#include "core/progress.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace shct {
namespace {

// A clock the test moves by hand.
struct FakeClock {
  double now = 100.0;
  ProgressClock clock() {
    return [this] { return now; };
  }
};

// The output without the blanks that pad a line over a longer previous one.
std::string Unpadded(const std::string& s) {
  return std::regex_replace(s, std::regex(" +(?=[\r\n])"), "");
}

int Count(const std::string& s, char c) {
  return static_cast<int>(std::count(s.begin(), s.end(), c));
}

TEST(ProgressFormat, ThousandsSeparators) {
  EXPECT_EQ(FormatThousands(0), "0");
  EXPECT_EQ(FormatThousands(999), "999");
  EXPECT_EQ(FormatThousands(1000), "1,000");
  EXPECT_EQ(FormatThousands(1234567), "1,234,567");
  EXPECT_EQ(FormatThousands(5000000000ULL), "5,000,000,000");
}

TEST(ProgressFormat, RatesWithSiPrefixes) {
  EXPECT_EQ(FormatRate(950.0, "frames"), "950 frames/s");
  EXPECT_EQ(FormatRate(3.14, "iterations"), "3.1 iterations/s");
  EXPECT_EQ(FormatRate(0.0432, "iterations"), "0.043 iterations/s");
  EXPECT_EQ(FormatRate(12345.0, "frames"), "12 k frames/s");
  EXPECT_EQ(FormatRate(1.9e6, "frames"), "1.9 M frames/s");
  EXPECT_EQ(FormatRate(2.5e9, "frames"), "2.5 G frames/s");
  EXPECT_EQ(FormatRate(41.15e6, "bytes"), "41.1 MB/s");
  EXPECT_EQ(FormatBytes(512), "512 B");
  EXPECT_EQ(FormatBytes(12345), "12.3 kB");
  EXPECT_EQ(FormatBytes(1.25e9), "1.25 GB");
}

TEST(ProgressFormat, Durations) {
  EXPECT_EQ(FormatDuration(2.0), "2 s");
  EXPECT_EQ(FormatDuration(65.0), "1 min 05 s");
  EXPECT_EQ(FormatDuration(3725.0), "1 h 02 min");
  EXPECT_EQ(FormatDuration(2.64, true), "2.6 s");
  EXPECT_EQ(FormatDuration(12.4, true), "12 s");
}

TEST(ProgressMeter, LineWithTotalRateAndEta) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, "kinematics", 5000000, "frames", c.clock());
  // 1,234,000 frames in 0.65 s: 1.898 M frames/s; 3,766,000 left → 1.98 s → "2 s";
  // 24.68 % → 25 %.
  EXPECT_EQ(m.Line(1234000, 0.65),
            "kinematics  1,234,000 / 5,000,000 frames  25 %  1.9 M frames/s  ETA 2 s");
  // Nothing done yet: no rate, no ETA.
  EXPECT_EQ(m.Line(0, 0.0), "kinematics  0 / 5,000,000 frames  0 %");
  // 99.99 % is not 100 %.
  const std::string almost = "kinematics  4,999,999 / 5,000,000 frames  99 %";
  EXPECT_EQ(m.Line(4999999, 1.0).substr(0, almost.size()), almost);
  m.SetTotal(0);  // unknown: no "/ total", no %, no ETA
  EXPECT_EQ(m.Line(1500, 1.0), "kinematics  1,500 frames  1.5 k frames/s");
}

TEST(ProgressMeter, BytesShownInTheTotalsScale) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, "reading dp.csv", 48000000, "bytes", c.clock());
  // 12,345,678 B of 48 MB in 0.3 s: 25.7 % → 26 %, 41.15 MB/s, 35.65 MB left → 0.87 s.
  EXPECT_EQ(m.Line(12345678, 0.3),
            "reading dp.csv  12.3 / 48.0 MB  26 %  41.2 MB/s  ETA 1 s");
}

TEST(ProgressMeter, FinalLineHasElapsedTimeAndNewline) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, "kinematics", 5000000, "frames", c.clock());
  m.Update(5000000);
  c.now += 2.6;
  m.Finish();
  const std::string s = out.str();
  const std::string final_line =
      "kinematics  5,000,000 frames  in 2.6 s  1.9 M frames/s\n";
  ASSERT_GE(s.size(), final_line.size());
  EXPECT_EQ(s.substr(s.size() - final_line.size()), final_line);
  EXPECT_EQ(s[s.size() - final_line.size() - 1], '\r');
  EXPECT_EQ(Count(s, '\n'), 1);
  m.Finish();  // closed: nothing more
  EXPECT_EQ(out.str(), s);
}

TEST(ProgressMeter, RedrawsAtMostFiveTimesASecond) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, "frames", 0, "frames", c.clock());
  // 1000 updates over one second: the first draw at Start, then one per 0.2 s.
  for (int k = 1; k <= 1000; ++k) {
    c.now += 0.001;
    m.Update(k);
  }
  const int draws = Count(out.str(), '\r');
  EXPECT_GE(draws, 5);
  EXPECT_LE(draws, 6);
  EXPECT_EQ(Count(out.str(), '\n'), 0);  // one line, redrawn in place
}

TEST(ProgressMeter, ShorterLineBlanksTheLongerOne) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, "x", 0, "frames", c.clock());
  m.SetNote("a long note that makes the line long");
  c.now += 1.0;
  m.Update(10);
  const size_t long_length = m.Line(10, 1.0).size();
  m.SetNote("");
  out.str("");
  c.now += 1.0;
  m.Update(20);
  const std::string s = out.str();
  EXPECT_EQ(s.size(), 1 + long_length);  // '\r' + text + blanks up to the old length
  EXPECT_EQ(s.substr(0, 1 + m.Line(20, 2.0).size()), "\r" + m.Line(20, 2.0));
}

TEST(ProgressMeter, PhasesNotesAndPhasesWithoutCounts) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, c.clock());
  EXPECT_FALSE(m.active());
  m.Start("trials", 6, "trials");
  c.now += 3.0;
  m.Update(6);
  m.Start("refine", 50, "iterations", /*total_is_maximum=*/true);  // finishes "trials"
  EXPECT_NE(Unpadded(out.str()).find("\rtrials  6 trials  in 3.0 s  2.0 trials/s\n"),
            std::string::npos);
  m.SetNote("cost 1.234e+04");
  // 12 iterations in 4 s: 3 per second; a maximum: no %, no ETA.
  EXPECT_EQ(m.Line(12, 4.0),
            "refine  12 / max 50 iterations  3.0 iterations/s  cost 1.234e+04");
  m.Update(12);
  c.now += 4.0;
  m.Start("covariance", 0, "");  // finishes "refine" (stopped before the maximum)
  EXPECT_NE(
      Unpadded(out.str()).find("\rrefine  12 iterations  in 4.0 s  3.0 iterations/s  "
                               "cost 1.234e+04\n"),
      std::string::npos);
  EXPECT_EQ(m.Line(0, 0.5), "covariance");
  c.now += 1.2;
  m.Finish();
  const std::string s = out.str();
  const std::string last = "\rcovariance  in 1.2 s\n";
  EXPECT_EQ(s.substr(s.size() - last.size()), last);
  EXPECT_EQ(Count(s, '\n'), 3);
}

TEST(ProgressMeter, EstimateEndingOffItsTotalShowsBothNumbers) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, "kinematics", 1000, "frames", c.clock());
  c.now += 1.0;
  m.Update(900);
  m.Finish();
  EXPECT_NE(Unpadded(out.str()).find(
                "\rkinematics  900 / 1,000 frames  in 1.0 s  900 frames/s\n"),
            std::string::npos);
}

TEST(ProgressMeter, AbandonedPhaseEndsTheLineWithoutAFinalLine) {
  FakeClock c;
  std::ostringstream out;
  {
    ProgressMeter m(&out, "kinematics", 100, "frames", c.clock());
    c.now += 1.0;
    m.Update(40);
  }  // destroyed with the phase open: the work stopped early
  EXPECT_EQ(out.str(),
            "\rkinematics  0 / 100 frames  0 %"
            "\rkinematics  40 / 100 frames  40 %  40 frames/s  ETA 2 s\n");
}

TEST(ProgressMeter, WithADelayShortPhasesLeaveNoLine) {
  FakeClock c;
  std::ostringstream out;
  ProgressMeter m(&out, c.clock());
  m.set_delay_seconds(1.0);
  m.Start("reading a.csv", 1000, "bytes");
  c.now += 0.5;
  m.Update(1000);
  m.Finish();  // 0.5 s < 1 s: nothing at all
  m.Start("covariance", 0, "");
  c.now += 0.9;
  m.Abandon();  // nothing drawn, nothing to end
  EXPECT_EQ(out.str(), "");
  // A long phase: the first line once 1 s has passed, then every 0.2 s as usual.
  m.Start("kinematics", 100, "frames");
  c.now += 0.5;
  m.Update(10);
  EXPECT_EQ(out.str(), "");
  c.now += 0.5;
  m.Update(20);
  EXPECT_EQ(out.str(), "\rkinematics  20 / 100 frames  20 %  20 frames/s  ETA 4 s");
  c.now += 0.15;
  m.Update(30);  // within 0.2 s of the last draw: not drawn
  c.now += 0.15;
  m.Update(40);
  c.now += 3.0;
  m.Update(100);
  m.Finish();                            // 4.3 s: 100 / 4.3 = 23.3 frames/s
  EXPECT_EQ(Count(out.str(), '\r'), 4);  // 20, 40, 100 and the final line
  const std::string drawn = Unpadded(out.str());
  EXPECT_EQ(drawn.substr(drawn.find("\rkinematics  100 frames")),
            "\rkinematics  100 frames  in 4.3 s  23 frames/s\n");
  // A phase without updates that lasts longer than the delay: its final line.
  out.str("");
  m.Start("covariance", 0, "");
  c.now += 2.9;
  m.Finish();
  EXPECT_EQ(out.str(), "\rcovariance  in 2.9 s\n");
}

TEST(ProgressMeter, NullStreamDrawsNothing) {
  FakeClock c;
  ProgressMeter m(nullptr, "x", 10, "frames", c.clock());
  m.Update(5);
  m.Finish();
  EXPECT_FALSE(m.active());
}

// The observer (the Python module's callback and Ctrl-C) sees every line drawn, with or
// without a stream, and cancels for good by returning false.
TEST(ProgressMeter, ObserverSeesTheLinesAndCancels) {
  FakeClock c;
  std::vector<std::pair<std::string, bool>> seen;
  bool keep_going = true;
  ProgressMeter m(nullptr, c.clock());
  m.set_observer([&](const std::string& line, bool final_line) {
    seen.emplace_back(line, final_line);
    return keep_going;
  });
  m.Start("kinematics", 1000, "frames");
  c.now += 1.0;
  m.Update(500);
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[1].first, m.Line(500, 1.0));
  EXPECT_FALSE(seen[1].second);
  EXPECT_FALSE(m.cancelled());
  EXPECT_FALSE(Cancelled(&m));
  keep_going = false;
  c.now += 1.0;
  m.Update(800);
  EXPECT_TRUE(m.cancelled());
  keep_going = true;  // cancelled stays
  m.Finish();
  EXPECT_TRUE(m.cancelled());
  EXPECT_TRUE(seen.back().second);  // the final line
  EXPECT_FALSE(Cancelled(nullptr));
}

// Cancel() from another thread (the Python module's watch for Ctrl-C) is seen by the
// work's next check without any draw, and stays.
TEST(ProgressMeter, CancelFromAnotherThread) {
  FakeClock c;
  ProgressMeter m(nullptr, c.clock());
  m.Start("work", 10, "steps");
  EXPECT_FALSE(Cancelled(&m));
  std::thread watcher([&] { m.Cancel(); });
  watcher.join();
  EXPECT_TRUE(Cancelled(&m));
  m.Update(5);
  m.Finish();
  EXPECT_TRUE(m.cancelled());
}

}  // namespace
}  // namespace shct
