// io/trial_csv: the numbers of a trial CSV are the doubles std::from_chars reads (the
// format's definition, io/trial_csv.h), bit for bit, whichever way the parser reads
// them (issue 19: plain decimals by a fast path, the rest by from_chars).
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "io/trial_csv.h"

namespace shct {
namespace {

// Field texts of every form: fixed with 0–22 decimals, shortest round-trip, exponents,
// many digits (beyond 2⁵³ and 19 digits), leading zeros, signs, -0, ".5", "5.".
std::vector<std::string> Fields() {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> decimals(0, 22), exponent(-12, 18);
  std::vector<std::string> out = {"0",
                                  "-0",
                                  "-0.000000",
                                  "0.1",
                                  "+2.5",
                                  "5.",
                                  ".5",
                                  "-.25",
                                  "007.50",
                                  "9007199254740992",
                                  "9007199254740993",
                                  "9007199254740993.5",
                                  "1234567890123456789",
                                  "12345678901234567890",
                                  "0.0000000000000000000001",
                                  "0.00000000000000000000001",
                                  "2.5e3",
                                  "1E-7",
                                  "4.999999999999999999999",
                                  "3.14159265358979323846264338327950288"};
  char buf[128];
  for (int k = 0; k < 20000; ++k) {
    const double v = u(rng) * std::pow(10.0, exponent(rng));
    std::to_chars_result r;
    switch (k % 4) {
      case 0:
        r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed,
                          decimals(rng));
        break;
      case 1:
        r = std::to_chars(buf, buf + sizeof buf, v);
        break;
      case 2:
        r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific,
                          decimals(rng));
        break;
      default:  // volts as an ADC writes them
        r = std::to_chars(buf, buf + sizeof buf, 2.5 + 2.5 * u(rng),
                          std::chars_format::fixed, 6);
    }
    out.emplace_back(buf, r.ptr);
  }
  return out;
}

TEST(TrialCsvNumbersTest, EveryFieldIsTheDoubleFromCharsReads) {
  const std::vector<std::string> fields = Fields();
  std::string text = "t,acc_1\n";
  std::vector<double> truth;
  for (const std::string& f : fields) {
    // What from_chars reads from the field (a leading '+' skipped, as the format
    // allows); a field it does not read whole is not a valid trial number: left out.
    const char* b = f.data() + (f[0] == '+' ? 1 : 0);
    double v = 0.0;
    const std::from_chars_result r = std::from_chars(b, f.data() + f.size(), v);
    if (r.ec != std::errc() || r.ptr != f.data() + f.size() || !std::isfinite(v))
      continue;
    truth.push_back(v);
    text += std::to_string(truth.size() - 1) + "," + f + "\n";
  }
  ASSERT_GT(truth.size(), 19000u);
  StatusOr<Trial> trial = ParseTrialCsv(text, "numbers.csv", TrialReadOptions(), nullptr);
  ASSERT_TRUE(trial.ok()) << trial.status().message();
  const std::vector<double>& got = trial->Column("acc_1");
  ASSERT_EQ(got.size(), truth.size());
  size_t differ = 0;
  for (size_t k = 0; k < truth.size(); ++k) {
    if (std::memcmp(&got[k], &truth[k], sizeof(double)) != 0) {
      if (++differ < 5)
        ADD_FAILURE() << "frame " << k << ": " << got[k] << " vs " << truth[k];
    }
  }
  EXPECT_EQ(differ, 0u);
}

TEST(TrialCsvNumbersTest, BadNumbersAreRefusedAsBefore) {
  // Malformed fields: the same one-line error naming file:line:col.
  for (const char* bad : {"1.2.3", "--5", "+-5", "1e", "0x1p3", "5-"}) {
    const std::string text = std::string("t,acc_1\n0,1\n1,") + bad + "\n2,1\n";
    StatusOr<Trial> trial = ParseTrialCsv(text, "bad.csv", TrialReadOptions(), nullptr);
    ASSERT_FALSE(trial.ok()) << bad;
    EXPECT_EQ(trial.status().message().rfind("bad.csv:3:3: expected a number", 0), 0u)
        << bad << ": " << trial.status().message();
  }
}

}  // namespace
}  // namespace shct
