// libFuzzer target for the trial CSV parser (SPEC §5.1, io/trial_csv.h): any bytes must
// give either a trial that satisfies the contract or a one-line error naming the
// input, never a crash, a hang, a sanitizer report or an escaping exception (SPEC §5).
//
// An odd first byte puts a typical header in front of the rest, so that the fuzzer
// spends its time in the rows (numbers, gaps, ragged rows, t) as well as in headers.

#include <glog/logging.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "io/trial_csv.h"

namespace {

void CheckResult(const shct::StatusOr<shct::Trial>& trial,
                 const shct::Warnings& warnings,
                 const shct::TrialReadOptions& options) {
  if (!trial.ok()) {
    const std::string& m = trial.status().message();
    CHECK_EQ(m.rfind("fuzz.csv:", 0), 0u) << m;
    CHECK_EQ(m.find_first_of("\n\r"), std::string::npos) << m;
    return;
  }
  const shct::Trial& t = *trial;
  CHECK_EQ(t.names.size(), t.columns.size());
  CHECK_GE(t.frames(), 2u);
  for (const auto& c : t.columns) CHECK_EQ(c.size(), t.frames());
  const std::vector<double>& time = t.Column("t");
  for (size_t i = 1; i < time.size(); ++i) CHECK_LT(time[i - 1], time[i]);
  CHECK_GT(t.sample_rate_hz, 0.0);
  for (size_t k = 0; k < t.names.size(); ++k) {
    const bool may_gap = shct::ColumnMayHaveGaps(shct::ClassifyColumn(t.names[k]));
    for (double v : t.columns[k]) CHECK(std::isfinite(v) || (may_gap && std::isnan(v)));
  }
  for (const std::string& r : options.required_columns) CHECK(t.Has(r));
  for (const shct::Warning& w : warnings) {
    CHECK_EQ(w.message.rfind("fuzz.csv: ", 0), 0u) << w.message;
    CHECK_EQ(w.message.find_first_of("\n\r"), std::string::npos) << w.message;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text;
  if (size > 0 && (data[0] & 1) != 0) text = "t,acc_1,gyro_1,enc_1,H1_x,H1_y,foo\n";
  if (size > 0) text.append(reinterpret_cast<const char*>(data) + 1, size - 1);

  shct::TrialReadOptions all;  // defaults: keep everything
  shct::Warnings warnings;
  CheckResult(shct::ParseTrialCsv(text, "fuzz.csv", all, &warnings), warnings, all);

  shct::TrialReadOptions some;  // a selection, any sampling, a tight gap threshold
  some.wanted_columns = {"acc_1", "H1_x"};
  some.required_columns = {"gyro_1"};
  some.max_time_jitter = std::numeric_limits<double>::infinity();
  some.long_gap_s = 0.0;
  warnings.clear();
  CheckResult(shct::ParseTrialCsv(text, "fuzz.csv", some, &warnings), warnings, some);
  return 0;
}
