// Tests of the clock model of the trial readers (SPEC §5.1 "uniform sampling",
// io/trial_checks.h TimeChecker): host-stamped timestamps are read at the nominal rate
// with their jitter reported; repeats, reversals, gaps and rate changes are refused at
// their line. Timestamps are generated here (a uniform grid plus seeded, bounded
// stamping jitter e_k), so the truth is known; the real Xsens recording of
// tests/data/xsens/ is checked against the test's own reading of its `t` column.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/trial.h"
#include "io/trial_checks.h"
#include "io/trial_csv.h"
#include "io/trial_reader.h"

namespace shct {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kXsens =
    std::string(SHCT_SOURCE_DIR) + "/tests/data/xsens/xsens_multipos.csv";

std::string Num(double v) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof(buf), v).ptr);
}

// "t,acc_1" and one row per timestamp (shortest round-trip: read back exactly).
std::string Csv(const std::vector<double>& t) {
  std::string s = "t,acc_1\n";
  s.reserve(t.size() * 24);
  for (double v : t) s += Num(v) + ",2.5\n";
  return s;
}

// t_k = t0 + k·T + e_k, e_k uniform in [−e_max, e_max] (seeded).
std::vector<double> HostStamped(size_t n,
                                double t0,
                                double T,
                                double e_max,
                                unsigned seed,
                                std::vector<double>* e = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-e_max, e_max);
  std::vector<double> t(n);
  if (e != nullptr) e->resize(n);
  for (size_t k = 0; k < n; ++k) {
    const double ek = jitter(rng);
    if (e != nullptr) (*e)[k] = ek;
    t[k] = t0 + static_cast<double>(k) * T + ek;
  }
  return t;
}

// The `t` column of a CSV, read by the test itself (strtod of each row's first field).
std::vector<double> ReadTimes(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> t;
  while (std::getline(in, line))
    if (!line.empty()) t.push_back(std::strtod(line.c_str(), nullptr));
  return t;
}

struct LineOfT {
  long double interval = 0, rms = 0;
};

// Ordinary least squares of t on k over every frame, two passes in long double.
LineOfT FitAll(const std::vector<double>& t) {
  const long double n = t.size();
  long double mt = 0;
  for (double v : t) mt += v;
  mt /= n;
  const long double mk = (n - 1) / 2;
  long double skt = 0, skk = 0;
  for (size_t k = 0; k < t.size(); ++k) {
    skt += (k - mk) * (t[k] - mt);
    skk += (k - mk) * (k - mk);
  }
  LineOfT fit;
  fit.interval = skt / skk;
  long double ss = 0;
  for (size_t k = 0; k < t.size(); ++k) {
    const long double e = t[k] - (mt + fit.interval * (k - mk));
    ss += e * e;
  }
  fit.rms = std::sqrt(ss / n);
  return fit;
}

// TrialTiming::jitter_max_s as core/trial.h and io/trial_checks.h define it, computed
// another way: the first 65 frames against the line fitted to them, each later frame
// against the line fitted to the frames before it, a frame of age a weighted λ^a with
// λ = 1 − 1/kGridMemoryFrames; here with weighted raw sums in long double, t relative
// to t0 (the reader uses running means and co-moments of deviations from a first grid).
long double MaxGridDeviation(const std::vector<double>& t) {
  const long double lambda = 1.0L - 1.0L / internal::TimeChecker::kGridMemoryFrames;
  const size_t head =
      std::min<size_t>(t.size(), internal::TimeChecker::kHeadIntervals + 1);
  long double s0 = 0, s1 = 0, s2 = 0, su = 0, sku = 0;
  auto add = [&](size_t k, long double u) {
    s0 = lambda * s0 + 1;
    s1 = lambda * s1 + k;
    s2 = lambda * s2 + static_cast<long double>(k) * k;
    su = lambda * su + u;
    sku = lambda * sku + k * u;
  };
  auto predict = [&](size_t k) {
    const long double b = (s0 * sku - s1 * su) / (s0 * s2 - s1 * s1);
    return (su - b * s1) / s0 + b * k;
  };
  auto u = [&](size_t k) { return static_cast<long double>(t[k]) - t[0]; };
  long double worst = 0;
  for (size_t k = 0; k < head; ++k) add(k, u(k));
  for (size_t k = 0; k < head; ++k) worst = std::max(worst, std::fabs(u(k) - predict(k)));
  for (size_t k = head; k < t.size(); ++k) {
    worst = std::max(worst, std::fabs(u(k) - predict(k)));
    add(k, u(k));
  }
  return worst;
}

std::vector<std::string> Messages(const Warnings& w) {
  std::vector<std::string> m;
  for (const Warning& x : w) m.push_back(x.message);
  return m;
}

std::string Message(const StatusOr<Trial>& t) {
  return t.ok() ? "" : t.status().message();
}

// ---------------------------------------------------------------------------------
// The real recording

TEST(XsensRecording, IsReadAtItsNominalRateWithItsJitterStated) {
  Warnings warnings;
  StatusOr<Trial> trial = ReadTrial(kXsens, {}, &warnings);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  EXPECT_EQ(trial->frames(), 51175u);
  EXPECT_EQ(trial->names, (std::vector<std::string>{"t", "acc_1", "acc_2", "acc_3",
                                                    "gyro_1", "gyro_2", "gyro_3"}));

  // The test's own reading of t: the column is kept as recorded.
  const std::vector<double> t = ReadTimes(kXsens);
  ASSERT_EQ(t.size(), 51175u);
  EXPECT_EQ(trial->Column("t"), t);
  double dt_min = t[1] - t[0], dt_max = dt_min;
  for (size_t k = 1; k < t.size(); ++k) {
    dt_min = std::min(dt_min, t[k] - t[k - 1]);
    dt_max = std::max(dt_max, t[k] - t[k - 1]);
  }
  const LineOfT fit = FitAll(t);
  const TrialTiming& timing = trial->timing;
  EXPECT_EQ(timing.interval_min_s, dt_min);  // 9.0 ms
  EXPECT_EQ(timing.interval_max_s, dt_max);  // 10.4 ms
  // Measured: T = 9.99900 ms, 100.0100 Hz (0.010 % above 100 Hz); its σ from the fit,
  // rms·√(12/n³) = 7.8e-11 s, is far below the rounding allowed here (1e-12 relative).
  EXPECT_NEAR(timing.nominal_interval_s, static_cast<double>(fit.interval),
              1e-12 * timing.nominal_interval_s);
  EXPECT_NEAR(timing.nominal_rate_hz, 100.0, 0.5);  // the README's "about 100 Hz", 0.5 %
  EXPECT_EQ(trial->sample_rate_hz, timing.nominal_rate_hz);
  // Jitter: 0.260 ms rms against the fitted grid.
  EXPECT_NEAR(timing.jitter_rms_s, static_cast<double>(fit.rms), 1e-9 * fit.rms);
  // Largest deviation from the predicted grid: 0.536 ms = 5.4 % of an interval (a
  // sawtooth: the host stamps on a 10 ms tick and drops 1 ms every ~1000 frames), a
  // margin of 4.7 below the default tolerance of 25 %.
  EXPECT_NEAR(timing.jitter_max_s, static_cast<double>(MaxGridDeviation(t)), 1e-10);
  EXPECT_GT(timing.jitter_max_s, 0.05 * timing.nominal_interval_s);
  EXPECT_LT(timing.jitter_max_s, kDefaultMaxTimeJitter / 4 * timing.nominal_interval_s);

  // The jitter is stated, with the numbers above (computed here independently, then
  // written out in the units and digits of the message).
  EXPECT_THAT(
      Messages(warnings),
      ::testing::Contains(
          kXsens + ": host-stamped timestamps: intervals 9.00\u201310.4 ms around the "
                   "nominal 9.99900 ms (100.010 Hz), jitter 0.260 ms rms, 0.536 ms max "
                   "(5.4 % of an interval); read at the nominal rate"));
  // Its channels are raw counts (~32768), far beyond the 0–5 V rails: the saturation
  // warnings fire on every sample of the 6 channels, but reading succeeds.
  EXPECT_EQ(warnings.size(), 7u);
}

TEST(XsensRecording, StreamedAsReadWhole) {
  Warnings whole_warnings;
  StatusOr<Trial> whole = ReadTrialCsv(kXsens, {}, &whole_warnings);
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  StatusOr<std::unique_ptr<TrialCsvStream>> stream = TrialCsvStream::Open(kXsens, {});
  ASSERT_TRUE(stream.ok()) << stream.status().message();
  Trial chunk;
  size_t frames = 0;
  for (;;) {
    StatusOr<size_t> n = (*stream)->Next(4096, &chunk);
    ASSERT_TRUE(n.ok()) << n.status().message();
    if (*n == 0) break;
    frames += *n;
  }
  EXPECT_EQ(frames, 51175u);
  const TrialTiming a = (*stream)->timing(), b = whole->timing;
  EXPECT_EQ(a.nominal_interval_s, b.nominal_interval_s);
  EXPECT_EQ(a.jitter_rms_s, b.jitter_rms_s);
  EXPECT_EQ(a.jitter_max_s, b.jitter_max_s);
  EXPECT_EQ(a.interval_min_s, b.interval_min_s);
  EXPECT_EQ(a.interval_max_s, b.interval_max_s);
  EXPECT_EQ((*stream)->sample_rate_hz(), whole->sample_rate_hz);
  EXPECT_EQ(Messages((*stream)->TakeWarnings()), Messages(whole_warnings));
}

TEST(XsensRecording, TheToleranceDecides) {
  // The measured largest deviation is 5.36 % of an interval: a tolerance of 5 % refuses
  // the recording, naming the frame that passes it; 6 % reads it.
  TrialReadOptions tight;
  tight.max_time_jitter = 0.05;
  const StatusOr<Trial> refused = ReadTrial(kXsens, tight, nullptr);
  ASSERT_FALSE(refused.ok());
  // Frame 10122 (line 10124) is 0.534 ms early on a grid of 9.999 ms: 5.3 %.
  EXPECT_EQ(refused.status().message(),
            kXsens +
                ":10124:1: timestamp off the uniform grid: t = 101.2390 s at frame 10122 "
                "is 0.534 ms (5.3 % of an interval) earlier than the grid of the frames "
                "before it predicts (nominal 9.999 ms); expected within ±5.0 % of an "
                "interval (max_time_jitter = 0.05); stamping jitter beyond the "
                "tolerance, or a change of rate?");
  TrialReadOptions loose;
  loose.max_time_jitter = 0.06;
  EXPECT_TRUE(ReadTrial(kXsens, loose, nullptr).ok());
}

// ---------------------------------------------------------------------------------
// Synthetic host stamping

TEST(HostStamping, JitterIsReadAtTheNominalRateToThePrecisionOfTheFit) {
  // 100 Hz from an epoch timestamp, jitter uniform within ±20 % of an interval.
  const size_t n = 100000;
  const double T = 0.01, e_max = 0.2 * T, t0 = 1.7e9;
  std::vector<double> e;
  const std::vector<double> t = HostStamped(n, t0, T, e_max, 9, &e);
  Warnings warnings;
  const StatusOr<Trial> trial = ParseTrialCsv(Csv(t), "host.csv", {}, &warnings);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  const TrialTiming& timing = trial->timing;
  // The fit's slope has σ_T = σ_e·√(12/(n(n²−1))), σ_e = e_max/√3 (uniform): 1.3e-10 s
  // here (the rounding of t near 1.7e9 s, 2.4e-7 s, adds a negligible 7e-8 s rms).
  const double sigma_e = e_max / std::sqrt(3.0);
  const double sigma_T = sigma_e * std::sqrt(12.0 / (n * (double(n) * n - 1)));
  EXPECT_NEAR(timing.nominal_interval_s, T, 4 * sigma_T);
  EXPECT_NEAR(trial->sample_rate_hz, 1 / T, 4 * sigma_T / (T * T));
  // The rms of n uniform samples has a relative σ of √(4/45)/(2/3)/√n = 0.14 %.
  EXPECT_NEAR(timing.jitter_rms_s, sigma_e, 0.01 * sigma_e);
  // The largest deviation: the injected max |e_k| (→ e_max for n = 1e5), give or take
  // the predicted grid's own error (≈ 2σ_e/√65 = 0.25 σ_e in the head, ≤ 3× that).
  const double e_true =
      std::fabs(*std::max_element(e.begin(), e.end(), [](double a, double b) {
        return std::fabs(a) < std::fabs(b);
      }));
  EXPECT_NEAR(timing.jitter_max_s, e_true, 0.75 * sigma_e);
  EXPECT_NEAR(timing.jitter_max_s, static_cast<double>(MaxGridDeviation(t)), 1e-9);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0].message, StartsWith("host.csv: host-stamped timestamps: "));
}

TEST(HostStamping, SlowClockDriftIsAbsorbed) {
  // 20 min at 1 kHz, the host clock 50 ppm fast at the start, 100 ppm at the end (a
  // ramp: t_k = kT(1 + δ0) + T·δ1·k²/(2n)), stamping jitter within ±5 % of T. The
  // deviation from the nominal grid reaches 90 intervals; a single fit of the whole
  // trial would leave δ1·n/12 = 5 intervals of curvature; against the forgetting grid
  // the largest deviation measured is 5.5 % of T, the jitter's 5 % plus 0.5 %.
  const size_t n = 1200000;
  const double T = 1e-3, d0 = 50e-6, d1 = 50e-6, e_max = 0.05 * T;
  std::vector<double> t = HostStamped(n, 0.0, T, e_max, 11);
  for (size_t k = 0; k < n; ++k) {
    const double kk = static_cast<double>(k);
    t[k] += kk * T * d0 + T * d1 * kk * kk / (2.0 * n);
  }
  const StatusOr<Trial> trial = ParseTrialCsv(Csv(t), "drift.csv", {}, nullptr);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  // Least squares of c·k² on k = 0 … n−1 has slope c·(n − 1): the nominal interval is
  // T(1 + δ0) + T·δ1·(n − 1)/(2n), to the fit's σ_T (jitter only, 2e-15 s).
  const double expected = T * (1 + d0) + T * d1 * (n - 1) / (2.0 * n);
  EXPECT_NEAR(trial->timing.nominal_interval_s, expected, 1e-13);
  // What was checked: the jitter plus < 1 % of an interval of the grid's lag.
  EXPECT_LT(trial->timing.jitter_max_s, e_max + 0.01 * T);
}

// ---------------------------------------------------------------------------------
// Breaks: refused at their line (frame k on line k + 2)

// 2000 frames at `rate_hz` with host jitter (±10 %), frame `dropped` left out.
std::vector<double> WithDroppedSample(double rate_hz, size_t dropped) {
  std::vector<double> t = HostStamped(2000, 0.0, 1.0 / rate_hz, 0.1 / rate_hz, 5);
  t.erase(t.begin() + dropped);
  return t;
}

TEST(HostStamping, OneLostSampleIsRefusedAtItsLine) {
  for (const double rate : {100.0, 1000.0}) {
    const std::vector<double> t = WithDroppedSample(rate, 1200);
    const StatusOr<Trial> trial = ParseTrialCsv(Csv(t), "gap.csv", {}, nullptr);
    // The row after the lost one is frame 1200, on line 1202; it is about 2 intervals
    // after the previous one (2 ± 0.2 with the jitter).
    char stamp[64];
    std::snprintf(stamp, sizeof stamp, rate == 100.0 ? "%.4f" : "%.5f", t[1200]);
    EXPECT_THAT(Message(trial), StartsWith("gap.csv:1202:1: gap in the timestamps: t = " +
                                           std::string(stamp) + " s at frame 1200 is "))
        << rate << " Hz";
    EXPECT_THAT(Message(trial), HasSubstr("; missing samples (or a lower rate)?"));
  }
}

TEST(HostStamping, OneLostSampleWordedExactly) {
  // No jitter: t = k/100 with frame 1200 lost.
  std::vector<double> t;
  for (int k = 0; k < 2000; ++k)
    if (k != 1200) t.push_back(k / 100.0);
  EXPECT_EQ(Message(ParseTrialCsv(Csv(t), "gap.csv", {}, nullptr)),
            "gap.csv:1202:1: gap in the timestamps: t = 12.0100 s at frame 1200 is 2.00 "
            "intervals after the previous sample (nominal 10.00 ms); expected one "
            "interval, each timestamp within ±25.0 % of an interval of the uniform grid "
            "(max_time_jitter = 0.25); missing samples (or a lower rate)?");
}

TEST(HostStamping, LostSampleAmongTheFirstFramesIsNamedWhereItHappens) {
  // Frame 30 lost: inside the first 65 frames, found once they are all read.
  std::vector<double> t = HostStamped(500, 0.0, 0.01, 0.001, 3);
  t.erase(t.begin() + 30);
  EXPECT_THAT(Message(ParseTrialCsv(Csv(t), "gap.csv", {}, nullptr)),
              StartsWith("gap.csv:32:1: gap in the timestamps: t = "));
}

TEST(HostStamping, ReversalIsRefused) {
  std::vector<double> t;
  for (int k = 0; k < 1000; ++k) t.push_back(k / 100.0);
  t[500] = 4.98;  // after 4.99
  EXPECT_EQ(
      Message(ParseTrialCsv(Csv(t), "back.csv", {}, nullptr)),
      "back.csv:502:1: timestamps go backwards: t = 4.9800 s at frame 500 is 10.0 ms "
      "before t = 4.9900 s of frame 499; expected t strictly increasing");
}

TEST(HostStamping, RepeatIsRefused) {
  std::vector<double> t;
  for (int k = 0; k < 1000; ++k) t.push_back(k / 100.0);
  t[500] = 4.99;
  EXPECT_EQ(
      Message(ParseTrialCsv(Csv(t), "repeat.csv", {}, nullptr)),
      "repeat.csv:502:1: repeated timestamp: t = 4.9900 s at frame 500, the same as "
      "frame 499; expected t strictly increasing");
}

TEST(HostStamping, RateHalvedMidwayIsRefused) {
  // 100 Hz for 2000 frames, then 50 Hz: the first 50 Hz frame is 2 intervals on.
  std::vector<double> t = HostStamped(3000, 0.0, 0.01, 0.001, 8);
  for (size_t k = 2000; k < t.size(); ++k) t[k] += (k - 1999) * 0.01;
  const std::string message = Message(ParseTrialCsv(Csv(t), "rate.csv", {}, nullptr));
  EXPECT_THAT(message, StartsWith("rate.csv:2002:1: gap in the timestamps: t = "));
  EXPECT_THAT(message, HasSubstr(" at frame 2000 is "));
}

TEST(HostStamping, SmallRateChangeIsRefusedOnceTheDeviationsGrow) {
  // 100 Hz, then 101 Hz from frame 2000: each interval 1 % short, within the former
  // per-interval tolerance of 1 %, but the stamps fall behind the grid by 1 % of an
  // interval per frame; the grid (memory 1e4 frames) has barely moved when they pass
  // 25 % (frame 2025: 2.51 ms early).
  std::vector<double> t;
  for (int k = 0; k < 3000; ++k)
    t.push_back(k < 2000 ? k / 100.0 : 19.99 + (k - 1999) / 101.0);
  EXPECT_THAT(
      Message(ParseTrialCsv(Csv(t), "rate.csv", {}, nullptr)),
      StartsWith("rate.csv:2027:1: timestamp off the uniform grid: t = 20.2474 s at "
                 "frame 2025 is 2.51 ms (25.1 % of an interval) earlier than the "
                 "grid of the frames before it predicts (nominal 10.00 ms); "));
}

TEST(HostStamping, InfiniteToleranceStillRequiresIncreasingTime) {
  TrialReadOptions any;
  any.max_time_jitter = std::numeric_limits<double>::infinity();
  std::vector<double> t = WithDroppedSample(100.0, 1200);
  EXPECT_TRUE(ParseTrialCsv(Csv(t), "gap.csv", any, nullptr).ok());
  t[100] = t[99];
  EXPECT_THAT(Message(ParseTrialCsv(Csv(t), "gap.csv", any, nullptr)),
              StartsWith("gap.csv:102:1: repeated timestamp: "));
}

}  // namespace
}  // namespace shct
