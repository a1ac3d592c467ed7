// io/kinematics_csv: the fixed-decimal digits (issue 19's faster formatter) and rows
// formatted in blocks (KinematicsCsvRows, as the threaded kinematics writes them) give
// the same bytes and the same refusals as the writer row by row.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "io/kinematics_csv.h"

namespace shct {
namespace {

std::string TestPath(const std::string& name) {
  return ::testing::TempDir() + "/kinematics_csv_rows_" + name + ".csv";
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The fixed-decimal formatter as it was before issue 19 (std::llround, std::to_chars on
// the whole part, a digit loop on the fraction): the bytes the files had, the truth the
// new one must reproduce.
std::string FixedBefore(double v, int decimals) {
  static const double kPow10[10] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  char buf[64];
  char* p = buf;
  char* end = buf + sizeof buf;
  const double scaled = v * kPow10[decimals];
  if (!(std::abs(scaled) < 9.0e18)) return std::string(buf, std::to_chars(p, end, v).ptr);
  int64_t n = std::llround(scaled);
  if (n < 0) {
    *p++ = '-';
    n = -n;
  }
  const uint64_t unit = static_cast<uint64_t>(kPow10[decimals]);
  const uint64_t whole = static_cast<uint64_t>(n) / unit;
  uint64_t frac = static_cast<uint64_t>(n) % unit;
  p = std::to_chars(p, end, whole).ptr;
  if (frac == 0) return std::string(buf, p);
  int digits = decimals;
  while (frac % 10 == 0) {
    frac /= 10;
    --digits;
  }
  *p++ = '.';
  for (int i = digits - 1; i >= 0; --i) {
    p[i] = static_cast<char>('0' + frac % 10);
    frac /= 10;
  }
  return std::string(buf, p + digits);
}

// The documented decimals per column (io/kinematics_csv.h): t, ω̇ ×3, a ×3, ω ×3.
constexpr int kDecimals[10] = {7, 4, 4, 4, 3, 3, 3, 7, 7, 7};

// Values that probe the rounding: random magnitudes over 1e-9 … 1e16 (beyond 9e18
// scaled: the round-trip fallback), halves of the last decimal, ±0, tiny negatives.
double Probe(std::mt19937_64& rng, int decimals) {
  std::uniform_int_distribution<int> kind(0, 5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int64_t> m(-2000000, 2000000);
  switch (kind(rng)) {
    case 0:
      return u(rng) * std::pow(10.0, std::uniform_int_distribution<int>(-9, 16)(rng));
    case 1:
      return (static_cast<double>(m(rng)) + 0.5) / std::pow(10.0, decimals);
    case 2:
      return std::ldexp(static_cast<double>(m(rng)),
                        -std::uniform_int_distribution<int>(1, 30)(rng));  // dyadic
    case 3:
      return u(rng) > 0 ? 0.0 : -0.0;
    case 4:
      return -1e-12 * std::abs(u(rng));
    default:
      return u(rng) * 1e4;
  }
}

TEST(KinematicsCsvRowsTest, FixedDigitsAreTheBytesOfBefore) {
  std::mt19937_64 rng(19);
  KinematicsSeries s(20000);
  std::string expected = "t,wdot_x,wdot_y,wdot_z,a_x,a_y,a_z,w_x,w_y,w_z\n";
  for (size_t k = 0; k < s.size(); ++k) {
    double v[10];
    v[0] = 0.1 + 1e-3 * static_cast<double>(k);  // t strictly increasing
    for (int i = 1; i < 10; ++i) v[i] = Probe(rng, kDecimals[i]);
    s[k].t = v[0];
    s[k].wdot = {v[1], v[2], v[3]};
    s[k].a = {v[4], v[5], v[6]};
    s[k].w = {v[7], v[8], v[9]};
    for (int i = 0; i < 10; ++i) {
      if (i > 0) expected += ',';
      expected += FixedBefore(v[i], kDecimals[i]);
    }
    expected += '\n';
  }
  const std::string path = TestPath("digits");
  KinematicsCsvWriter writer;
  ASSERT_TRUE(writer.Open(path, KinematicsNumberFormat::kFixed).ok());
  for (const KinematicsSample& x : s) writer.Append(x);
  ASSERT_TRUE(writer.Commit().ok());
  const std::string got = Slurp(path);
  ASSERT_EQ(got.size(), expected.size());
  EXPECT_TRUE(got == expected);
}

TEST(KinematicsCsvRowsTest, FixedDigitsOfTheSigmaAndSplitColumnsAreTheBytesOfBefore) {
  // The σ columns (their quantity's decimals), the split σ (the same) and the
  // correlations (6 decimals, in [−1, 1]), and the saturated count (0…23).
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> corr(-1.0, 1.0);
  const size_t n = 5000;
  KinematicsCsvWriter writer;
  const std::string path = TestPath("sigma_digits");
  ASSERT_TRUE(writer.Open(path, KinematicsNumberFormat::kFixed, true, true, true).ok());
  std::string expected;
  for (size_t k = 0; k < n; ++k) {
    KinematicsSample x;
    x.t = 0.5 + 1e-3 * static_cast<double>(k);
    x.wdot = {Probe(rng, 4), Probe(rng, 4), Probe(rng, 4)};
    x.a = {Probe(rng, 3), Probe(rng, 3), Probe(rng, 3)};
    x.w = {Probe(rng, 7), Probe(rng, 7), Probe(rng, 7)};
    double sigma[9], split[27];
    for (int i = 0; i < 9; ++i) sigma[i] = std::abs(Probe(rng, kDecimals[1 + i]));
    for (int i = 0; i < 18; ++i) split[i] = std::abs(Probe(rng, kDecimals[1 + i % 9]));
    for (int i = 18; i < 27; ++i)
      split[i] = k % 3 == 0 ? (std::round(corr(rng) * 2e6) + 1.0) / 2e6 : corr(rng);
    const int saturated = static_cast<int>(k % 24);
    writer.Append(x, saturated, sigma, split);
    const double v[10] = {x.t,     x.wdot.x(), x.wdot.y(), x.wdot.z(), x.a.x(),
                          x.a.y(), x.a.z(),    x.w.x(),    x.w.y(),    x.w.z()};
    for (int i = 0; i < 10; ++i) {
      if (i > 0) expected += ',';
      expected += FixedBefore(v[i], kDecimals[i]);
    }
    expected += "," + std::to_string(saturated);
    for (int i = 0; i < 9; ++i) expected += "," + FixedBefore(sigma[i], kDecimals[1 + i]);
    for (int i = 0; i < 27; ++i)
      expected += "," + FixedBefore(split[i], i < 18 ? kDecimals[1 + i % 9] : 6);
    expected += '\n';
  }
  ASSERT_TRUE(writer.Commit().ok());
  const std::string got = Slurp(path);
  const std::string rows = got.substr(got.find('\n') + 1);  // after the header
  ASSERT_EQ(rows.size(), expected.size());
  EXPECT_TRUE(rows == expected);
}

KinematicsSeries Series(size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> wdot(0, 500), a(0, 2e4), w(0, 10);
  KinematicsSeries s(n);
  for (size_t k = 0; k < n; ++k) {
    s[k].t = 0.25 + static_cast<double>(k) * 1e-4;
    s[k].wdot = {wdot(rng), wdot(rng), wdot(rng)};
    s[k].a = {a(rng), a(rng), a(rng)};
    s[k].w = {w(rng), w(rng), w(rng)};
  }
  return s;
}

// `s` written row by row and in blocks of the given sizes (cycled); both files' bytes,
// or the Commit errors.
struct Both {
  std::string rows, blocks;
};
Both WriteBoth(const KinematicsSeries& s,
               KinematicsNumberFormat format,
               bool sigma,
               const std::vector<size_t>& block_sizes) {
  const auto sat = [](size_t k) { return static_cast<int>(k % 7 == 0 ? k % 3 : 0); };
  std::vector<double> sig(9);
  const auto sigma_of = [&](size_t k) {
    for (int i = 0; i < 9; ++i) sig[i] = 0.01 * static_cast<double>((k + i) % 13);
    return sig.data();
  };
  Both out;
  {
    KinematicsCsvWriter w;
    EXPECT_TRUE(w.Open(TestPath("rows"), format, true, sigma).ok());
    for (size_t k = 0; k < s.size(); ++k)
      w.Append(s[k], sat(k), sigma ? sigma_of(k) : nullptr);
    const Status st = w.Commit();
    out.rows = st.ok() ? Slurp(TestPath("rows")) : "error: " + st.message();
  }
  {
    KinematicsCsvWriter w;
    EXPECT_TRUE(w.Open(TestPath("blocks"), format, true, sigma).ok());
    KinematicsCsvRows block;
    size_t k = 0, b = 0;
    while (k < s.size()) {
      block.Reset(format, true, sigma);
      const size_t end = std::min(s.size(), k + block_sizes[b++ % block_sizes.size()]);
      for (; k < end; ++k) block.Append(s[k], sat(k), sigma ? sigma_of(k) : nullptr);
      w.Append(block);
    }
    const Status st = w.Commit();
    std::string msg = st.message();
    // Same message but for the path.
    const std::string from = TestPath("blocks"), to = TestPath("rows");
    if (msg.find(from) == 0) msg = to + msg.substr(from.size());
    out.blocks = st.ok() ? Slurp(TestPath("blocks")) : "error: " + msg;
  }
  return out;
}

TEST(KinematicsCsvRowsTest, BlocksGiveTheBytesOfRowByRow) {
  // > 1 MiB (the writer's flushes) in blocks of uneven sizes, 1 and 0 included.
  const KinematicsSeries s = Series(15000, 4);
  for (const KinematicsNumberFormat format :
       {KinematicsNumberFormat::kFixed, KinematicsNumberFormat::kRoundTrip}) {
    for (const bool sigma : {false, true}) {
      const Both b = WriteBoth(s, format, sigma, {8192, 1, 0, 777, 20000});
      ASSERT_GT(b.rows.size(), size_t{1} << 20);
      EXPECT_TRUE(b.rows == b.blocks) << "sigma " << sigma;
    }
  }
}

TEST(KinematicsCsvRowsTest, BlocksNameTheSameBadFrame) {
  const std::vector<size_t> sizes = {100};
  const auto check = [&](const KinematicsSeries& s, const std::string& what) {
    const Both b = WriteBoth(s, KinematicsNumberFormat::kFixed, false, sizes);
    EXPECT_EQ(b.blocks, b.rows);
    EXPECT_NE(b.rows.find(what), std::string::npos) << b.rows;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  KinematicsSeries s = Series(1000, 5);
  s[300].a.y() = nan;  // the first row of a block
  s[450].wdot.x() = nan;
  check(s, "frame 300 has a_y = nan");
  s = Series(1000, 5);
  s[457].w.z() = -std::numeric_limits<double>::infinity();  // mid-block
  s[601].t = s[600].t;
  check(s, "frame 457 has w_z = -inf");
  s = Series(1000, 5);
  s[600].t = s[599].t;  // t not after the previous row, across a block seam
  check(s, "frame 600 has t = ");
  s = Series(1000, 5);
  s[601].t = s[600].t;  // within a block, after a seam
  s[700].a.x() = nan;
  check(s, "frame 601 has t = ");
  s = Series(1000, 5);
  s[500].t = s[499].t;  // a seam's t and a later bad value in the same block
  s[550].a.x() = nan;
  check(s, "frame 500 has t = ");
}

}  // namespace
}  // namespace shct
